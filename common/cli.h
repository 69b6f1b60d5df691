/* The command-line conventions every program shares (getopt_long, as can-utils and LCM's tools):
 * a usage error is one line "PROG: WHAT: try 'PROG -h'" and exit status 2; --version and
 * --print-config; strict parsers for seeds, durations and numbers; a warning for an LCM URL whose
 * ttl lets messages leave the host's own network. */
#ifndef HRL_COMMON_CLI_H
#define HRL_COMMON_CLI_H

#include <getopt.h>
#include <stdint.h>
#include <stdio.h>

#include "common/config.h"

#define HRL_EXIT_USAGE 2

/* The version (the VERSION file) and the git commit it was built from (`git describe --always
 * --dirty` at build time; "unknown" when built without git). */
extern const char hrl_version[];
extern const char hrl_commit[];

#define HRL_CLI_OPT_VERSION 1100
#define HRL_CLI_OPT_PRINT_CONFIG 1101
#define HRL_CLI_LONG_OPTIONS                                                                      \
    {"version", no_argument, NULL, HRL_CLI_OPT_VERSION},                                          \
    {                                                                                             \
        "print-config", no_argument, NULL, HRL_CLI_OPT_PRINT_CONFIG                               \
    }
#define HRL_CLI_USAGE                                                                             \
    "      --version          print the version and git commit, then exit\n"                      \
    "      --print-config     print the effective configuration (INI, defaults included), exit\n"
/* The line every -h has in its exit-status section. */
#define HRL_CLI_EXIT_USAGE "2 on a usage error (a bad option or value; one line on stderr)"

/* getopt_long with the conventions: no message of getopt's own (it names the program with its
 * path); an unknown option or a missing value is a usage error; --version prints and exits 0.
 * Returns what getopt_long returns otherwise (HRL_CLI_OPT_PRINT_CONFIG included). */
int hrl_cli_getopt(const char *prog, int argc, char **argv, const char *shortopts,
                   const struct option *longopts);

/* "PROG: WHAT: try 'PROG -h'" on stderr, exit 2. */
void hrl_cli_usage_error(const char *prog, const char *fmt, ...)
    __attribute__((format(printf, 2, 3), noreturn));

/* "PROG VERSION (commit HASH)" and a newline. */
void hrl_cli_print_version(const char *prog, FILE *f);
/* The same on stderr: what a process says first once its options and config are good. */
void hrl_cli_banner(const char *prog);

/* Pure parsers: 0 and *out set, or -1 (out untouched).
 * A seed is decimal digits only: no sign, no space, no 0x, no leading zero, at most 2^64 - 1.
 * A number is a finite decimal (no inf, nan, hex, overflow, trailing text); a duration is a
 * number above zero; an integer is decimal with an optional '-' and no leading zero. */
int hrl_parse_seed(const char *s, uint64_t *out);
int hrl_parse_number(const char *s, double *out);
int hrl_parse_duration(const char *s, double *out);
int hrl_parse_integer(const char *s, long *out);

/* The same for an option's value, a usage error naming the option and the value when bad. */
uint64_t hrl_cli_seed(const char *prog, const char *opt, const char *arg);
double hrl_cli_duration(const char *prog, const char *opt, const char *arg, double max);
double hrl_cli_number(const char *prog, const char *opt, const char *arg, double min, double max);
long hrl_cli_integer(const char *prog, const char *opt, const char *arg, long min, long max);

/* Publishes this process's version_t (program, version, commit, pid) once on VERSION, so that a
 * run's log records what ran (a new channel: a field in the status types would change their
 * hashes, and every recorded log would no longer decode). 0, or -1 when publishing failed. */
typedef struct _lcm_t lcm_t;
int hrl_cli_publish_version(lcm_t *lcm, const char *prog);

/* A run folder's record of what ran: DIR/commit (hrl_commit) and DIR/command (argv, quoted for a
 * shell), as scripts/run-sim.sh writes them. 0, or -1 with errno set. */
int hrl_cli_record_run(const char *dir, int argc, char **argv);

/* The LCM URL (--lcm `cli`, else [lcm] url, else $LCM_DEFAULT_URL, else the default), recorded in
 * cfg as [lcm] url so that --print-config and run folders show the one in use, and checked with
 * hrl_cli_check_url. The string lives as long as cfg. */
const char *hrl_cli_lcm_url(const char *prog, hrl_cfg_t *cfg, const char *cli);

/* The ttl an LCM URL asks for (its "ttl=N"; 0 when it names none, as LCM takes it), -1 if N is not a
 * number. */
long hrl_lcm_url_ttl(const char *url);
/* One warning line when the URL's ttl is above 1: its messages may then be routed off the
 * machine's own network segment (the stack's default is ttl=0, this host only). */
void hrl_cli_check_url(const char *prog, const char *url);

#endif
