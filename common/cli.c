/* The shared command-line conventions: getopt_long without getopt's own messages, usage errors on
 * one line with exit status 2, --version, strict parsers, the LCM URL's ttl warning. */
#include "common/cli.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "common/proc.h"
#include "hrl_version.h"
#include "hrl_version_t.h" /* generated at build time: HRL_VERSION, HRL_COMMIT */

const char hrl_version[] = HRL_VERSION;
const char hrl_commit[] = HRL_COMMIT;

void hrl_cli_usage_error(const char *prog, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "%s: ", prog);
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, ": try '%s -h'\n", prog);
    va_end(ap);
    exit(HRL_EXIT_USAGE);
}

void hrl_cli_print_version(const char *prog, FILE *f)
{
    fprintf(f, "%s %s (commit %s)\n", prog, hrl_version, hrl_commit);
}

void hrl_cli_banner(const char *prog) { hrl_cli_print_version(prog, stderr); }

/* The option as the user wrote it: "--name" (without "=value") or "-c". */
static void option_text(char *buf, size_t n, const char *arg, int optopt_c)
{
    if (arg && arg[0] == '-' && arg[1] == '-' && arg[2]) {
        size_t len = strcspn(arg, "=");
        snprintf(buf, n, "%.*s", (int)(len > 60 ? 60 : len), arg);
    } else if (optopt_c > 0 && optopt_c < 256 && isprint(optopt_c)) {
        snprintf(buf, n, "-%c", optopt_c);
    } else {
        snprintf(buf, n, "%.60s", arg ? arg : "?");
    }
}

int hrl_cli_getopt(const char *prog, int argc, char **argv, const char *shortopts,
                   const struct option *longopts)
{
    char opts[128];
    snprintf(opts, sizeof opts, ":%s", shortopts); /* ':' : a missing value is told apart */
    opterr = 0;
    int o = getopt_long(argc, argv, opts, longopts, NULL);
    const char *last = optind > 0 && optind <= argc ? argv[optind - 1] : NULL;
    char name[72];
    if (o == ':') {
        option_text(name, sizeof name, last, optopt);
        hrl_cli_usage_error(prog, "option '%s' needs a value", name);
    }
    if (o == '?') {
        /* optopt is 0 for an unknown long option; for a long option given a value it takes none it
         * is that option's val, and the element is "--name=value" */
        if (optopt && last && !strncmp(last, "--", 2) && strchr(last, '=')) {
            option_text(name, sizeof name, last, 0);
            hrl_cli_usage_error(prog, "option '%s' takes no value", name);
        }
        option_text(name, sizeof name, optopt ? NULL : last, optopt);
        hrl_cli_usage_error(prog, "unknown option '%s'", name);
    }
    if (o == HRL_CLI_OPT_VERSION) {
        hrl_cli_print_version(prog, stdout);
        exit(fflush(stdout) == 0 ? 0 : 1);
    }
    return o;
}

int hrl_parse_seed(const char *s, uint64_t *out)
{
    if (!s || !s[0]) return -1;
    for (const char *q = s; *q; q++)
        if (*q < '0' || *q > '9') return -1; /* no sign, space, 0x, exponent */
    if (s[0] == '0' && s[1]) return -1;      /* 010: octal to strtoull's base 0 */
    errno = 0;
    char *end;
    unsigned long long v = strtoull(s, &end, 10);
    if (*end || errno == ERANGE || v > UINT64_MAX) return -1;
    *out = (uint64_t)v;
    return 0;
}

int hrl_parse_number(const char *s, double *out)
{
    if (!s || !s[0] || isspace((unsigned char)s[0])) return -1;
    for (const char *q = s; *q; q++)
        if (*q == 'x' || *q == 'X' || *q == 'n' || *q == 'N' || *q == 'i' || *q == 'I')
            return -1; /* hex, inf, nan */
    errno = 0;
    char *end;
    double v = strtod(s, &end);
    if (end == s || *end || errno == ERANGE || !isfinite(v)) return -1;
    *out = v;
    return 0;
}

int hrl_parse_duration(const char *s, double *out)
{
    double v;
    if (hrl_parse_number(s, &v) < 0 || !(v > 0)) return -1;
    *out = v;
    return 0;
}

int hrl_parse_integer(const char *s, long *out)
{
    if (!s) return -1;
    const char *d = s[0] == '-' ? s + 1 : s;
    if (!d[0]) return -1;
    for (const char *q = d; *q; q++)
        if (*q < '0' || *q > '9') return -1;
    if (d[0] == '0' && d[1]) return -1;
    errno = 0;
    char *end;
    long v = strtol(s, &end, 10);
    if (*end || errno == ERANGE) return -1;
    *out = v;
    return 0;
}

uint64_t hrl_cli_seed(const char *prog, const char *opt, const char *arg)
{
    uint64_t v;
    if (hrl_parse_seed(arg, &v) < 0)
        hrl_cli_usage_error(prog, "%s '%.60s': expected a decimal integer 0..18446744073709551615",
                            opt, arg);
    return v;
}

double hrl_cli_duration(const char *prog, const char *opt, const char *arg, double max)
{
    double v;
    if (hrl_parse_duration(arg, &v) < 0 || v > max)
        hrl_cli_usage_error(prog, "%s '%.60s': expected seconds, above 0 and at most %g", opt, arg,
                            max);
    return v;
}

double hrl_cli_number(const char *prog, const char *opt, const char *arg, double min, double max)
{
    double v;
    if (hrl_parse_number(arg, &v) < 0 || v < min || v > max)
        hrl_cli_usage_error(prog, "%s '%.60s': expected a number in %g..%g", opt, arg, min, max);
    return v;
}

long hrl_cli_integer(const char *prog, const char *opt, const char *arg, long min, long max)
{
    long v;
    if (hrl_parse_integer(arg, &v) < 0 || v < min || v > max)
        hrl_cli_usage_error(prog, "%s '%.60s': expected an integer in %ld..%ld", opt, arg, min,
                            max);
    return v;
}

long hrl_lcm_url_ttl(const char *url)
{
    const char *q = url ? strchr(url, '?') : NULL;
    while (q) {
        q++;
        if (!strncmp(q, "ttl=", 4)) {
            char val[24];
            size_t n = strcspn(q + 4, "&");
            if (n == 0 || n >= sizeof val) return -1;
            memcpy(val, q + 4, n);
            val[n] = 0;
            long v;
            return hrl_parse_integer(val, &v) == 0 && v >= 0 ? v : -1;
        }
        q = strchr(q, '&');
    }
    return 0;
}

void hrl_cli_check_url(const char *prog, const char *url)
{
    long ttl = hrl_lcm_url_ttl(url);
    if (ttl > 1)
        fprintf(stderr,
                "%s: warning: LCM URL '%s' has ttl=%ld: its messages may be routed beyond this "
                "machine's network (ttl=0: this host only, ttl=1: the local network)\n",
                prog, url, ttl);
    else if (ttl < 0)
        fprintf(stderr, "%s: warning: LCM URL '%s': its ttl is not a number\n", prog, url);
}

const char *hrl_cli_lcm_url(const char *prog, hrl_cfg_t *cfg, const char *cli)
{
    const char *from_cfg = hrl_cfg_string(cfg, "lcm", "url", NULL);
    const char *url = hrl_lcm_url(cli, from_cfg);
    if (url != from_cfg) {
        char a[1024];
        snprintf(a, sizeof a, "lcm.url=%s", url);
        if (hrl_cfg_set_as(cfg, a, cli && *cli ? "--lcm" : "default") == 0)
            url = hrl_cfg_string(cfg, "lcm", "url", url);
    }
    hrl_cli_check_url(prog, url);
    return url;
}

/* One word for a shell: as it is when it holds only safe characters, else in single quotes. */
static void shell_word(FILE *f, const char *w)
{
    if (w[0] && strspn(w, "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_./=:,@%+-") ==
                    strlen(w)) {
        fputs(w, f);
        return;
    }
    fputc('\'', f);
    for (const char *q = w; *q; q++) {
        if (*q == '\'')
            fputs("'\\''", f);
        else
            fputc(*q, f);
    }
    fputc('\'', f);
}

static int write_text(const char *dir, const char *name, int argc, char **argv)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    if (argv) {
        for (int i = 0; i < argc; i++) {
            if (i) fputc(' ', f);
            shell_word(f, argv[i]);
        }
        fputc('\n', f);
    } else {
        fprintf(f, "%s\n", hrl_commit);
    }
    int bad = ferror(f);
    return fclose(f) == 0 && !bad ? 0 : -1;
}

int hrl_cli_record_run(const char *dir, int argc, char **argv)
{
    if (write_text(dir, "commit", 0, NULL) < 0) return -1;
    return write_text(dir, "command", argc, argv);
}
