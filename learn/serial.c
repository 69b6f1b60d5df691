/* Checkpoint framing: fields are written in little-endian order, one by one (arrays of doubles in one
 * copy where the machine is little-endian: the same bytes; never a struct dump),
 * and each block carries its length and a CRC32 so that damage is found before parsing. */
#include "learn/serial.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>

static _Thread_local char refusal[256];

const char *hrl_ser_refusal(void) { return refusal; }
void hrl_ser_refusal_clear(void) { refusal[0] = 0; }

void hrl_ser_at(hrl_ser_where_t *at, int module, const char *part, const char *field)
{
    at->module = module + 1;
    at->part = part;
    at->field = field;
}

static void describe(char *out, size_t n, const hrl_ser_where_t *at)
{
    char m[24] = "";
    if (at->module > 0) snprintf(m, sizeof m, "module %d ", at->module - 1);
    snprintf(out, n, "%s%s%s%s", m, at->part ? at->part : "", at->part && at->field ? " " : "",
             at->field ? at->field : (at->part ? "" : "a value"));
}

void hrl_wbuf_init(hrl_wbuf_t *w) { memset(w, 0, sizeof *w); }

void hrl_wbuf_free(hrl_wbuf_t *w)
{
    free(w->buf);
    memset(w, 0, sizeof *w);
}

void hrl_wbuf_bytes(hrl_wbuf_t *w, const void *p, size_t n)
{
    if (w->oom) return;
    if (w->len + n > w->cap) {
        size_t cap = w->cap ? w->cap : 1024;
        while (cap < w->len + n) cap *= 2;
        uint8_t *nb = realloc(w->buf, cap);
        if (!nb) {
            w->oom = 1;
            return;
        }
        w->buf = nb;
        w->cap = cap;
    }
    memcpy(w->buf + w->len, p, n);
    w->len += n;
}

void hrl_wbuf_u64(hrl_wbuf_t *w, uint64_t v)
{
    uint8_t b[8];
    for (int i = 0; i < 8; i++) b[i] = (uint8_t)(v >> (8 * i));
    hrl_wbuf_bytes(w, b, 8);
}

void hrl_wbuf_u32(hrl_wbuf_t *w, uint32_t v)
{
    uint8_t b[4];
    for (int i = 0; i < 4; i++) b[i] = (uint8_t)(v >> (8 * i));
    hrl_wbuf_bytes(w, b, 4);
}

void hrl_wbuf_i32(hrl_wbuf_t *w, int32_t v) { hrl_wbuf_u32(w, (uint32_t)v); }
void hrl_wbuf_i64(hrl_wbuf_t *w, int64_t v) { hrl_wbuf_u64(w, (uint64_t)v); }

void hrl_wbuf_f64(hrl_wbuf_t *w, double v)
{
    if (!isfinite(v) && !w->bad[0]) describe(w->bad, sizeof w->bad, &w->at);
    uint64_t u;
    memcpy(&u, &v, 8);
    hrl_wbuf_u64(w, u);
}

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
#define HRL_SER_LE 1 /* a double's bytes in memory are already the file's order */
#else
#define HRL_SER_LE 0
#endif

void hrl_wbuf_f64s(hrl_wbuf_t *w, const double *v, size_t n)
{
    if (!HRL_SER_LE) {
        for (size_t i = 0; i < n; i++) hrl_wbuf_f64(w, v[i]);
        return;
    }
    /* the same bytes as field by field, in one copy; the first non-finite value is still named */
    if (!w->bad[0])
        for (size_t i = 0; i < n; i++)
            if (!isfinite(v[i])) {
                describe(w->bad, sizeof w->bad, &w->at);
                break;
            }
    hrl_wbuf_bytes(w, v, n * sizeof(double));
}

void hrl_rbuf_init(hrl_rbuf_t *r, const void *p, size_t len)
{
    r->p = p;
    r->len = len;
    r->pos = 0;
    r->err = 0;
    memset(&r->at, 0, sizeof r->at);
    r->bad[0] = 0;
}

size_t hrl_rbuf_left(const hrl_rbuf_t *r) { return r->err ? 0 : r->len - r->pos; }

int hrl_rbuf_flag(hrl_rbuf_t *r)
{
    uint32_t v = hrl_rbuf_u32(r);
    if (v > 1) r->err = 1;
    return v == 1;
}

void hrl_rbuf_bytes(hrl_rbuf_t *r, void *p, size_t n)
{
    if (r->err || n > r->len - r->pos) {
        r->err = 1;
        memset(p, 0, n);
        return;
    }
    memcpy(p, r->p + r->pos, n);
    r->pos += n;
}

uint64_t hrl_rbuf_u64(hrl_rbuf_t *r)
{
    uint8_t b[8];
    hrl_rbuf_bytes(r, b, 8);
    uint64_t v = 0;
    for (int i = 0; i < 8; i++) v |= (uint64_t)b[i] << (8 * i);
    return v;
}

uint32_t hrl_rbuf_u32(hrl_rbuf_t *r)
{
    uint8_t b[4];
    hrl_rbuf_bytes(r, b, 4);
    uint32_t v = 0;
    for (int i = 0; i < 4; i++) v |= (uint32_t)b[i] << (8 * i);
    return v;
}

int32_t hrl_rbuf_i32(hrl_rbuf_t *r) { return (int32_t)hrl_rbuf_u32(r); }
int64_t hrl_rbuf_i64(hrl_rbuf_t *r) { return (int64_t)hrl_rbuf_u64(r); }

double hrl_rbuf_f64(hrl_rbuf_t *r)
{
    uint64_t u = hrl_rbuf_u64(r);
    double v;
    memcpy(&v, &u, 8);
    if (!isfinite(v) && !r->bad[0]) describe(r->bad, sizeof r->bad, &r->at);
    return v;
}

void hrl_rbuf_f64s(hrl_rbuf_t *r, double *v, size_t n)
{
    if (!HRL_SER_LE || n > SIZE_MAX / sizeof(double)) {
        for (size_t i = 0; i < n; i++) v[i] = hrl_rbuf_f64(r);
        return;
    }
    hrl_rbuf_bytes(r, v, n * sizeof(double)); /* zeros and err when too short, as one by one */
    if (!r->bad[0])
        for (size_t i = 0; i < n; i++)
            if (!isfinite(v[i])) {
                describe(r->bad, sizeof r->bad, &r->at);
                break;
            }
}

/* CRC-32 (IEEE 802.3, reflected, the zlib one), slicing by 8: eight tables built once per process,
 * eight bytes per step. The same values as the bytewise form (tests/unit/test_serial.c checks). */
static uint32_t crc_t[8][256];
static pthread_once_t crc_once = PTHREAD_ONCE_INIT;

static void crc_init(void)
{
    for (uint32_t i = 0; i < 256; i++) {
        uint32_t c = i;
        for (int k = 0; k < 8; k++) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        crc_t[0][i] = c;
    }
    for (uint32_t i = 0; i < 256; i++)
        for (int s = 1; s < 8; s++) crc_t[s][i] = (crc_t[s - 1][i] >> 8) ^ crc_t[0][crc_t[s - 1][i] & 0xff];
}

uint32_t hrl_crc32(uint32_t crc, const void *p, size_t n)
{
    pthread_once(&crc_once, crc_init);
    const uint8_t *b = p;
    crc = ~crc;
    while (n >= 8) {
        uint32_t lo = crc ^ ((uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 |
                             (uint32_t)b[3] << 24);
        uint32_t hi = (uint32_t)b[4] | (uint32_t)b[5] << 8 | (uint32_t)b[6] << 16 |
                      (uint32_t)b[7] << 24;
        crc = crc_t[7][lo & 0xff] ^ crc_t[6][(lo >> 8) & 0xff] ^ crc_t[5][(lo >> 16) & 0xff] ^
              crc_t[4][lo >> 24] ^ crc_t[3][hi & 0xff] ^ crc_t[2][(hi >> 8) & 0xff] ^
              crc_t[1][(hi >> 16) & 0xff] ^ crc_t[0][hi >> 24];
        b += 8;
        n -= 8;
    }
    while (n--) crc = crc_t[0][(crc ^ *b++) & 0xff] ^ (crc >> 8);
    return ~crc;
}

int hrl_ser_write_block(FILE *f, const char magic[4], uint32_t version, const hrl_wbuf_t *payload)
{
    if (payload->oom) return -1;
    if (payload->bad[0]) {
        snprintf(refusal, sizeof refusal, "%.4s checkpoint not written: non-finite value in %s", magic,
                 payload->bad);
        errno = EDOM;
        return -1;
    }
    hrl_wbuf_t h;
    hrl_wbuf_init(&h);
    hrl_wbuf_bytes(&h, magic, 4);
    hrl_wbuf_u32(&h, version);
    hrl_wbuf_u64(&h, payload->len);
    if (h.oom) return -1;
    uint32_t crc = hrl_crc32(0, h.buf, h.len);
    crc = hrl_crc32(crc, payload->buf, payload->len);
    uint8_t c[4];
    for (int i = 0; i < 4; i++) c[i] = (uint8_t)(crc >> (8 * i));
    int ok = fwrite(h.buf, 1, h.len, f) == h.len &&
             (payload->len == 0 || fwrite(payload->buf, 1, payload->len, f) == payload->len) &&
             fwrite(c, 1, 4, f) == 4;
    hrl_wbuf_free(&h);
    return ok ? 0 : -1;
}

int hrl_ser_read_block(FILE *f, const char magic[4], uint32_t version, uint8_t **payload,
                       size_t *len, char *err, size_t errlen)
{
    *payload = NULL;
    *len = 0;
    /* what is left in f: a FIFO, pipe or device has no end to count on (reading one hung) */
    int fd = fileno(f);
    off_t size = -1;
    if (fd >= 0) {
        struct stat sb;
        if (fstat(fd, &sb) < 0 || !S_ISREG(sb.st_mode)) {
            snprintf(err, errlen, "%.4s checkpoint: not a regular file", magic);
            return -1;
        }
        size = sb.st_size;
    }
    off_t here = ftello(f);
    if (here >= 0 && size < 0 && fseeko(f, 0, SEEK_END) == 0) { /* a memory stream */
        size = ftello(f);
        if (fseeko(f, here, SEEK_SET) != 0) size = -1;
    }
    if (here < 0 || size < here) {
        snprintf(err, errlen, "%.4s checkpoint: cannot tell its size", magic);
        return -1;
    }
    uint64_t left = (uint64_t)(size - here);
    uint8_t h[16];
    size_t got = fread(h, 1, sizeof h, f);
    if (got < 4 || memcmp(h, magic, 4) != 0) {
        snprintf(err, errlen, "not a %.4s checkpoint (bad magic)", magic);
        return -1;
    }
    if (got < sizeof h) {
        snprintf(err, errlen, "%.4s checkpoint truncated in its header", magic);
        return -1;
    }
    hrl_rbuf_t r;
    hrl_rbuf_init(&r, h + 4, 12);
    uint32_t ver = hrl_rbuf_u32(&r);
    uint64_t n = hrl_rbuf_u64(&r);
    if (ver != version) {
        snprintf(err, errlen, "%.4s checkpoint has version %u, this build reads %u", magic, ver,
                 version);
        return -1;
    }
    if (n > HRL_SER_MAX_PAYLOAD || n + 4 > left - 16) { /* left >= 16: the header was read */
        snprintf(err, errlen,
                 "%.4s checkpoint truncated or damaged: its length field claims %llu bytes%s, %llu "
                 "bytes are left after its header",
                 magic, (unsigned long long)n, n > HRL_SER_MAX_PAYLOAD ? " (beyond the limit)" : "",
                 (unsigned long long)(left - 16));
        return -1;
    }
    uint8_t *p = malloc(n ? n : 1);
    if (!p) {
        snprintf(err, errlen, "out of memory reading a %.4s checkpoint", magic);
        return -1;
    }
    uint8_t c[4];
    if (fread(p, 1, n, f) != n || fread(c, 1, 4, f) != 4) {
        free(p);
        snprintf(err, errlen, "%.4s checkpoint truncated", magic);
        return -1;
    }
    uint32_t want = (uint32_t)c[0] | (uint32_t)c[1] << 8 | (uint32_t)c[2] << 16 |
                    (uint32_t)c[3] << 24;
    uint32_t crc = hrl_crc32(hrl_crc32(0, h, sizeof h), p, n);
    if (crc != want) {
        free(p);
        snprintf(err, errlen, "%.4s checkpoint damaged (checksum mismatch)", magic);
        return -1;
    }
    *payload = p;
    *len = n;
    return 0;
}

void hrl_wbuf_rng(hrl_wbuf_t *w, const hrl_rng_t *g)
{
    for (int i = 0; i < 4; i++) hrl_wbuf_u64(w, g->s[i]);
    hrl_wbuf_f64(w, g->spare);
    hrl_wbuf_i32(w, g->has_spare);
}

void hrl_rbuf_rng(hrl_rbuf_t *r, hrl_rng_t *g)
{
    memset(g, 0, sizeof *g);
    for (int i = 0; i < 4; i++) g->s[i] = hrl_rbuf_u64(r);
    g->spare = hrl_rbuf_f64(r);
    g->has_spare = hrl_rbuf_flag(r);
}

int64_t hrl_ser_peek_i32(FILE *f, const char magic[4], uint32_t version, int index)
{
    uint8_t *buf;
    size_t len;
    char err[128];
    if (hrl_ser_read_block(f, magic, version, &buf, &len, err, sizeof err) < 0) return -1;
    hrl_rbuf_t r;
    hrl_rbuf_init(&r, buf, len);
    int32_t v = 0;
    for (int i = 0; i <= index; i++) v = hrl_rbuf_i32(&r);
    int bad = r.err;
    free(buf);
    return bad ? -1 : v;
}


int hrl_ser_expect_end(FILE *f, const char *what, char *err, size_t errlen)
{
    if (getc(f) == EOF) return 0;
    snprintf(err, errlen, "trailing bytes after a complete %s checkpoint", what);
    return -1;
}
