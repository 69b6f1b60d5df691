/* Unit tests of the shared command-line conventions (common/cli.c): strict seeds (the mains'
 * strtoull took -1 as 2^64 - 1 and 0x10 as 16), finite positive durations, numbers and integers,
 * usage errors that exit 2, the LCM URL's ttl, and the effective configuration printed as INI. */
#include <check.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "common/cli.h"
#include "common/config.h"

START_TEST(seeds_are_strict_decimal)
{
    static const struct {
        const char *s;
        uint64_t want;
    } good[] = {{"0", 0}, {"1", 1}, {"42", 42}, {"18446744073709551615", UINT64_MAX}};
    for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
        uint64_t v = 7;
        ck_assert_msg(hrl_parse_seed(good[i].s, &v) == 0, "'%s' refused", good[i].s);
        ck_assert_msg(v == good[i].want, "'%s' gave %llu", good[i].s, (unsigned long long)v);
    }
    static const char *const bad[] = {"-1", "+1", "0x10", "010", "18446744073709551616",
                                      "99999999999999999999999", " 5", "5 ", "5x", "",
                                      "1e3", "-0", "\t5", "5\n", "١", NULL};
    for (int i = 0; bad[i]; i++) {
        uint64_t v = 7;
        ck_assert_msg(hrl_parse_seed(bad[i], &v) == -1, "'%s' accepted as %llu", bad[i],
                      (unsigned long long)v);
        ck_assert_msg(v == 7, "'%s' changed the output", bad[i]);
    }
}
END_TEST

/* Every string of digits up to 20 long: accepted exactly when it is the decimal of a 64-bit value
 * without a leading zero (the oracle: the value printed back is the string). */
START_TEST(seed_round_trip)
{
    char s[32];
    for (int len = 1; len <= 21; len++) {
        for (int k = 0; k < 200; k++) {
            for (int i = 0; i < len; i++) s[i] = (char)('0' + (k * 7 + i * 3 + len) % 10);
            if (k % 3 == 0) s[0] = '1';
            if (k % 50 == 1) memset(s, '9', (size_t)len);
            s[len] = 0;
            uint64_t v;
            int r = hrl_parse_seed(s, &v);
            char back[32];
            if (r == 0) {
                snprintf(back, sizeof back, "%llu", (unsigned long long)v);
                ck_assert_msg(!strcmp(back, s), "'%s' read as %s", s, back);
            } else {
                /* refused: a leading zero, or more than 2^64 - 1 */
                ck_assert_msg((len > 1 && s[0] == '0') || len > 20 ||
                                  (len == 20 && strcmp(s, "18446744073709551615") > 0),
                              "'%s' refused", s);
            }
        }
    }
}
END_TEST

START_TEST(durations_are_finite_and_positive)
{
    double v = 0;
    ck_assert_int_eq(hrl_parse_duration("2.5", &v), 0);
    ck_assert(v == 2.5);
    ck_assert_int_eq(hrl_parse_duration("1e-3", &v), 0);
    ck_assert(v == 1e-3);
    static const char *const bad[] = {"inf", "Inf", "infinity", "nan", "-nan", "-1", "0", "-0",
                                      "0.0", "1e999", "0x10", "0x1p3", "", " ", "5s", "1,5",
                                      NULL};
    for (int i = 0; bad[i]; i++) {
        v = 7;
        ck_assert_msg(hrl_parse_duration(bad[i], &v) == -1, "'%s' accepted as %g", bad[i], v);
        ck_assert(v == 7);
    }
}
END_TEST

START_TEST(numbers_and_integers)
{
    double d;
    ck_assert_int_eq(hrl_parse_number("-0.5", &d), 0);
    ck_assert(d == -0.5);
    ck_assert_int_eq(hrl_parse_number("0", &d), 0);
    ck_assert_int_eq(hrl_parse_number("nan", &d), -1);
    ck_assert_int_eq(hrl_parse_number("-inf", &d), -1);
    ck_assert_int_eq(hrl_parse_number("x", &d), -1);
    long l;
    ck_assert_int_eq(hrl_parse_integer("-1", &l), 0);
    ck_assert_int_eq(l, -1);
    ck_assert_int_eq(hrl_parse_integer("80", &l), 0);
    ck_assert_int_eq(l, 80);
    static const char *const bad[] = {"08", "0x10", "1.5", "", " 1", "1 ", "99999999999999999999",
                                      "-", "+", NULL};
    for (int i = 0; bad[i]; i++)
        ck_assert_msg(hrl_parse_integer(bad[i], &l) == -1, "'%s' accepted as %ld", bad[i], l);
}
END_TEST

START_TEST(cli_seed_accepts_good)
{
    ck_assert(hrl_cli_seed("t", "--seed", "12") == 12);
    ck_assert(hrl_cli_duration("t", "--wait-s", "0.5", 3600) == 0.5);
    ck_assert_int_eq(hrl_cli_integer("t", "--n", "-1", -1, 5), -1);
}
END_TEST

/* usage errors end the process with status 2 (each in a process of its own: tcase_add_exit_test) */
START_TEST(cli_seed_minus_one_exits_2) { hrl_cli_seed("t", "--seed", "-1"); }
END_TEST
START_TEST(cli_seed_overflow_exits_2) { hrl_cli_seed("t", "--seed", "18446744073709551616"); }
END_TEST
START_TEST(cli_duration_inf_exits_2) { hrl_cli_duration("t", "--wait-s", "inf", 1e9); }
END_TEST
START_TEST(cli_duration_above_max_exits_2) { hrl_cli_duration("t", "--wait-s", "7200", 3600); }
END_TEST
START_TEST(cli_integer_range_exits_2) { hrl_cli_integer("t", "--priority", "90", 1, 89); }
END_TEST
START_TEST(getopt_unknown_exits_2)
{
    static const struct option lo[] = {{"help", no_argument, NULL, 'h'}, HRL_CLI_LONG_OPTIONS,
                                       {NULL, 0, NULL, 0}};
    char *argv[] = {"t", "--nosuch", NULL};
    optind = 1;
    while (hrl_cli_getopt("t", 2, argv, "h", lo) != -1) {
    }
}
END_TEST
START_TEST(getopt_missing_value_exits_2)
{
    static const struct option lo[] = {{"seed", required_argument, NULL, 's'}, {NULL, 0, NULL, 0}};
    char *argv[] = {"t", "--seed", NULL};
    optind = 1;
    while (hrl_cli_getopt("t", 2, argv, "s:", lo) != -1) {
    }
}
END_TEST
START_TEST(getopt_version_exits_0)
{
    static const struct option lo[] = {HRL_CLI_LONG_OPTIONS, {NULL, 0, NULL, 0}};
    char *argv[] = {"t", "--version", NULL};
    optind = 1;
    while (hrl_cli_getopt("t", 2, argv, "", lo) != -1) {
    }
    exit(3); /* not reached when --version exits 0 */
}
END_TEST

START_TEST(getopt_passes_options_through)
{
    static const struct option lo[] = {{"seed", required_argument, NULL, 's'}, HRL_CLI_LONG_OPTIONS,
                                       {NULL, 0, NULL, 0}};
    char *argv[] = {"t", "-s", "3", "--print-config", "cmd", NULL};
    optind = 1;
    int seen_s = 0, seen_p = 0, o;
    while ((o = hrl_cli_getopt("t", 5, argv, "s:", lo)) != -1) {
        if (o == 's') seen_s = !strcmp(optarg, "3");
        if (o == HRL_CLI_OPT_PRINT_CONFIG) seen_p = 1;
    }
    ck_assert(seen_s && seen_p);
    ck_assert_int_eq(optind, 4);
    ck_assert_str_eq(argv[optind], "cmd");
}
END_TEST

START_TEST(version_line)
{
    ck_assert(hrl_version[0] != 0);
    ck_assert(hrl_commit[0] != 0);
    char buf[256];
    FILE *f = fmemopen(buf, sizeof buf, "w");
    hrl_cli_print_version("hrl-x", f);
    fclose(f);
    char want[256];
    snprintf(want, sizeof want, "hrl-x %s (commit %s)\n", hrl_version, hrl_commit);
    ck_assert_str_eq(buf, want);
}
END_TEST

START_TEST(url_ttl)
{
    ck_assert_int_eq(hrl_lcm_url_ttl("udpm://239.255.76.67:7667?ttl=0"), 0);
    ck_assert_int_eq(hrl_lcm_url_ttl("udpm://239.255.76.67:7667?recv_buf_size=9&ttl=3"), 3);
    ck_assert_int_eq(hrl_lcm_url_ttl("udpm://239.255.76.67:7667?ttl=1&recv_buf_size=9"), 1);
    ck_assert_int_eq(hrl_lcm_url_ttl("udpm://239.255.76.67:7667"), 0);
    ck_assert_int_eq(hrl_lcm_url_ttl("udpm://239.255.76.67:7667?ttl=x"), -1);
    ck_assert_int_eq(hrl_lcm_url_ttl("udpm://h:1?attl=5"), 0); /* another key */
    ck_assert_int_eq(hrl_lcm_url_ttl("file:///tmp/ttl=5.log"), 0); /* not in the query */
}
END_TEST

/* --print-config's text is INI that reads back to the same values, defaults included */
START_TEST(print_config_round_trips)
{
    hrl_cfg_t *c = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_set(c, "servo.k_deg=3.5"), 0);
    ck_assert_int_eq(hrl_cfg_set_as(c, "servo.mode=clocked", "--mode"), 0);
    hrl_cfg_double(c, "servo", "k_deg", 1, 0, 10);
    hrl_cfg_int(c, "rt", "cpu", -1, -1, 64);
    static const char *const modes[] = {"lockstep", "clocked", NULL};
    ck_assert_int_eq(hrl_cfg_choice(c, "servo", "mode", modes, 0), 1);
    hrl_cfg_double(c, "servo", "b_deg", 0.25, 0, 10);
    char path[] = "/tmp/hrl_cli_cfg_XXXXXX";
    int fd = mkstemp(path);
    ck_assert_int_ge(fd, 0);
    FILE *f = fdopen(fd, "w");
    ck_assert_int_eq(hrl_cfg_print(c, f), 0);
    fclose(f);
    hrl_cfg_t *d = hrl_cfg_new();
    ck_assert_msg(hrl_cfg_load_file(d, path) == 0, "%s", hrl_cfg_error(d));
    ck_assert(hrl_cfg_double(d, "servo", "k_deg", 0, 0, 10) == 3.5);
    ck_assert(hrl_cfg_double(d, "servo", "b_deg", 0, 0, 10) == 0.25);
    ck_assert_int_eq(hrl_cfg_int(d, "rt", "cpu", 0, -1, 64), -1);
    ck_assert_int_eq(hrl_cfg_choice(d, "servo", "mode", modes, 0), 1);
    static const char *const owned[] = {"servo", "rt", NULL};
    ck_assert_msg(hrl_cfg_finish(d, owned) == 0, "%s", hrl_cfg_error(d)); /* nothing else in it */
    unlink(path);
    hrl_cfg_free(d);
    hrl_cfg_free(c);
}
END_TEST

/* a value given by a program's own option is named by that option in an error */
START_TEST(set_as_names_the_option)
{
    hrl_cfg_t *c = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_set_as(c, "servo.mode=clokced", "--mode"), 0);
    static const char *const modes[] = {"lockstep", "clocked", NULL};
    hrl_cfg_choice(c, "servo", "mode", modes, 0);
    const char *e = hrl_cfg_error(c);
    ck_assert_ptr_nonnull(e);
    ck_assert_msg(!strncmp(e, "--mode", 6) && !strstr(e, "--set"), "%s", e);
    ck_assert_msg(strstr(e, "clokced") != NULL, "%s", e);
    hrl_cfg_free(c);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("cli");
    TCase *t = tcase_create("cli");
    tcase_add_test(t, seeds_are_strict_decimal);
    tcase_add_test(t, seed_round_trip);
    tcase_add_test(t, durations_are_finite_and_positive);
    tcase_add_test(t, numbers_and_integers);
    tcase_add_test(t, cli_seed_accepts_good);
    tcase_add_exit_test(t, cli_seed_minus_one_exits_2, 2);
    tcase_add_exit_test(t, cli_seed_overflow_exits_2, 2);
    tcase_add_exit_test(t, cli_duration_inf_exits_2, 2);
    tcase_add_exit_test(t, cli_duration_above_max_exits_2, 2);
    tcase_add_exit_test(t, cli_integer_range_exits_2, 2);
    tcase_add_exit_test(t, getopt_unknown_exits_2, 2);
    tcase_add_exit_test(t, getopt_missing_value_exits_2, 2);
    tcase_add_exit_test(t, getopt_version_exits_0, 0);
    tcase_add_test(t, getopt_passes_options_through);
    tcase_add_test(t, version_line);
    tcase_add_test(t, url_ttl);
    tcase_add_test(t, print_config_round_trips);
    tcase_add_test(t, set_as_names_the_option);
    suite_add_tcase(s, t);
    SRunner *r = srunner_create(s);
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? 1 : 0;
}
