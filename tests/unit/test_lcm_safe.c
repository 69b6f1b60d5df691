/* The length checks in front of trial_t and operator_t decoding (common/lcm_safe.c): real encodings
 * pass, a claimed length beyond the message, a negative one, a cut message and a string without
 * its NUL are refused before the generated decoder can allocate for them. */
#include <check.h>
#include <string.h>

#include "common/lcm_safe.h"

static int enc_trial(uint8_t *buf, int cap, int n)
{
    hrl_trial_t t;
    memset(&t, 0, sizeof t);
    int32_t cells[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    t.trial = 3;
    t.n_cells = n;
    t.cells = cells;
    return hrl_trial_t_encode(buf, 0, cap, &t);
}

START_TEST(trial_lengths)
{
    uint8_t b[512];
    for (int n = 0; n <= 8; n++) {
        int len = enc_trial(b, sizeof b, n);
        ck_assert_int_gt(len, 0);
        ck_assert_int_eq(hrl_trial_lengths_ok(b, len), 1);
        ck_assert_int_eq(hrl_trial_lengths_ok(b, len - 1), 0); /* cut by one byte */
    }
    int len = enc_trial(b, sizeof b, 2);
    /* n_cells is the 4 bytes before the cells: claim 2^30 of them */
    int at = len - 2 * 4 - 4;
    b[at] = 0x40, b[at + 1] = b[at + 2] = b[at + 3] = 0;
    ck_assert_int_eq(hrl_trial_lengths_ok(b, len), 0);
    b[at] = 0xff; /* negative */
    ck_assert_int_eq(hrl_trial_lengths_ok(b, len), 0);
    ck_assert_int_eq(hrl_trial_lengths_ok(b, 10), 0);
}
END_TEST

START_TEST(operator_lengths)
{
    hrl_operator_t o;
    memset(&o, 0, sizeof o);
    o.command = HRL_OPERATOR_T_CMD_ESTOP;
    o.origin = "host:42";
    uint8_t b[256];
    int len = hrl_operator_t_encode(b, 0, sizeof b, &o);
    ck_assert_int_gt(len, 0);
    ck_assert_int_eq(hrl_operator_lengths_ok(b, len), 1);
    ck_assert_int_eq(hrl_operator_lengths_ok(b, len - 1), 0);
    uint8_t c[256];
    memcpy(c, b, len);
    c[len - 1] = 'x'; /* no NUL at the end of the string */
    ck_assert_int_eq(hrl_operator_lengths_ok(c, len), 0);
    memcpy(c, b, len);
    c[len - 8 - 4] = 0x7f; /* the string claims 2 GB */
    ck_assert_int_eq(hrl_operator_lengths_ok(c, len), 0);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("lcm_safe");
    TCase *t = tcase_create("lengths");
    tcase_add_test(t, trial_lengths);
    tcase_add_test(t, operator_lengths);
    suite_add_tcase(s, t);
    SRunner *r = srunner_create(s);
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? 1 : 0;
}
