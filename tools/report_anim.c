/* hrl-report's animations (see report_anim.h). */
#include "tools/report_anim.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

const uint8_t hrl_anim_palette[HRL_ANIM_COLOURS][3] = {
    [HRL_ANIM_BG] = {255, 255, 255},        [HRL_ANIM_GROUND] = {128, 96, 64},
    [HRL_ANIM_BODY] = {48, 48, 48},         [HRL_ANIM_FOOT] = {112, 112, 112},
    [HRL_ANIM_HEAD] = {192, 48, 32},        [HRL_ANIM_GHOST] = {150, 180, 235},
    [HRL_ANIM_GHOST_HEAD] = {48, 96, 192},  [HRL_ANIM_TEXT] = {0, 0, 0},
    [HRL_ANIM_BAR] = {96, 128, 176},
};

int hrl_canvas_init(hrl_canvas_t *c, int w, int h)
{
    c->w = w;
    c->h = h;
    c->px = w > 0 && h > 0 ? calloc((size_t)w * (size_t)h, 1) : NULL;
    return c->px ? 0 : -1;
}

void hrl_canvas_free(hrl_canvas_t *c)
{
    free(c->px);
    c->px = NULL;
}

static void put(hrl_canvas_t *c, int x, int y, uint8_t col)
{
    if (x >= 0 && y >= 0 && x < c->w && y < c->h) c->px[(size_t)y * (size_t)c->w + (size_t)x] = col;
}

/* Every pixel within r of the segment (x0, y0)-(x1, y1). */
static void segment(hrl_canvas_t *c, double x0, double y0, double x1, double y1, double r,
                    uint8_t col)
{
    int xa = (int)floor(fmin(x0, x1) - r), xb = (int)ceil(fmax(x0, x1) + r);
    int ya = (int)floor(fmin(y0, y1) - r), yb = (int)ceil(fmax(y0, y1) + r);
    if (xa < 0) xa = 0;
    if (ya < 0) ya = 0;
    if (xb >= c->w) xb = c->w - 1;
    if (yb >= c->h) yb = c->h - 1;
    double dx = x1 - x0, dy = y1 - y0, len2 = dx * dx + dy * dy;
    for (int y = ya; y <= yb; y++)
        for (int x = xa; x <= xb; x++) {
            double u = len2 > 0 ? ((x - x0) * dx + (y - y0) * dy) / len2 : 0;
            u = u < 0 ? 0 : u > 1 ? 1 : u;
            double ex = x - (x0 + u * dx), ey = y - (y0 + u * dy);
            if (ex * ex + ey * ey <= r * r) put(c, x, y, col);
        }
}

static void disc(hrl_canvas_t *c, double x, double y, double r, uint8_t col)
{
    segment(c, x, y, x, y, r, col);
}

/* A 3 x 5 font of our own for the digits and the few signs the pictures print. */
static const char *glyph(char ch)
{
    switch (ch) {
    case '0': return "111101101101111";
    case '1': return "010110010010111";
    case '2': return "111001111100111";
    case '3': return "111001111001111";
    case '4': return "101101111001001";
    case '5': return "111100111001111";
    case '6': return "111100111101111";
    case '7': return "111001001001001";
    case '8': return "111101111101111";
    case '9': return "111101111001111";
    case '.': return "000000000000010";
    case 's': return "000011100001110";
    case '#': return "101111101111101";
    case '/': return "001001010100100";
    default: return "000000000000000";
    }
}

static void text(hrl_canvas_t *c, int x, int y, int scale, const char *s, uint8_t col)
{
    for (; *s; s++, x += 4 * scale) {
        const char *g = glyph(*s);
        for (int r = 0; r < 5; r++)
            for (int k = 0; k < 3; k++)
                if (g[r * 3 + k] == '1')
                    for (int a = 0; a < scale; a++)
                        for (int b = 0; b < scale; b++) put(c, x + k * scale + b, y + r * scale + a, col);
    }
}

static void stick_bounds(const hrl_robot_t *robot, const double th[3], double *lo, double *hi)
{
    hrl_report_stick_t st;
    hrl_report_stick(robot, th, 0, &st);
    for (int i = 0; i < 5; i++) {
        lo[0] = fmin(lo[0], st.foot[i][0]), hi[0] = fmax(hi[0], st.foot[i][0]);
        lo[1] = fmin(lo[1], st.foot[i][1]), hi[1] = fmax(hi[1], st.foot[i][1]);
    }
    for (int i = 0; i < 4; i++) {
        lo[0] = fmin(lo[0], st.chain[i][0]), hi[0] = fmax(hi[0], st.chain[i][0]);
        lo[1] = fmin(lo[1], st.chain[i][1]), hi[1] = fmax(hi[1], st.chain[i][1]);
    }
}

void hrl_anim_fit(const hrl_robot_t *robot, const hrl_report_trace_t *t, double window_s, int w,
                  int h, hrl_anim_map_t *m)
{
    double lo[2] = {0, 0}, hi[2] = {0, 0};
    const double L = hrl_robot_total_length(robot);
    for (size_t i = 0; i < t->n && t->s[i].tick * 1e-3 <= window_s + 1e-9; i++)
        stick_bounds(robot, t->s[i].theta, lo, hi);
    for (size_t i = 0; i < t->nsg; i++) {
        double th[3];
        hrl_kin_theta_from_posture(robot, t->sg[i].posture, th);
        stick_bounds(robot, th, lo, hi);
    }
    if (hi[1] < L) hi[1] = L; /* room for the upright robot even if the trace never got there */
    const double margin = 0.08 * L, top = 30; /* px for the time and the trial number */
    double sx = (w - 20) / (hi[0] - lo[0] + 2 * margin);
    double sz = (h - top - 20) / (hi[1] - fmin(lo[1], 0) + 2 * margin);
    m->scale = fmin(sx, sz);
    m->x0 = 0.5 * w - m->scale * 0.5 * (lo[0] + hi[0]);
    m->ground = h - 12 - m->scale * (margin - fmin(lo[1], 0));
}

size_t hrl_anim_frame_count(double window_s, int fps)
{
    if (!(window_s >= 0) || fps < 1) return 0;
    return (size_t)floor(window_s * fps + 1e-9) + 1;
}

size_t hrl_anim_sample_at(const hrl_report_trace_t *tr, double t)
{
    size_t lo = 0, hi = tr->n; /* the first sample later than t, by bisection */
    int64_t tick = (int64_t)floor(t * 1000 + 1e-6);
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (tr->s[mid].tick <= tick) lo = mid + 1;
        else hi = mid;
    }
    return lo ? lo - 1 : 0;
}

long hrl_anim_subgoal_at(const hrl_report_trace_t *tr, double t)
{
    long k = -1;
    int64_t tick = (int64_t)floor(t * 1000 + 1e-6);
    for (size_t i = 0; i < tr->nsg; i++)
        if (tr->sg[i].tick <= tick) k = (long)i;
    return k;
}

static void figure(hrl_canvas_t *c, const hrl_anim_map_t *m, const hrl_robot_t *robot,
                   const double th[3], int ghost)
{
    hrl_report_stick_t st;
    hrl_report_stick(robot, th, 0, &st);
    const double s = m->scale;
#define PX(p) (m->x0 + s * (p)[0]), (m->ground - s * (p)[1])
    uint8_t body = ghost ? HRL_ANIM_GHOST : HRL_ANIM_BODY;
    uint8_t foot = ghost ? HRL_ANIM_GHOST : HRL_ANIM_FOOT;
    for (int i = 0; i < 4; i++) segment(c, PX(st.foot[i]), PX(st.foot[i + 1]), 1.5, foot);
    for (int i = 0; i < 3; i++) segment(c, PX(st.chain[i]), PX(st.chain[i + 1]), ghost ? 2 : 3, body);
    disc(c, PX(st.chain[3]), ghost ? 5 : 6, ghost ? HRL_ANIM_GHOST_HEAD : HRL_ANIM_HEAD);
#undef PX
}

void hrl_anim_draw(hrl_canvas_t *c, const hrl_anim_map_t *m, const hrl_robot_t *robot,
                   const hrl_report_trace_t *tr, double t, double window_s)
{
    memset(c->px, HRL_ANIM_BG, (size_t)c->w * (size_t)c->h);
    segment(c, 0, m->ground + 1, c->w - 1, m->ground + 1, 1, HRL_ANIM_GROUND);
    long g = hrl_anim_subgoal_at(tr, t);
    if (g >= 0) {
        double th[3];
        hrl_kin_theta_from_posture(robot, tr->sg[g].posture, th);
        figure(c, m, robot, th, 1);
    }
    if (tr->n) figure(c, m, robot, tr->s[hrl_anim_sample_at(tr, t)].theta, 0);
    char buf[64];
    snprintf(buf, sizeof buf, "%.2fs", t);
    text(c, 8, 8, 3, buf, HRL_ANIM_TEXT);
    snprintf(buf, sizeof buf, "#%d", tr->trial);
    text(c, c->w - 8 - (int)strlen(buf) * 12, 8, 3, buf, HRL_ANIM_TEXT);
    /* the sub-goal's number, in its blue, under the time */
    if (g >= 0) {
        snprintf(buf, sizeof buf, "%d", tr->sg[g].step);
        text(c, 8, 28, 2, buf, HRL_ANIM_GHOST_HEAD);
    }
    int bar = window_s > 0 ? (int)((c->w - 1) * fmin(1, t / window_s)) : 0;
    for (int y = c->h - 5; y < c->h - 1; y++)
        for (int x = 0; x <= bar; x++) put(c, x, y, HRL_ANIM_BAR);
}

/* ---- GIF89a ----------------------------------------------------------------------------------- */

struct hrl_gif {
    FILE *f;
    int w, h, bits, failed;
    /* LZW state: codes of (prefix, pixel) pairs in an open-addressed table */
    int32_t key[8192];
    int16_t val[8192];
    uint32_t acc;
    int nacc;
    uint8_t block[256];
    int nblock;
};

static void out(hrl_gif_t *g, const void *p, size_t n)
{
    if (!g->failed && fwrite(p, 1, n, g->f) != n) g->failed = 1;
}
static void out16(hrl_gif_t *g, int v)
{
    uint8_t b[2] = {(uint8_t)(v & 0xff), (uint8_t)(v >> 8)};
    out(g, b, 2);
}

hrl_gif_t *hrl_gif_begin(FILE *f, int w, int h, const uint8_t palette[][3], int ncolours)
{
    if (!f || w < 1 || h < 1 || w > 65535 || h > 65535 || ncolours < 2 || ncolours > 256) {
        errno = EINVAL;
        return NULL;
    }
    hrl_gif_t *g = calloc(1, sizeof *g);
    if (!g) return NULL;
    g->f = f;
    g->w = w;
    g->h = h;
    g->bits = 1;
    while ((1 << g->bits) < ncolours) g->bits++;
    out(g, "GIF89a", 6);
    out16(g, w);
    out16(g, h);
    uint8_t flags[3] = {(uint8_t)(0x80 | (g->bits - 1) << 4 | (g->bits - 1)), 0, 0};
    out(g, flags, 3); /* global colour table, background 0, square pixels */
    for (int i = 0; i < (1 << g->bits); i++) {
        uint8_t rgb[3] = {0, 0, 0};
        if (i < ncolours) memcpy(rgb, palette[i], 3);
        out(g, rgb, 3);
    }
    /* loop for ever (the NETSCAPE2.0 application extension) */
    out(g, "\x21\xff\x0bNETSCAPE2.0\x03\x01\x00\x00\x00", 19);
    return g;
}

static void flush_block(hrl_gif_t *g)
{
    if (!g->nblock) return;
    uint8_t n = (uint8_t)g->nblock;
    out(g, &n, 1);
    out(g, g->block, (size_t)g->nblock);
    g->nblock = 0;
}

static void emit(hrl_gif_t *g, int code, int size)
{
    g->acc |= (uint32_t)code << g->nacc;
    g->nacc += size;
    while (g->nacc >= 8) {
        g->block[g->nblock++] = (uint8_t)(g->acc & 0xff);
        g->acc >>= 8;
        g->nacc -= 8;
        if (g->nblock == 255) flush_block(g);
    }
}

int hrl_gif_frame(hrl_gif_t *g, const uint8_t *px, int delay_cs)
{
    /* graphic control extension: the frame's delay, no transparency; then the image descriptor */
    uint8_t gce[8] = {0x21, 0xf9, 4, 0, (uint8_t)(delay_cs & 0xff), (uint8_t)(delay_cs >> 8), 0, 0};
    out(g, gce, 8);
    uint8_t id[10] = {0x2c, 0, 0, 0, 0, (uint8_t)(g->w & 0xff), (uint8_t)(g->w >> 8),
                      (uint8_t)(g->h & 0xff), (uint8_t)(g->h >> 8), 0};
    out(g, id, 10);
    const int min = g->bits < 2 ? 2 : g->bits, clear = 1 << min, eoi = clear + 1;
    uint8_t m = (uint8_t)min;
    out(g, &m, 1);
    g->acc = 0;
    g->nacc = 0;
    g->nblock = 0;
    int size = min + 1, next = eoi + 1;
    memset(g->key, 0xff, sizeof g->key);
    emit(g, clear, size);
    const size_t n = (size_t)g->w * (size_t)g->h;
    int cur = px[0];
    for (size_t i = 1; i < n; i++) {
        int k = px[i];
        int32_t key = cur << 8 | k;
        uint32_t hsh = ((uint32_t)key * 2654435761u) >> 19; /* 13 bits */
        while (g->key[hsh] != -1 && g->key[hsh] != key) hsh = (hsh + 1) & 8191;
        if (g->key[hsh] == key) {
            cur = g->val[hsh];
            continue;
        }
        emit(g, cur, size);
        /* the decoder adds each code one code later than we do: widen when it will need to */
        g->key[hsh] = key;
        g->val[hsh] = (int16_t)next++;
        if (next > (1 << size) && size < 12) size++;
        if (next == 4096) {
            emit(g, clear, size);
            memset(g->key, 0xff, sizeof g->key);
            size = min + 1;
            next = eoi + 1;
        }
        cur = k;
    }
    emit(g, cur, size);
    emit(g, eoi, size);
    if (g->nacc > 0) {
        g->block[g->nblock++] = (uint8_t)(g->acc & 0xff);
        g->acc = 0;
        g->nacc = 0;
        if (g->nblock == 255) flush_block(g);
    }
    flush_block(g);
    out(g, "", 1); /* block terminator */
    return g->failed ? -1 : 0;
}

int hrl_gif_end(hrl_gif_t *g)
{
    out(g, ";", 1);
    int rc = g->failed ? -1 : 0;
    free(g);
    return rc;
}

long hrl_anim_write_gif(const char *path, const hrl_robot_t *robot, const hrl_report_trace_t *tr,
                        double window_s, int fps, int w, int h, hrl_anim_map_t *map)
{
    if (!tr->n || fps < 1 || 100 % fps || !(window_s >= 0)) {
        errno = EINVAL;
        return -1;
    }
    hrl_anim_map_t m;
    hrl_anim_fit(robot, tr, window_s, w, h, &m);
    if (map) *map = m;
    hrl_canvas_t c;
    if (hrl_canvas_init(&c, w, h)) return -1;
    FILE *f = fopen(path, "wb");
    if (!f) {
        int e = errno;
        hrl_canvas_free(&c);
        errno = e;
        return -1;
    }
    hrl_gif_t *g = hrl_gif_begin(f, w, h, hrl_anim_palette, HRL_ANIM_COLOURS);
    size_t nf = hrl_anim_frame_count(window_s, fps);
    int failed = !g;
    for (size_t k = 0; !failed && k < nf; k++) {
        hrl_anim_draw(&c, &m, robot, tr, (double)k / fps, window_s);
        failed = hrl_gif_frame(g, c.px, 100 / fps) != 0;
    }
    if (g && hrl_gif_end(g)) failed = 1;
    if (fclose(f)) failed = 1;
    hrl_canvas_free(&c);
    if (failed) {
        errno = errno ? errno : EIO;
        return -1;
    }
    return (long)nf;
}
