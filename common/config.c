/* INI configuration: a small table of (section, key, value, origin), filled by inih and --set, read
 * by typed getters that check ranges and mark keys as used. */
#include "common/config.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <ini.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#define CFG_MAX_ENTRIES 1024
#define CFG_ERR_LEN 512

typedef struct {
    char *sec, *key, *val;
    char *origin; /* "file.ini:12" or "--set" */
    bool used;
    int order;    /* order of first read, for dump; 0 = never read */
} cfg_entry_t;

struct hrl_cfg {
    cfg_entry_t e[CFG_MAX_ENTRIES];
    int n;
    int reads;
    char err[CFG_ERR_LEN];
    const char *cur_file; /* while parsing */
    int cur_line;         /* counted by our reader: Debian's inih passes no line numbers */
    int depth;
};

/* Every section any part of the stack reads; a section outside this list is a typo. */
static const char *const known_sections[] = {
    "config", "robot", "sim", "sensors", "servo", "learner", "lower", "upper", "plain", "trial",
    "run", "can", "motor0", "motor1", "pitch", "vrobot", "planner", "lcm", "report", "rt", "probe", NULL};

static char *xstrdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d) memcpy(d, s, n);
    return d;
}

/* An error is one line: control characters of the text it quotes (a --set with a newline) are
 * shown as '?' (found by fuzz_config). */
static void one_line(char *s)
{
    for (; *s; s++)
        if ((unsigned char)*s < 0x20 || *s == 0x7f) *s = '?';
}

static void set_error(hrl_cfg_t *cfg, const char *fmt, ...)
{
    if (cfg->err[0]) return; /* the first error is the one to fix */
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(cfg->err, sizeof cfg->err, fmt, ap);
    va_end(ap);
    one_line(cfg->err);
}

void hrl_cfg_fail(hrl_cfg_t *cfg, const char *fmt, ...)
{
    if (cfg->err[0]) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(cfg->err, sizeof cfg->err, fmt, ap);
    va_end(ap);
    one_line(cfg->err);
}

hrl_cfg_t *hrl_cfg_new(void) { return calloc(1, sizeof(hrl_cfg_t)); }

void hrl_cfg_free(hrl_cfg_t *cfg)
{
    if (!cfg) return;
    for (int i = 0; i < cfg->n; i++) {
        free(cfg->e[i].sec);
        free(cfg->e[i].key);
        free(cfg->e[i].val);
        free(cfg->e[i].origin);
    }
    free(cfg);
}

static cfg_entry_t *find(const hrl_cfg_t *cfg, const char *sec, const char *key)
{
    for (int i = 0; i < cfg->n; i++)
        if (!strcmp(cfg->e[i].sec, sec) && !strcmp(cfg->e[i].key, key))
            return (cfg_entry_t *)&cfg->e[i];
    return NULL;
}

static int put(hrl_cfg_t *cfg, const char *sec, const char *key, const char *val, const char *origin)
{
    cfg_entry_t *e = find(cfg, sec, key);
    if (!e) {
        if (cfg->n >= CFG_MAX_ENTRIES) {
            set_error(cfg, "%s: too many config entries (limit %d)", origin, CFG_MAX_ENTRIES);
            return -1;
        }
        e = &cfg->e[cfg->n++];
        e->sec = xstrdup(sec);
        e->key = xstrdup(key);
    } else {
        free(e->val);
        free(e->origin);
    }
    e->val = xstrdup(val);
    e->origin = xstrdup(origin);
    if (!e->sec || !e->key || !e->val || !e->origin) {
        set_error(cfg, "%s: out of memory", origin);
        return -1;
    }
    return 0;
}

static int on_ini(void *user, const char *sec, const char *key, const char *val)
{
    hrl_cfg_t *cfg = user;
    int line = cfg->cur_line;
    char origin[CFG_ERR_LEN / 2];
    snprintf(origin, sizeof origin, "%s:%d", cfg->cur_file, line);
    if (!sec[0]) {
        set_error(cfg, "%s: key '%s' outside any [section]", origin, key);
        return 0;
    }
    if (!strcmp(sec, "config") && !strcmp(key, "include")) {
        /* relative to the including file; not there, in HRL_CONFIG_PATH's folders in order, then in
         * the installed config folder beside this program's bin/ */
        char path[4096];
        const char *slash = strrchr(cfg->cur_file, '/');
        if (val[0] != '/' && slash)
            snprintf(path, sizeof path, "%.*s/%s", (int)(slash - cfg->cur_file), cfg->cur_file, val);
        else
            snprintf(path, sizeof path, "%s", val);
        const char *search = getenv("HRL_CONFIG_PATH");
        if (val[0] != '/' && access(path, F_OK) != 0) {
            bool found = false;
            for (const char *d = search; d && *d && !found;) {
                size_t n = strcspn(d, ":");
                char cand[4096];
                if (n > 0) {
                    snprintf(cand, sizeof cand, "%.*s/%s", (int)n, d, val);
                    if (access(cand, F_OK) == 0) {
                        snprintf(path, sizeof path, "%s", cand);
                        found = true;
                    }
                }
                d += n + (d[n] == ':');
            }
            if (!found) {
                /* installed: PREFIX/bin/<program> finds PREFIX/share/hrl/config/ (make install) */
                char exe[4096], cand[4096];
                ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
                char *bin = n > 0 ? (exe[n] = 0, strrchr(exe, '/')) : NULL;
                if (bin) {
                    *bin = 0;
                    snprintf(cand, sizeof cand, "%s/../share/hrl/config/%s", exe, val);
                    if (access(cand, F_OK) == 0) {
                        snprintf(path, sizeof path, "%s", cand);
                        found = true;
                    }
                }
            }
            if (!found) {
                set_error(cfg, "%s: include %s: not beside the file, in HRL_CONFIG_PATH (%s) nor in the "
                          "installed PREFIX/share/hrl/config", origin, val, search && *search ? search : "unset");
                return 0;
            }
        }
        if (cfg->depth > 8) {
            set_error(cfg, "%s: includes nested too deep", origin);
            return 0;
        }
        cfg->depth++;
        hrl_cfg_load_file(cfg, path); /* restores cur_file and cur_line */
        cfg->depth--;
        return cfg->err[0] ? 0 : 1;
    }
    return put(cfg, sec, key, val, origin) == 0;
}

struct line_reader {
    FILE *f;
    hrl_cfg_t *cfg;
};

/* One whole line for inih, or NULL at the end. inih's buffer (num) is fixed; a line that does not
 * fit would be split by fgets and its tail parsed as a line of its own (`u_max = 24...5` gave 5), so
 * it is an error instead, and so is a NUL byte (it would cut the line short unseen). */
static char *read_line(char *str, int num, void *stream)
{
    struct line_reader *lr = stream;
    hrl_cfg_t *cfg = lr->cfg;
    if (cfg->err[0]) return NULL; /* stop at the first error (set by the previous line) */
    int n = 0, c = EOF;
    while ((c = getc(lr->f)) != EOF) {
        if (c == 0) {
            set_error(cfg, "%s:%d: NUL byte in the line", cfg->cur_file, cfg->cur_line + 1);
            return NULL;
        }
        if (n >= num - 2 && c != '\n') {
            set_error(cfg, "%s:%d: line longer than %d characters", cfg->cur_file,
                      cfg->cur_line + 1, num - 2);
            return NULL;
        }
        str[n++] = (char)c;
        if (c == '\n') break;
    }
    if (ferror(lr->f)) {
        set_error(cfg, "%s:%d: read error: %s", cfg->cur_file, cfg->cur_line + 1, strerror(errno));
        return NULL;
    }
    if (n == 0) return NULL;
    str[n] = 0;
    cfg->cur_line++;
    return str;
}

/* Opens path for reading only if it is a regular file: a directory would read as an empty config,
 * /dev/zero or a FIFO would never end (a FIFO without a writer blocks in open() itself, hence
 * O_NONBLOCK until fstat has said what it is). NULL with the error recorded. */
static FILE *open_regular(hrl_cfg_t *cfg, const char *path)
{
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) {
        set_error(cfg, "%s: cannot open config: %s", path, strerror(errno));
        return NULL;
    }
    struct stat sb;
    if (fstat(fd, &sb) < 0 || !S_ISREG(sb.st_mode)) {
        const char *what = S_ISDIR(sb.st_mode)    ? "a directory"
                           : S_ISFIFO(sb.st_mode) ? "a FIFO"
                           : S_ISCHR(sb.st_mode)  ? "a character device"
                                                  : "not a file";
        set_error(cfg, "%s: not a regular file (%s): cannot be a config", path, what);
        close(fd);
        return NULL;
    }
    int fl = fcntl(fd, F_GETFL);
    if (fl >= 0) fcntl(fd, F_SETFL, fl & ~O_NONBLOCK);
    FILE *f = fdopen(fd, "r");
    if (!f) {
        set_error(cfg, "%s: cannot open config: %s", path, strerror(errno));
        close(fd);
    }
    return f;
}

int hrl_cfg_load_file(hrl_cfg_t *cfg, const char *path)
{
    FILE *f = open_regular(cfg, path);
    if (!f) return -1;
    const char *saved = cfg->cur_file;
    int saved_line = cfg->cur_line;
    cfg->cur_file = path;
    cfg->cur_line = 0;
    struct line_reader lr = {f, cfg};
    int rc = ini_parse_stream(read_line, &lr, on_ini, cfg);
    fclose(f);
    cfg->cur_file = saved;
    cfg->cur_line = saved_line;
    if (rc > 0) set_error(cfg, "%s:%d: syntax error", path, rc);
    return cfg->err[0] ? -1 : 0;
}

static int set_from(hrl_cfg_t *cfg, const char *a, const char *option)
{
    const char *dot = strchr(a, '.');
    const char *eq = strchr(a, '=');
    if (!dot || !eq || dot > eq || dot == a || eq == dot + 1) {
        set_error(cfg, "%s %s: expected SECTION.KEY=VALUE", option ? option : "--set", a);
        return -1;
    }
    char sec[128], key[128];
    if ((size_t)(dot - a) >= sizeof sec || (size_t)(eq - dot - 1) >= sizeof key) {
        set_error(cfg, "%s %s: name too long", option ? option : "--set", a);
        return -1;
    }
    memcpy(sec, a, dot - a);
    sec[dot - a] = 0;
    memcpy(key, dot + 1, eq - dot - 1);
    key[eq - dot - 1] = 0;
    char origin[300];
    if (option)
        snprintf(origin, sizeof origin, "%s", option);
    else
        snprintf(origin, sizeof origin, "--set %s.%s", sec, key);
    return put(cfg, sec, key, eq + 1, origin);
}

int hrl_cfg_set(hrl_cfg_t *cfg, const char *a) { return set_from(cfg, a, NULL); }

int hrl_cfg_set_as(hrl_cfg_t *cfg, const char *a, const char *option)
{
    return set_from(cfg, a, option);
}

static cfg_entry_t *use(hrl_cfg_t *cfg, const char *sec, const char *key)
{
    cfg_entry_t *e = find(cfg, sec, key);
    if (e && !e->used) {
        e->used = true;
        e->order = ++cfg->reads;
    }
    return e;
}

/* An absent key read with its default is recorded too, so hrl_cfg_dump writes the whole effective
 * configuration of a run. */
static void record_default(hrl_cfg_t *cfg, const char *sec, const char *key, const char *val)
{
    if (put(cfg, sec, key, val, "default") == 0) use(cfg, sec, key);
}

/* A finite decimal number: strtod's hex floats (0x1p3), inf, nan and overflow (1e999, ERANGE) are
 * refused, so a range check never sees a NaN (which compares false with both bounds). */
static int parse_double(const char *s, double *out)
{
    for (const char *q = s; *q; q++)
        if (*q == 'x' || *q == 'X' || *q == 'n' || *q == 'N') return -1; /* hex, inf, nan */
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    while (*end == ' ' || *end == '\t') end++;
    if (end == s || *end || errno == ERANGE || !isfinite(v)) return -1;
    *out = v;
    return 0;
}

double hrl_cfg_double(hrl_cfg_t *cfg, const char *sec, const char *key, double def, double min,
                      double max)
{
    cfg_entry_t *e = use(cfg, sec, key);
    if (!e) {
        char b[40];
        snprintf(b, sizeof b, "%.17g", def);
        record_default(cfg, sec, key, b);
        return def;
    }
    double v;
    if (parse_double(e->val, &v) < 0) {
        set_error(cfg, "%s: %s.%s = '%s': not a number (finite, decimal)", e->origin, sec, key, e->val);
        return def;
    }
    if (v < min || v > max) {
        set_error(cfg, "%s: %s.%s = %g: out of range [%g, %g]", e->origin, sec, key, v, min, max);
        return def;
    }
    return v;
}

double hrl_cfg_deg(hrl_cfg_t *cfg, const char *sec, const char *key, double def_deg, double min_deg,
                   double max_deg)
{
    return hrl_cfg_double(cfg, sec, key, def_deg, min_deg, max_deg) * HRL_DEG;
}

/* Decimal (optional sign, no leading zero: strtol's base 0 read 010 as octal 8), or hex with an
 * explicit 0x/0X prefix (CAN ids: `[pitch] id = 0x10`). Overflow is an error. */
static int parse_long(const char *s, long *out)
{
    const char *q = s;
    if (*q == '+' || *q == '-') q++;
    int base = 10;
    const char *digits = q;
    if (q[0] == '0' && (q[1] == 'x' || q[1] == 'X')) {
        base = 16;
        digits = q + 2;
        if (!isxdigit((unsigned char)*digits)) return -1;
    } else {
        if (!isdigit((unsigned char)*digits)) return -1;
        if (digits[0] == '0' && isdigit((unsigned char)digits[1])) return -1; /* octal-looking */
    }
    char *end;
    errno = 0;
    long v = strtol(s, &end, base);
    while (*end == ' ' || *end == '\t') end++;
    if (end == s || *end || errno == ERANGE) return -1;
    *out = v;
    return 0;
}

long hrl_cfg_int(hrl_cfg_t *cfg, const char *sec, const char *key, long def, long min, long max)
{
    cfg_entry_t *e = use(cfg, sec, key);
    if (!e) {
        char b[40];
        snprintf(b, sizeof b, "%ld", def);
        record_default(cfg, sec, key, b);
        return def;
    }
    long v;
    if (parse_long(e->val, &v) < 0) {
        set_error(cfg,
                  "%s: %s.%s = '%s': not an integer (decimal, without leading zeros; hex as 0x..)",
                  e->origin, sec, key, e->val);
        return def;
    }
    if (v < min || v > max) {
        set_error(cfg, "%s: %s.%s = %ld: out of range [%ld, %ld]", e->origin, sec, key, v, min, max);
        return def;
    }
    return v;
}

bool hrl_cfg_bool(hrl_cfg_t *cfg, const char *sec, const char *key, bool def)
{
    cfg_entry_t *e = use(cfg, sec, key);
    if (!e) {
        record_default(cfg, sec, key, def ? "true" : "false");
        return def;
    }
    static const char *const yes[] = {"1", "true", "yes", "on", NULL};
    static const char *const no[] = {"0", "false", "no", "off", NULL};
    for (int i = 0; yes[i]; i++)
        if (!strcasecmp(e->val, yes[i])) return true;
    for (int i = 0; no[i]; i++)
        if (!strcasecmp(e->val, no[i])) return false;
    set_error(cfg, "%s: %s.%s = '%s': expected true or false", e->origin, sec, key, e->val);
    return def;
}

const char *hrl_cfg_string(hrl_cfg_t *cfg, const char *sec, const char *key, const char *def)
{
    cfg_entry_t *e = use(cfg, sec, key);
    if (e) return e->val;
    if (!def) return NULL;
    record_default(cfg, sec, key, def);
    e = find(cfg, sec, key);
    return e ? e->val : def;
}

int hrl_cfg_choice(hrl_cfg_t *cfg, const char *sec, const char *key, const char *const *choices,
                   int def_index)
{
    cfg_entry_t *e = use(cfg, sec, key);
    if (!e) {
        record_default(cfg, sec, key, choices[def_index]);
        return def_index;
    }
    char list[256] = "";
    for (int i = 0; choices[i]; i++) {
        if (!strcmp(e->val, choices[i])) return i;
        snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", i ? ", " : "", choices[i]);
    }
    set_error(cfg, "%s: %s.%s = '%s': expected one of: %s", e->origin, sec, key, e->val, list);
    return def_index;
}

int hrl_cfg_doubles(hrl_cfg_t *cfg, const char *sec, const char *key, double *out, int n,
                    const double *def, int ndef)
{
    cfg_entry_t *e = use(cfg, sec, key);
    if (!e) {
        char b[1024] = "";
        for (int i = 0; i < ndef && i < n; i++)
            snprintf(b + strlen(b), sizeof b - strlen(b), "%s%.17g", i ? ", " : "", def[i]);
        record_default(cfg, sec, key, b);
        for (int i = 0; i < ndef && i < n; i++) out[i] = def[i];
        return ndef < n ? ndef : n;
    }
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", e->val);
    int k = 0;
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        while (*tok == ' ' || *tok == '\t') tok++;
        if (k >= n) {
            set_error(cfg, "%s: %s.%s: more than %d values", e->origin, sec, key, n);
            return k;
        }
        if (parse_double(tok, &out[k]) < 0) {
            set_error(cfg, "%s: %s.%s: '%s' is not a number", e->origin, sec, key, tok);
            return k;
        }
        k++;
    }
    return k;
}

bool hrl_cfg_has(const hrl_cfg_t *cfg, const char *sec, const char *key)
{
    const cfg_entry_t *e = find(cfg, sec, key);
    return e && strcmp(e->origin, "default") != 0;
}

int hrl_cfg_finish(hrl_cfg_t *cfg, const char *const *owned)
{
    if (cfg->err[0]) return -1;
    for (int i = 0; i < cfg->n; i++) {
        cfg_entry_t *e = &cfg->e[i];
        bool known = false;
        for (int k = 0; known_sections[k]; k++) known |= !strcmp(e->sec, known_sections[k]);
        if (!known) {
            set_error(cfg, "%s: unknown section [%s]", e->origin, e->sec);
            return -1;
        }
        bool mine = false;
        for (int k = 0; owned && owned[k]; k++) mine |= !strcmp(e->sec, owned[k]);
        if (mine && !e->used) {
            set_error(cfg, "%s: unknown key '%s' in [%s]", e->origin, e->key, e->sec);
            return -1;
        }
    }
    return 0;
}

const char *hrl_cfg_error(const hrl_cfg_t *cfg) { return cfg->err[0] ? cfg->err : NULL; }

int hrl_cfg_print(const hrl_cfg_t *cfg, FILE *f)
{
    /* sections in the order of their first read, each once (inih would merge a repeated one, a
     * reader's eye would not); within one, keys in the order read */
    for (int ord = 1; ord <= cfg->reads; ord++) {
        const cfg_entry_t *first = NULL;
        for (int i = 0; i < cfg->n && !first; i++)
            if (cfg->e[i].order == ord) first = &cfg->e[i];
        if (!first) continue;
        bool seen = false;
        for (int i = 0; i < cfg->n && !seen; i++)
            seen = cfg->e[i].order > 0 && cfg->e[i].order < ord && !strcmp(cfg->e[i].sec, first->sec);
        if (seen) continue;
        fprintf(f, "%s[%s]\n", ord > 1 ? "\n" : "", first->sec);
        for (int o2 = ord; o2 <= cfg->reads; o2++)
            for (int i = 0; i < cfg->n; i++)
                if (cfg->e[i].order == o2 && !strcmp(cfg->e[i].sec, first->sec))
                    fprintf(f, "%s = %s\n", cfg->e[i].key, cfg->e[i].val);
    }
    return ferror(f) ? -1 : 0;
}

int hrl_cfg_dump(const hrl_cfg_t *cfg, const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    int rc = hrl_cfg_print(cfg, f);
    return fclose(f) == 0 && rc == 0 ? 0 : -1;
}

int hrl_cfg_option(hrl_cfg_t *cfg, int opt, const char *arg)
{
    if (opt == 'c') return hrl_cfg_load_file(cfg, arg) == 0 ? 1 : -1;
    if (opt == HRL_CFG_OPT_SET) return hrl_cfg_set(cfg, arg) == 0 ? 1 : -1;
    return 0;
}
