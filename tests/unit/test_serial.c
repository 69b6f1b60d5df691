/* Unit tests of the checkpoint format (learn/serial.c) and of the loaders and savers on top of it
 * (issue 17): a claimed block length is checked against the bytes in the file before anything is
 * allocated; only regular files are read (a FIFO or a pipe hung); trailing bytes after a complete
 * checkpoint are refused; a NaN/Inf in learned state is refused on save and on load, naming where;
 * a flag that is not 0/1 is refused, so that whatever loads re-saves to the same bytes. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common/config.h"
#include "learn/actor_critic.h"
#include "learn/ingnet.h"
#include "learn/lower.h"
#include "learn/node/ckpt.h"
#include "learn/node/learner_node.h"
#include "learn/node/planner_node.h"
#include "learn/qlambda.h"
#include "learn/serial.h"

static char dir[64];

static void setup(void)
{
    snprintf(dir, sizeof dir, "/tmp/hrl_ser_XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(dir));
}
static void teardown(void)
{
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    ck_assert_int_eq(system(cmd), 0);
}

static void put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}
static void put_u64(uint8_t *p, uint64_t v)
{
    for (int i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i));
}
static uint64_t get_u64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; i++) v |= (uint64_t)p[i] << (8 * i);
    return v;
}

/* recomputes the CRC of every whole block, as a deliberate edit of a checkpoint would */
static void reseal(uint8_t *b, size_t n)
{
    size_t o = 0;
    while (o + 16 <= n) {
        uint64_t len = get_u64(b + o + 8);
        if (len > n - o - 16 || n - o - 16 - len < 4) return;
        put_u32(b + o + 16 + len, hrl_crc32(0, b + o, 16 + len));
        o += 16 + len + 4;
    }
}

/* the offset in b of the 8 bytes of double v (the first occurrence), or -1 */
static long find_f64(const uint8_t *b, size_t n, double v)
{
    uint8_t k[8];
    memcpy(k, &v, 8);
    for (size_t i = 0; i + 8 <= n; i++)
        if (!memcmp(b + i, k, 8)) return (long)i;
    return -1;
}

static hrl_lower_t *small_lower(double w0)
{
    hrl_lower_params_t p;
    hrl_lower_params_default(&p);
    p.max_modules = 4;
    p.ac.capacity = 8;
    hrl_lower_t *l = hrl_lower_new(&p, 6, 2, 7);
    ck_assert_ptr_nonnull(l);
    hrl_ac_t *ac = hrl_lower_module(l, 5);
    ck_assert_ptr_nonnull(ac);
    const double x[6] = {0.1, 0.2, 0.3, 0.0, 0.0, 0.0};
    const double w[1] = {w0}, wa[2] = {0.25, -0.5};
    ck_assert_int_eq(hrl_ingnet_add(hrl_ac_critic(ac), x, w), 0);
    ck_assert_int_eq(hrl_ingnet_add(hrl_ac_actor(ac), x, wa), 0);
    return l;
}

static size_t lower_bytes(const hrl_lower_t *l, char **buf)
{
    size_t n;
    FILE *f = open_memstream(buf, &n);
    ck_assert_int_eq(hrl_lower_save(l, f), 0);
    fclose(f);
    return n;
}

/* a 25-byte file claiming a 1 GiB block: the reader allocated the claim, then found it truncated */
/* Issue 19: the CRC is sliced by 8 and arrays of doubles are copied whole; the bytes and the checksum
 * must be those of the bytewise definitions, for every length, alignment and split of a stream. */
static uint32_t crc_bytewise(uint32_t crc, const uint8_t *b, size_t n)
{
    crc = ~crc;
    for (size_t i = 0; i < n; i++) {
        crc ^= b[i];
        for (int k = 0; k < 8; k++) crc = (crc & 1) ? 0xEDB88320u ^ (crc >> 1) : crc >> 1;
    }
    return ~crc;
}

START_TEST(crc_is_crc32)
{
    ck_assert_uint_eq(hrl_crc32(0, "123456789", 9), 0xCBF43926u); /* the standard check value */
    ck_assert_uint_eq(hrl_crc32(0, "", 0), 0u);
    uint8_t buf[300];
    uint32_t x = 12345;
    for (size_t i = 0; i < sizeof buf; i++) buf[i] = (uint8_t)((x = x * 1103515245u + 12345u) >> 16);
    for (size_t off = 0; off < 9; off++)
        for (size_t n = 0; n + off <= 140; n++) {
            uint32_t want = crc_bytewise(0, buf + off, n);
            ck_assert_uint_eq(hrl_crc32(0, buf + off, n), want);
            for (size_t cut = 0; cut <= n; cut += 7) /* a CRC carried across two calls */
                ck_assert_uint_eq(hrl_crc32(hrl_crc32(0, buf + off, cut), buf + off + cut, n - cut), want);
        }
}
END_TEST

START_TEST(f64s_are_f64_by_f64)
{
    double v[37];
    for (int i = 0; i < 37; i++) v[i] = (i - 18) * 1.37e-3 + (i % 5 ? 0.0 : 5e-324 * i);
    v[36] = -0.0;
    for (int bad = -1; bad < 37; bad += 12) {
        hrl_wbuf_t a, b;
        hrl_wbuf_init(&a);
        hrl_wbuf_init(&b);
        double w[37];
        memcpy(w, v, sizeof v);
        if (bad >= 0) w[bad] = bad % 2 ? NAN : -INFINITY;
        hrl_wbuf_i32(&a, 7);
        hrl_wbuf_i32(&b, 7); /* an offset of 4: copies need not be aligned */
        a.at.field = b.at.field = "weights";
        for (int i = 0; i < 37; i++) hrl_wbuf_f64(&a, w[i]);
        hrl_wbuf_f64s(&b, w, 37);
        ck_assert_uint_eq(a.len, b.len);
        ck_assert_int_eq(memcmp(a.buf, b.buf, a.len), 0);
        ck_assert_str_eq(a.bad, b.bad);
        ck_assert_int_eq(bad >= 0, b.bad[0] != 0);
        hrl_rbuf_t r;
        double back[37];
        hrl_rbuf_init(&r, b.buf, b.len);
        ck_assert_int_eq(hrl_rbuf_i32(&r), 7);
        r.at.field = "weights";
        hrl_rbuf_f64s(&r, back, 37);
        ck_assert_int_eq(r.err, 0);
        ck_assert_int_eq(memcmp(back, w, sizeof w), 0);
        ck_assert_int_eq(bad >= 0, r.bad[0] != 0);
        hrl_rbuf_init(&r, b.buf, b.len - 1); /* one byte short: an error, zeros, nothing read */
        hrl_rbuf_i32(&r);
        hrl_rbuf_f64s(&r, back, 37);
        ck_assert_int_ne(r.err, 0);
        hrl_wbuf_free(&a);
        hrl_wbuf_free(&b);
    }
}
END_TEST

START_TEST(claimed_length_checked_before_allocating)
{
    uint8_t b[25] = "TEST";
    put_u32(b + 4, 1);
    put_u64(b + 8, (uint64_t)1 << 30);
    FILE *f = fmemopen(b, sizeof b, "rb");
    uint8_t *p = (uint8_t *)1;
    size_t len = 99;
    char err[256] = "";
    ck_assert_int_eq(hrl_ser_read_block(f, "TEST", 1, &p, &len, err, sizeof err), -1);
    fclose(f);
    ck_assert_ptr_null(p);
    ck_assert_msg(strstr(err, "1073741824") && strstr(err, "9 bytes are left"), "%s", err);
    /* the same in a real file */
    char path[128];
    snprintf(path, sizeof path, "%s/claim.ckpt", dir);
    f = fopen(path, "wb");
    fwrite(b, 1, sizeof b, f);
    fclose(f);
    f = fopen(path, "rb");
    ck_assert_int_eq(hrl_ser_read_block(f, "TEST", 1, &p, &len, err, sizeof err), -1);
    fclose(f);
    ck_assert_msg(strstr(err, "9 bytes are left"), "%s", err);
}
END_TEST

/* a pipe never ends: the reader waited for the claimed bytes forever */
START_TEST(pipe_refused)
{
    int fd[2];
    ck_assert_int_eq(pipe(fd), 0);
    uint8_t b[16] = "TEST";
    put_u32(b + 4, 1);
    put_u64(b + 8, 100);
    ck_assert_int_eq(write(fd[1], b, sizeof b), (ssize_t)sizeof b);
    FILE *f = fdopen(fd[0], "rb");
    uint8_t *p;
    size_t len;
    char err[256] = "";
    ck_assert_int_eq(hrl_ser_read_block(f, "TEST", 1, &p, &len, err, sizeof err), -1);
    ck_assert_msg(strstr(err, "not a regular file"), "%s", err);
    fclose(f);
    close(fd[1]);
}
END_TEST

/* --resume naming a FIFO blocked in open() */
START_TEST(fifo_checkpoint_refused)
{
    char fifo[128], path[256], err[512] = "";
    snprintf(fifo, sizeof fifo, "%s/learner.ckpt", dir);
    ck_assert_int_eq(mkfifo(fifo, 0600), 0);
    FILE *f = hrl_ckpt_open(fifo, 0, path, sizeof path, err, sizeof err);
    ck_assert_ptr_null(f);
    ck_assert_msg(strstr(err, "not a regular file"), "%s", err);
    ck_assert_ptr_null(strchr(err, '\n'));
    /* and as the newest of a folder's pair: no hang, no pair */
    char lp[4200], pp[4200];
    ck_assert_int_eq(hrl_ckpt_pick(dir, lp, pp, sizeof lp, err, sizeof err), -1);
}
END_TEST

static void init_nodes(hrl_cfg_t **cfg, hrl_learner_t *ln, hrl_planner_t *pl)
{
    *cfg = hrl_cfg_new();
    ck_assert_int_eq(hrl_learner_init(ln, *cfg, 1), 0);
    ck_assert_int_eq(hrl_planner_init(pl, *cfg, 1), 0);
}

/* a complete checkpoint followed by anything was accepted */
START_TEST(trailing_bytes_refused)
{
    hrl_cfg_t *cfg;
    static hrl_learner_t ln;
    static hrl_planner_t pl;
    init_nodes(&cfg, &ln, &pl);
    for (int which = 0; which < 2; which++) {
        char *buf = NULL;
        size_t n;
        FILE *f = open_memstream(&buf, &n);
        ck_assert_int_eq(which ? hrl_planner_save(&pl, f) : hrl_learner_save(&ln, f), 0);
        fclose(f);
        /* exactly: loads, and saves again to the same bytes */
        f = fmemopen(buf, n, "rb");
        char err[512] = "";
        int rc = which ? hrl_planner_load(&pl, f, err, sizeof err) : hrl_learner_load(&ln, f, err, sizeof err);
        ck_assert_msg(rc == 0, "%s", err);
        fclose(f);
        char *again = NULL;
        size_t n2;
        f = open_memstream(&again, &n2);
        ck_assert_int_eq(which ? hrl_planner_save(&pl, f) : hrl_learner_save(&ln, f), 0);
        fclose(f);
        ck_assert_uint_eq(n2, n);
        ck_assert(!memcmp(again, buf, n));
        free(again);
        /* one byte more */
        buf = realloc(buf, n + 1);
        buf[n] = 'x';
        f = fmemopen(buf, n + 1, "rb");
        rc = which ? hrl_planner_load(&pl, f, err, sizeof err) : hrl_learner_load(&ln, f, err, sizeof err);
        fclose(f);
        ck_assert_int_eq(rc, -1);
        ck_assert_msg(strstr(err, "trailing"), "%s", err);
        free(buf);
    }
    hrl_learner_free(&ln);
    hrl_planner_free(&pl);
    hrl_cfg_free(cfg);
}
END_TEST

static int write_learner(FILE *f, void *ctx) { return hrl_learner_save(ctx, f); }

/* a diverged learner (a NaN weight) was saved, and would have been resumed */
START_TEST(non_finite_not_saved)
{
    hrl_lower_t *l = small_lower(0.125);
    hrl_ac_t *ac = hrl_lower_find(l, 5);
    hrl_ingnet_weights(hrl_ac_critic(ac))[0] = NAN;
    char *buf = NULL;
    size_t n;
    FILE *f = open_memstream(&buf, &n);
    ck_assert_int_eq(hrl_lower_save(l, f), -1);
    fclose(f);
    ck_assert_uint_eq(n, 0); /* nothing of it written */
    free(buf);
    ck_assert_msg(strstr(hrl_ser_refusal(), "non-finite") && strstr(hrl_ser_refusal(), "critic weights"),
                  "%s", hrl_ser_refusal());
    /* through the checkpoint writer: the error names it, and no file is left */
    hrl_cfg_t *cfg = hrl_cfg_new();
    static hrl_learner_t ln;
    ck_assert_int_eq(hrl_learner_init(&ln, cfg, 1), 0);
    hrl_lower_free(ln.lower);
    ln.lower = l;
    char err[512] = "";
    ck_assert_int_eq(hrl_ckpt_write(dir, "learner", write_learner, &ln, err, sizeof err), -1);
    ck_assert_msg(strstr(err, "non-finite") && strstr(err, "module 0"), "%s", err);
    char path[256];
    snprintf(path, sizeof path, "%s/learner.ckpt", dir);
    struct stat sb;
    ck_assert_int_ne(stat(path, &sb), 0);
    hrl_learner_free(&ln);
    hrl_cfg_free(cfg);
}
END_TEST

/* a checkpoint with a NaN or an Inf in its learned values loaded */
START_TEST(non_finite_not_loaded)
{
    static const double bad[2] = {NAN, -INFINITY};
    for (int k = 0; k < 2; k++) {
        hrl_lower_t *l = small_lower(0.123456789);
        char *buf = NULL;
        size_t n = lower_bytes(l, &buf);
        hrl_lower_free(l);
        long at = find_f64((uint8_t *)buf, n, 0.123456789);
        ck_assert_int_ge(at, 0);
        memcpy(buf + at, &bad[k], 8);
        reseal((uint8_t *)buf, n);
        FILE *f = fmemopen(buf, n, "rb");
        char err[512] = "";
        l = hrl_lower_load(f, err, sizeof err);
        fclose(f);
        ck_assert_ptr_null(l);
        ck_assert_msg(strstr(err, "non-finite") && strstr(err, "module 0 critic weights"), "%s", err);
        free(buf);
    }
    /* a Q value */
    hrl_ql_params_t qp;
    hrl_ql_params_default(&qp);
    qp.q_init = 0.987654321;
    hrl_ql_t *q = hrl_ql_new(&qp, 3);
    ck_assert_ptr_nonnull(q);
    char *buf = NULL;
    size_t n;
    FILE *f = open_memstream(&buf, &n);
    ck_assert_int_eq(hrl_ql_save(q, f), 0);
    fclose(f);
    hrl_ql_free(q);
    long at = find_f64((uint8_t *)buf, n, 0.987654321);
    ck_assert_int_ge(at, 0);
    double nan = NAN;
    memcpy(buf + at, &nan, 8);
    reseal((uint8_t *)buf, n);
    f = fmemopen(buf, n, "rb");
    char err[512] = "";
    q = hrl_ql_load(f, err, sizeof err);
    fclose(f);
    ck_assert_ptr_null(q);
    ck_assert_msg(strstr(err, "non-finite") && strstr(err, "Q values"), "%s", err);
    free(buf);
}
END_TEST

/* a flag stored as 2 loaded as true and saved as 1: a checkpoint that does not re-save to itself */
START_TEST(flags_are_0_or_1)
{
    hrl_ql_params_t qp;
    hrl_ql_params_default(&qp);
    hrl_ql_t *q = hrl_ql_new(&qp, 3);
    char *buf = NULL;
    size_t n;
    FILE *f = open_memstream(&buf, &n);
    ck_assert_int_eq(hrl_ql_save(q, f), 0);
    fclose(f);
    hrl_ql_free(q);
    /* the payload ends with the RNG's has_spare (i32), then the CRC */
    put_u32((uint8_t *)buf + n - 8, 2);
    reseal((uint8_t *)buf, n);
    f = fmemopen(buf, n, "rb");
    char err[512] = "";
    q = hrl_ql_load(f, err, sizeof err);
    fclose(f);
    ck_assert_msg(q == NULL, "loaded; re-saving would not give the same bytes");
    ck_assert_msg(strstr(err, "Q(lambda)"), "%s", err);
    free(buf);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("serial");
    TCase *t = tcase_create("serial");
    tcase_add_checked_fixture(t, setup, teardown);
    tcase_add_test(t, crc_is_crc32);
    tcase_add_test(t, f64s_are_f64_by_f64);
    tcase_add_test(t, claimed_length_checked_before_allocating);
    tcase_add_test(t, pipe_refused);
    tcase_add_test(t, fifo_checkpoint_refused);
    tcase_add_test(t, trailing_bytes_refused);
    tcase_add_test(t, non_finite_not_saved);
    tcase_add_test(t, non_finite_not_loaded);
    tcase_add_test(t, flags_are_0_or_1);
    suite_add_tcase(s, t);
    SRunner *r = srunner_create(s);
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? 1 : 0;
}
