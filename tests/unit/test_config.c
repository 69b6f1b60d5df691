/* Unit tests of the INI configuration (common/config.c): files, includes and --set overrides in
 * order, typed getters with ranges, errors that name file:line (or --set) and key, unknown keys and
 * sections, the dump of the effective configuration, and the common command-line options. */
#include <check.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common/config.h"

static char dir[64];

static void setup(void)
{
    snprintf(dir, sizeof dir, "/tmp/hrl_cfg_XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(dir));
}
static void teardown(void)
{
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    ck_assert_int_eq(system(cmd), 0);
}

static const char *write_file(const char *name, const char *text)
{
    static char path[8][128];
    static int k;
    char *p = path[k++ % 8];
    snprintf(p, 128, "%s/%s", dir, name);
    FILE *f = fopen(p, "w");
    ck_assert_ptr_nonnull(f);
    fputs(text, f);
    fclose(f);
    return p;
}

START_TEST(getters_and_defaults)
{
    hrl_cfg_t *c = hrl_cfg_new();
    const char *f = write_file("a.ini", "; comment\n[sim]\ndt = 0.002\nsteps = 12\n"
                                        "ground = off\nstepper = quick\n[robot]\nlist = 1, 2.5 ,3\n"
                                        "name = hello world\nangle_deg = 90\n");
    ck_assert_int_eq(hrl_cfg_load_file(c, f), 0);
    ck_assert_double_eq_tol(hrl_cfg_double(c, "sim", "dt", 0.001, 0, 1), 0.002, 1e-15);
    ck_assert_int_eq(hrl_cfg_int(c, "sim", "steps", 0, 0, 100), 12);
    ck_assert(!hrl_cfg_bool(c, "sim", "ground", true));
    static const char *const ch[] = {"direct", "quick", NULL};
    ck_assert_int_eq(hrl_cfg_choice(c, "sim", "stepper", ch, 0), 1);
    double v[4];
    ck_assert_int_eq(hrl_cfg_doubles(c, "robot", "list", v, 4, NULL, 0), 3);
    ck_assert_double_eq_tol(v[1], 2.5, 1e-15);
    ck_assert_str_eq(hrl_cfg_string(c, "robot", "name", "x"), "hello world");
    ck_assert_double_eq_tol(hrl_cfg_deg(c, "robot", "angle_deg", 0, -180, 180), HRL_DEG * 90, 1e-15);
    /* absent keys give the default and are not "set" */
    ck_assert_double_eq_tol(hrl_cfg_double(c, "sim", "absent", 4.5, 0, 10), 4.5, 0.0 + 1e-15);
    ck_assert(!hrl_cfg_has(c, "sim", "absent"));
    ck_assert(hrl_cfg_has(c, "sim", "dt"));
    ck_assert_ptr_null(hrl_cfg_error(c));
    const char *const owned[] = {"sim", "robot", NULL};
    ck_assert_int_eq(hrl_cfg_finish(c, owned), 0);
    hrl_cfg_free(c);
}
END_TEST

START_TEST(override_order)
{
    hrl_cfg_t *c = hrl_cfg_new();
    const char *base = write_file("base.ini", "[sim]\ndt = 0.001\ntau_limit = 10\n");
    write_file("inc.ini", "[sim]\ndt = 0.004\n");
    const char *top = write_file("top.ini", "[config]\ninclude = inc.ini\n[sim]\ntau_limit = 20\n");
    ck_assert_int_eq(hrl_cfg_load_file(c, base), 0);
    ck_assert_int_eq(hrl_cfg_load_file(c, top), 0); /* include relative to top.ini */
    ck_assert_int_eq(hrl_cfg_set(c, "sim.tau_limit=30"), 0);
    ck_assert_double_eq_tol(hrl_cfg_double(c, "sim", "dt", 0, 0, 1), 0.004, 1e-15);
    ck_assert_double_eq_tol(hrl_cfg_double(c, "sim", "tau_limit", 0, 0, 100), 30, 1e-15);
    hrl_cfg_free(c);
}
END_TEST

START_TEST(errors_name_file_line_key)
{
    hrl_cfg_t *c = hrl_cfg_new();
    const char *f = write_file("bad.ini", "[sim]\n\n; x\ndt = 7\nsteps = 1.5\n");
    ck_assert_int_eq(hrl_cfg_load_file(c, f), 0);
    hrl_cfg_double(c, "sim", "dt", 0.001, 0, 0.01);
    const char *e = hrl_cfg_error(c);
    ck_assert_ptr_nonnull(e);
    ck_assert_ptr_nonnull(strstr(e, "bad.ini:4"));
    ck_assert_ptr_nonnull(strstr(e, "sim.dt"));
    ck_assert_ptr_nonnull(strstr(e, "out of range"));
    hrl_cfg_free(c);

    c = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_load_file(c, f), 0);
    hrl_cfg_int(c, "sim", "steps", 1, 0, 10);
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(c), "bad.ini:5"));
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(c), "not an integer"));
    hrl_cfg_free(c);

    c = hrl_cfg_new();
    hrl_cfg_set(c, "sim.ground=maybe");
    hrl_cfg_bool(c, "sim", "ground", true);
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(c), "--set sim.ground"));
    hrl_cfg_free(c);

    c = hrl_cfg_new();
    hrl_cfg_set(c, "sim.dt=abc");
    ck_assert_double_eq_tol(hrl_cfg_double(c, "sim", "dt", 0.001, 0, 1), 0.001, 1e-15);
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(c), "not a number"));
    hrl_cfg_free(c);

    c = hrl_cfg_new();
    hrl_cfg_set(c, "sim.stepper=fast");
    static const char *const ch[] = {"direct", "quick", NULL};
    hrl_cfg_choice(c, "sim", "stepper", ch, 0);
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(c), "direct, quick"));
    hrl_cfg_free(c);
}
END_TEST

START_TEST(missing_file_and_syntax)
{
    hrl_cfg_t *c = hrl_cfg_new();
    char p[128];
    snprintf(p, sizeof p, "%s/none.ini", dir);
    ck_assert_int_eq(hrl_cfg_load_file(c, p), -1);
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(c), "none.ini"));
    hrl_cfg_free(c);

    c = hrl_cfg_new();
    const char *f = write_file("syn.ini", "[sim]\ndt = 1\nthis line has no equals sign\n");
    ck_assert_int_eq(hrl_cfg_load_file(c, f), -1);
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(c), "syn.ini:3"));
    hrl_cfg_free(c);

    c = hrl_cfg_new();
    f = write_file("nosec.ini", "dt = 1\n");
    ck_assert_int_eq(hrl_cfg_load_file(c, f), -1);
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(c), "outside any [section]"));
    hrl_cfg_free(c);

    c = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_set(c, "nodot=1"), -1);
    ck_assert_int_eq(hrl_cfg_set(c, "sim.novalue"), -1);
    hrl_cfg_free(c);
}
END_TEST

START_TEST(unknown_keys_and_sections)
{
    hrl_cfg_t *c = hrl_cfg_new();
    const char *f = write_file("u.ini", "[sim]\ndt = 0.001\ndtt = 0.002\n[servo]\nmine = 1\n");
    hrl_cfg_load_file(c, f);
    hrl_cfg_double(c, "sim", "dt", 0.001, 0, 1);
    const char *const owned[] = {"sim", NULL};
    ck_assert_int_eq(hrl_cfg_finish(c, owned), -1); /* [servo] is someone else's: not an error */
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(c), "u.ini:3"));
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(c), "dtt"));
    hrl_cfg_free(c);

    c = hrl_cfg_new();
    hrl_cfg_set(c, "simm.dt=1");
    ck_assert_int_eq(hrl_cfg_finish(c, owned), -1);
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(c), "unknown section [simm]"));
    hrl_cfg_free(c);
}
END_TEST

START_TEST(dump_and_options)
{
    hrl_cfg_t *c = hrl_cfg_new();
    const char *f = write_file("d.ini", "[sim]\ndt = 0.002\n");
    ck_assert_int_eq(hrl_cfg_option(c, 'c', f), 1);
    ck_assert_int_eq(hrl_cfg_option(c, HRL_CFG_OPT_SET, "robot.gravity=9.5"), 1);
    ck_assert_int_eq(hrl_cfg_option(c, 'x', "y"), 0);
    hrl_cfg_double(c, "sim", "dt", 0.001, 0, 1);
    hrl_cfg_double(c, "robot", "gravity", 9.81, 0, 100);
    hrl_cfg_int(c, "robot", "absent", 7, 0, 10);
    char out[128];
    snprintf(out, sizeof out, "%s/dump.ini", dir);
    ck_assert_int_eq(hrl_cfg_dump(c, out), 0);
    hrl_cfg_free(c);
    /* the dump reads back to the same values, defaults included */
    c = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_load_file(c, out), 0);
    ck_assert_double_eq_tol(hrl_cfg_double(c, "sim", "dt", 0, 0, 1), 0.002, 1e-15);
    ck_assert_double_eq_tol(hrl_cfg_double(c, "robot", "gravity", 0, 0, 100), 9.5, 1e-15);
    ck_assert(hrl_cfg_has(c, "robot", "absent"));
    ck_assert_int_eq(hrl_cfg_int(c, "robot", "absent", 0, 0, 10), 7);
    hrl_cfg_free(c);
    c = hrl_cfg_new();
    char bad[128];
    snprintf(bad, sizeof bad, "%s/none.ini", dir);
    ck_assert_int_eq(hrl_cfg_option(c, 'c', bad), -1);
    hrl_cfg_free(c);
}
END_TEST

/* issue 17: a line longer than the parser's buffer was split, its tail read as the value */
START_TEST(long_line_is_an_error)
{
    char text[1024];
    char digits[400];
    memset(digits, '4', 300);
    digits[300] = 0;
    snprintf(text, sizeof text, "[servo]\n; fine\nu_max = 2%s5\nnext = 1\n", digits);
    hrl_cfg_t *c = hrl_cfg_new();
    const char *f = write_file("long.ini", text);
    ck_assert_int_eq(hrl_cfg_load_file(c, f), -1);
    ck_assert_ptr_nonnull(hrl_cfg_error(c));
    ck_assert_msg(strstr(hrl_cfg_error(c), "long.ini:3") != NULL, "%s", hrl_cfg_error(c));
    ck_assert_msg(strstr(hrl_cfg_error(c), "longer than") != NULL, "%s", hrl_cfg_error(c));
    hrl_cfg_free(c);
    /* a long comment is as wrong: it would be split the same way */
    snprintf(text, sizeof text, "[servo]\n;%s\nu_max = 5\n", digits);
    c = hrl_cfg_new();
    f = write_file("long2.ini", text);
    ck_assert_int_eq(hrl_cfg_load_file(c, f), -1);
    ck_assert_msg(strstr(hrl_cfg_error(c), "long2.ini:2") != NULL, "%s", hrl_cfg_error(c));
    hrl_cfg_free(c);
    /* a line just within the limit, and a last line without a newline, still load; line numbers
     * stay right after them */
    char ok[256];
    memset(ok, '1', 150);
    ok[150] = 0;
    snprintf(text, sizeof text, "[servo]\nname = %s\nbad\n", ok);
    c = hrl_cfg_new();
    f = write_file("fit.ini", text);
    ck_assert_int_eq(hrl_cfg_load_file(c, f), -1);
    ck_assert_msg(strstr(hrl_cfg_error(c), "fit.ini:3: syntax") != NULL, "%s", hrl_cfg_error(c));
    hrl_cfg_free(c);
    c = hrl_cfg_new();
    f = write_file("eof.ini", "[servo]\nu_max = 5");
    ck_assert_int_eq(hrl_cfg_load_file(c, f), 0);
    ck_assert_double_eq(hrl_cfg_double(c, "servo", "u_max", 1, 0, 100), 5);
    hrl_cfg_free(c);
}
END_TEST

/* issue 17: strtol base 0 read 010 as 8 (octal); decimal, or an explicit 0x for hex (CAN ids) */
START_TEST(integers_are_decimal_or_explicit_hex)
{
    hrl_cfg_t *c = hrl_cfg_new();
    const char *f = write_file("oct.ini", "[run]\nmax_trials = 010\n");
    ck_assert_int_eq(hrl_cfg_load_file(c, f), 0);
    hrl_cfg_int(c, "run", "max_trials", 1000, 1, 100000);
    ck_assert_ptr_nonnull(hrl_cfg_error(c));
    ck_assert_msg(strstr(hrl_cfg_error(c), "oct.ini:2") && strstr(hrl_cfg_error(c), "decimal"),
                  "%s", hrl_cfg_error(c));
    hrl_cfg_free(c);
    static const char *const bad[] = {"-010", "0b1", "08", "1e3", "0x", "0x-1", "- 1", "5x", NULL};
    for (int i = 0; bad[i]; i++) {
        c = hrl_cfg_new();
        char a[64];
        snprintf(a, sizeof a, "run.n=%s", bad[i]);
        ck_assert_int_eq(hrl_cfg_set(c, a), 0);
        ck_assert_int_eq(hrl_cfg_int(c, "run", "n", 3, -100000, 100000), 3);
        ck_assert_msg(hrl_cfg_error(c) != NULL, "'%s' accepted", bad[i]);
        hrl_cfg_free(c);
    }
    c = hrl_cfg_new();
    f = write_file("hex.ini", "[pitch]\nid = 0x10\n[motor0]\nid = 0X7ff\n[run]\na = 0\nb = -12\n"
                              "c = +7\nd = 10\n");
    ck_assert_int_eq(hrl_cfg_load_file(c, f), 0);
    ck_assert_int_eq(hrl_cfg_int(c, "pitch", "id", 1, 1, 0x7FF), 16);
    ck_assert_int_eq(hrl_cfg_int(c, "motor0", "id", 1, 1, 0x7FF), 0x7FF);
    ck_assert_int_eq(hrl_cfg_int(c, "run", "a", 5, -100, 100), 0);
    ck_assert_int_eq(hrl_cfg_int(c, "run", "b", 5, -100, 100), -12);
    ck_assert_int_eq(hrl_cfg_int(c, "run", "c", 5, -100, 100), 7);
    ck_assert_int_eq(hrl_cfg_int(c, "run", "d", 5, -100, 100), 10);
    ck_assert_ptr_null(hrl_cfg_error(c));
    hrl_cfg_free(c);
    /* the shipped CAN file keeps its hex id */
    c = hrl_cfg_new();
    ck_assert_msg(hrl_cfg_load_file(c, "config/can.ini") == 0, "%s", hrl_cfg_error(c));
    ck_assert_int_eq(hrl_cfg_int(c, "pitch", "id", 1, 1, 0x7FF), 0x10);
    ck_assert_ptr_null(hrl_cfg_error(c));
    hrl_cfg_free(c);
}
END_TEST

/* issue 17: -c DIR read as an empty config, -c /dev/zero and a FIFO hung */
START_TEST(only_regular_files)
{
    hrl_cfg_t *c = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_load_file(c, dir), -1);
    ck_assert_ptr_nonnull(hrl_cfg_error(c));
    ck_assert_msg(strstr(hrl_cfg_error(c), "not a regular file"), "%s", hrl_cfg_error(c));
    ck_assert_ptr_null(strchr(hrl_cfg_error(c), '\n'));
    hrl_cfg_free(c);
    c = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_load_file(c, "/dev/zero"), -1);
    ck_assert_msg(strstr(hrl_cfg_error(c), "/dev/zero: not a regular file"), "%s", hrl_cfg_error(c));
    hrl_cfg_free(c);
    char fifo[128];
    snprintf(fifo, sizeof fifo, "%s/fifo.ini", dir);
    ck_assert_int_eq(mkfifo(fifo, 0600), 0);
    c = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_option(c, 'c', fifo), -1); /* no writer: this hung in open() */
    ck_assert_msg(strstr(hrl_cfg_error(c), "not a regular file"), "%s", hrl_cfg_error(c));
    hrl_cfg_free(c);
    /* an include of a directory is refused the same way */
    char inc[256];
    snprintf(inc, sizeof inc, "[config]\ninclude = %s\n", dir);
    c = hrl_cfg_new();
    const char *f = write_file("inc.ini", inc);
    ck_assert_int_eq(hrl_cfg_load_file(c, f), -1);
    ck_assert_msg(strstr(hrl_cfg_error(c), "not a regular file"), "%s", hrl_cfg_error(c));
    hrl_cfg_free(c);
}
END_TEST

/* non-finite and overflowing values are errors, never a value compared with the range */
/* Every config error is one line, whatever the text it quotes (found by fuzz_config: a --set
 * with a newline in it gave a two-line error). */
START_TEST(errors_are_one_line)
{
    static const char *const sets[] = {"a\nb", "servo.k_deg=1\n2", "servo.k\tdeg", "\x1b[2J"};
    for (int i = 0; i < 4; i++) {
        hrl_cfg_t *c = hrl_cfg_new();
        hrl_cfg_set(c, sets[i]);
        hrl_cfg_double(c, "servo", "k_deg", 1.0, 0.0, 10.0);
        const char *e = hrl_cfg_error(c);
        ck_assert_ptr_nonnull(e);
        for (const char *p = e; *p; p++) ck_assert_msg((unsigned char)*p >= 0x20 && *p != 0x7f, "control character in '%s'", e);
        hrl_cfg_free(c);
    }
}
END_TEST

START_TEST(non_finite_and_overflow_refused)
{
    static const char *const bad[] = {"nan", "NaN", "-nan", "inf", "-inf", "infinity", "1e999",
                                      "-1e999", "0x1p3", "nan(123)", NULL};
    for (int i = 0; bad[i]; i++) {
        hrl_cfg_t *c = hrl_cfg_new();
        char a[64];
        snprintf(a, sizeof a, "servo.u_max=%s", bad[i]);
        ck_assert_int_eq(hrl_cfg_set(c, a), 0);
        double v = hrl_cfg_double(c, "servo", "u_max", 24, 0, 100);
        ck_assert_msg(v == 24 && hrl_cfg_error(c), "'%s' gave %g", bad[i], v);
        hrl_cfg_free(c);
        c = hrl_cfg_new();
        ck_assert_int_eq(hrl_cfg_set(c, a), 0);
        double l[3];
        hrl_cfg_doubles(c, "servo", "u_max", l, 3, NULL, 0);
        ck_assert_msg(hrl_cfg_error(c) != NULL, "list '%s' accepted", bad[i]);
        hrl_cfg_free(c);
    }
    static const char *const ibad[] = {"99999999999999999999", "-99999999999999999999",
                                       "0xffffffffffffffffff", NULL};
    for (int i = 0; ibad[i]; i++) {
        hrl_cfg_t *c = hrl_cfg_new();
        char a[64];
        snprintf(a, sizeof a, "run.n=%s", ibad[i]);
        ck_assert_int_eq(hrl_cfg_set(c, a), 0);
        ck_assert_int_eq(hrl_cfg_int(c, "run", "n", 3, 0, 100), 3);
        ck_assert_msg(hrl_cfg_error(c) != NULL, "'%s' accepted", ibad[i]);
        hrl_cfg_free(c);
    }
}
END_TEST

/* A relative include not beside its file is looked for in HRL_CONFIG_PATH's folders in order (a
 * copy of config/robot-hw.ini elsewhere still finds can.ini); one beside its file wins; none found
 * is an error that names the file and says where it looked. */
START_TEST(include_search_path)
{
    char sub1[128], sub2[128], path[300];
    snprintf(sub1, sizeof sub1, "%s/one", dir);
    snprintf(sub2, sizeof sub2, "%s/two", dir);
    ck_assert_int_eq(mkdir(sub1, 0700), 0);
    ck_assert_int_eq(mkdir(sub2, 0700), 0);
    write_file("one/inc.ini", "[sim]\ndt = 0.004\n");
    write_file("two/inc.ini", "[sim]\ndt = 0.002\n");
    const char *top = write_file("top.ini", "[config]\ninclude = inc.ini\n[sim]\ntau_limit = 20\n");
    snprintf(path, sizeof path, "/nonexistent:%s:%s", sub1, sub2);
    setenv("HRL_CONFIG_PATH", path, 1);
    hrl_cfg_t *c = hrl_cfg_new();
    ck_assert_msg(hrl_cfg_load_file(c, top) == 0, "%s", hrl_cfg_error(c));
    ck_assert_double_eq_tol(hrl_cfg_double(c, "sim", "dt", 0, 0, 1), 0.004, 1e-15); /* first folder */
    ck_assert_double_eq_tol(hrl_cfg_double(c, "sim", "tau_limit", 0, 0, 100), 20, 1e-15);
    hrl_cfg_free(c);
    /* beside the including file first */
    write_file("inc.ini", "[sim]\ndt = 0.008\n");
    c = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_load_file(c, top), 0);
    ck_assert_double_eq_tol(hrl_cfg_double(c, "sim", "dt", 0, 0, 1), 0.008, 1e-15);
    hrl_cfg_free(c);
    /* found nowhere: an error naming the include and the search path */
    const char *lone = write_file("lone.ini", "[config]\ninclude = nowhere.ini\n");
    c = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_load_file(c, lone), -1);
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(c), "nowhere.ini"));
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(c), "HRL_CONFIG_PATH"));
    hrl_cfg_free(c);
    unsetenv("HRL_CONFIG_PATH");
}
END_TEST

int main(void)
{
    Suite *s = suite_create("config");
    TCase *t = tcase_create("config");
    tcase_add_checked_fixture(t, setup, teardown);
    tcase_add_test(t, getters_and_defaults);
    tcase_add_test(t, override_order);
    tcase_add_test(t, errors_name_file_line_key);
    tcase_add_test(t, missing_file_and_syntax);
    tcase_add_test(t, unknown_keys_and_sections);
    tcase_add_test(t, dump_and_options);
    tcase_add_test(t, long_line_is_an_error);
    tcase_add_test(t, integers_are_decimal_or_explicit_hex);
    tcase_add_test(t, only_regular_files);
    tcase_add_test(t, non_finite_and_overflow_refused);
    tcase_add_test(t, errors_are_one_line);
    tcase_add_test(t, include_search_path);
    suite_add_tcase(s, t);
    SRunner *r = srunner_create(s);
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? 1 : 0;
}
