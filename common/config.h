/* INI configuration shared by every process: files read with inih, then `--set section.key=value`
 * overrides, then typed getters with a default and a range. Every error names where the value came
 * from (file:line or --set) and the key. Keys nobody asked for in the sections a process owns, and
 * sections no part of the stack knows, are errors too (hrl_cfg_finish). */
#ifndef HRL_COMMON_CONFIG_H
#define HRL_COMMON_CONFIG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

#define HRL_DEG (3.14159265358979323846 / 180.0)

typedef struct hrl_cfg hrl_cfg_t;

hrl_cfg_t *hrl_cfg_new(void);
void hrl_cfg_free(hrl_cfg_t *cfg);

/* Reads an INI file; later files and --set override earlier values. 0 on success, else -1 with the
 * message in hrl_cfg_error(). A file may `include = other.ini` in [config]: relative to itself, or
 * when not there, in the folders of $HRL_CONFIG_PATH (colon-separated), then in the installed
 * PREFIX/share/hrl/config beside the program's bin/.
 * Only a regular file is read (a directory, device or FIFO is an error); a line longer than inih's
 * buffer (198 characters) or with a NUL byte is an error naming file:line. */
int hrl_cfg_load_file(hrl_cfg_t *cfg, const char *path);
/* One override "section.key=value". */
int hrl_cfg_set(hrl_cfg_t *cfg, const char *assignment);
/* The same for a value a program's own option gives (hrl-servo --mode): errors name `option`
 * ("--mode: servo.mode = ...") instead of --set. */
int hrl_cfg_set_as(hrl_cfg_t *cfg, const char *assignment, const char *option);

/* Typed getters. An absent key gives `def`. A malformed or out-of-range value records the first
 * error (see hrl_cfg_error) and returns `def`, so a caller may read all keys then check once. */
double hrl_cfg_double(hrl_cfg_t *cfg, const char *sec, const char *key, double def, double min,
                      double max);
/* A value written in degrees (or deg/s) in the file, returned in radians (rad/s). min, max in deg. */
double hrl_cfg_deg(hrl_cfg_t *cfg, const char *sec, const char *key, double def_deg, double min_deg,
                   double max_deg);
/* Integers are decimal (a leading zero is an error, never octal) or hex with an explicit 0x prefix
 * (CAN ids). Doubles are finite decimals: inf, nan, hex floats and overflow (1e999) are errors. */
long hrl_cfg_int(hrl_cfg_t *cfg, const char *sec, const char *key, long def, long min, long max);
bool hrl_cfg_bool(hrl_cfg_t *cfg, const char *sec, const char *key, bool def);
/* Returned string lives as long as cfg. */
const char *hrl_cfg_string(hrl_cfg_t *cfg, const char *sec, const char *key, const char *def);
/* One of `choices` (NULL-terminated); returns its index, or def_index when absent. */
int hrl_cfg_choice(hrl_cfg_t *cfg, const char *sec, const char *key, const char *const *choices,
                   int def_index);
/* A comma-separated list of up to n doubles; returns how many were read (def used when absent). */
int hrl_cfg_doubles(hrl_cfg_t *cfg, const char *sec, const char *key, double *out, int n,
                    const double *def, int ndef);

bool hrl_cfg_has(const hrl_cfg_t *cfg, const char *sec, const char *key);

/* After all getters: fails on a key, in one of `owned` sections (NULL-terminated), that no getter
 * read, or on a section that is not in the stack's list of known sections. Returns 0 or -1. */
int hrl_cfg_finish(hrl_cfg_t *cfg, const char *const *owned);

/* Records an error of the caller's own (a rule between keys, say), unless one is recorded already. */
void hrl_cfg_fail(hrl_cfg_t *cfg, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* The first error, or NULL. */
const char *hrl_cfg_error(const hrl_cfg_t *cfg);

/* Writes every value that was read (defaults included), as INI: sections in the order first read,
 * keys in the order read (for run folders and --print-config). */
int hrl_cfg_print(const hrl_cfg_t *cfg, FILE *f);
int hrl_cfg_dump(const hrl_cfg_t *cfg, const char *path);

/* Handles the common options of every process: -c FILE / --config FILE, --set KEY=VALUE.
 * Returns 1 if `opt` was one of them (and applied), 0 if not, -1 on error. */
int hrl_cfg_option(hrl_cfg_t *cfg, int opt, const char *arg);
#define HRL_CFG_OPT_SET 1000 /* getopt_long value for --set */
#define HRL_CFG_LONG_OPTIONS                                                                      \
    {"config", required_argument, NULL, 'c'}, { "set", required_argument, NULL, HRL_CFG_OPT_SET }
#define HRL_CFG_USAGE                                                                             \
    "  -c, --config FILE      INI file (repeatable; later files override earlier)\n"              \
    "      --set SEC.KEY=VAL  override one config value (repeatable)\n"

#endif
