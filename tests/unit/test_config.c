/* Unit tests of the INI configuration (common/config.c): files, includes and --set overrides in
 * order, typed getters with ranges, errors that name file:line (or --set) and key, unknown keys and
 * sections, the dump of the effective configuration, and the common command-line options. */
#include <check.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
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
    suite_add_tcase(s, t);
    SRunner *r = srunner_create(s);
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? 1 : 0;
}
