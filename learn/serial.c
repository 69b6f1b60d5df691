/* Checkpoint framing: fields are written one by one in little-endian order (never a struct dump),
 * and each block carries its length and a CRC32 so that damage is found before parsing. */
#include "learn/serial.h"

#include <stdlib.h>
#include <string.h>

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
    uint64_t u;
    memcpy(&u, &v, 8);
    hrl_wbuf_u64(w, u);
}

void hrl_wbuf_f64s(hrl_wbuf_t *w, const double *v, size_t n)
{
    for (size_t i = 0; i < n; i++) hrl_wbuf_f64(w, v[i]);
}

void hrl_rbuf_init(hrl_rbuf_t *r, const void *p, size_t len)
{
    r->p = p;
    r->len = len;
    r->pos = 0;
    r->err = 0;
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
    return v;
}

void hrl_rbuf_f64s(hrl_rbuf_t *r, double *v, size_t n)
{
    for (size_t i = 0; i < n; i++) v[i] = hrl_rbuf_f64(r);
}

uint32_t hrl_crc32(uint32_t crc, const void *p, size_t n)
{
    /* the table costs 2 us to build; checkpoints are rare, so no global state is worth it */
    uint32_t t[256];
    for (uint32_t i = 0; i < 256; i++) {
        uint32_t c = i;
        for (int k = 0; k < 8; k++) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        t[i] = c;
    }
    const uint8_t *b = p;
    crc = ~crc;
    for (size_t i = 0; i < n; i++) crc = t[(crc ^ b[i]) & 0xff] ^ (crc >> 8);
    return ~crc;
}

int hrl_ser_write_block(FILE *f, const char magic[4], uint32_t version, const hrl_wbuf_t *payload)
{
    if (payload->oom) return -1;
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
    if (n > HRL_SER_MAX_PAYLOAD) {
        snprintf(err, errlen, "%.4s checkpoint damaged (length field %llu)", magic,
                 (unsigned long long)n);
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
    g->has_spare = hrl_rbuf_i32(r) != 0;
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
