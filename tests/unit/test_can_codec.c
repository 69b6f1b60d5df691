/* The MIT actuator codec and the DBC-style signal codec against frames worked out by hand
 * (docs/can.md shows the arithmetic), at the range edges too. */
#include <check.h>
#include <math.h>
#include <string.h>

#include "drivers/can_mit.h"
#include "drivers/can_signal.h"

static hrl_mit_range_t R;
static void setup(void) { hrl_mit_range_default(&R); }

#define EXPECT_BYTES(got, ...)                                                                     \
    do {                                                                                           \
        const uint8_t exp_[] = {__VA_ARGS__};                                                      \
        for (size_t i_ = 0; i_ < sizeof exp_; i_++)                                                \
            ck_assert_msg((got)[i_] == exp_[i_], "byte %zu: got %02X, want %02X", i_, (got)[i_],   \
                          exp_[i_]);                                                               \
    } while (0)

START_TEST(cmd_min_max_saturate)
{
    uint8_t b[8];
    hrl_mit_encode_cmd(&R, &(hrl_mit_cmd_t){-12.5, -50, 0, 0, -25}, b);
    EXPECT_BYTES(b, 0, 0, 0, 0, 0, 0, 0, 0);
    hrl_mit_encode_cmd(&R, &(hrl_mit_cmd_t){-100, -1e9, -3, -1, -25.01}, b);
    EXPECT_BYTES(b, 0, 0, 0, 0, 0, 0, 0, 0);
    hrl_mit_encode_cmd(&R, &(hrl_mit_cmd_t){12.5, 50, 500, 5, 25}, b);
    EXPECT_BYTES(b, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF);
    hrl_mit_encode_cmd(&R, &(hrl_mit_cmd_t){13, 51, 501, 6, 1e9}, b);
    EXPECT_BYTES(b, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF);
    hrl_mit_encode_cmd(&R, &(hrl_mit_cmd_t){NAN, NAN, NAN, NAN, NAN}, b);
    EXPECT_BYTES(b, 0, 0, 0, 0, 0, 0, 0, 0);
}
END_TEST

START_TEST(cmd_zero_and_worked_example)
{
    uint8_t b[8];
    /* 0 in a symmetric range truncates to the code just below the middle */
    hrl_mit_encode_cmd(&R, &(hrl_mit_cmd_t){0, 0, 0, 0, 0}, b);
    EXPECT_BYTES(b, 0x7F, 0xFF, 0x7F, 0xF0, 0x00, 0x00, 0x07, 0xFF);
    /* p 1.0 -> 35388 = 8A3C; v 10 -> 2457 = 999; kp 100 -> 819 = 333; kd 1 -> 333; t 5 -> 999 */
    hrl_mit_encode_cmd(&R, &(hrl_mit_cmd_t){1.0, 10, 100, 1, 5}, b);
    EXPECT_BYTES(b, 0x8A, 0x3C, 0x99, 0x93, 0x33, 0x33, 0x39, 0x99);
    hrl_mit_cmd_t c;
    ck_assert_int_eq(hrl_mit_decode_cmd(&R, b, 8, &c), 0);
    ck_assert_double_eq_tol(c.p, 35388.0 * 25 / 65535 - 12.5, 1e-12);
    ck_assert_double_eq_tol(c.v, 10.0, 1e-12);
    ck_assert_double_eq_tol(c.kp, 100.0, 1e-12);
    ck_assert_double_eq_tol(c.kd, 1.0, 1e-12);
    ck_assert_double_eq_tol(c.t, 5.0, 1e-12);
    ck_assert_int_eq(hrl_mit_decode_cmd(&R, b, 7, &c), -1);
    uint8_t enter[8];
    hrl_mit_encode_special(HRL_MIT_ENTER, enter);
    ck_assert_int_eq(hrl_mit_decode_cmd(&R, enter, 8, &c), -1);
}
END_TEST

START_TEST(cmd_round_trip_within_one_step)
{
    uint8_t b[8];
    hrl_mit_cmd_t c;
    for (double t = -25; t <= 25; t += 0.37) {
        hrl_mit_encode_cmd(&R, &(hrl_mit_cmd_t){t / 2, t, 0, 0, t}, b);
        hrl_mit_decode_cmd(&R, b, 8, &c);
        /* truncation: the decoded value is at most one step below */
        ck_assert(c.t <= t + 1e-12 && c.t > t - 50.0 / 4095 - 1e-12);
        ck_assert(c.p <= t / 2 + 1e-12 && c.p > t / 2 - 25.0 / 65535 - 1e-12);
    }
}
END_TEST

START_TEST(reply_short_and_extended)
{
    uint8_t b[8];
    hrl_mit_reply_t m = {.id = 1, .p = 0, .v = 0, .t = 0};
    ck_assert_int_eq(hrl_mit_encode_reply(&R, &m, b), 6);
    EXPECT_BYTES(b, 0x01, 0x7F, 0xFF, 0x7F, 0xF7, 0xFF);
    hrl_mit_reply_t r;
    ck_assert_int_eq(hrl_mit_decode_reply(&R, b, 6, &r), 0);
    ck_assert_int_eq(r.id, 1);
    ck_assert(!r.extended && isnan(r.temp_c) && r.error == 0);
    ck_assert_double_eq_tol(r.p, 32767.0 * 25 / 65535 - 12.5, 1e-12);
    ck_assert_double_eq_tol(r.v, 2047.0 * 100 / 4095 - 50, 1e-12);
    ck_assert_double_eq_tol(r.t, 2047.0 * 50 / 4095 - 25, 1e-12);

    const uint8_t ext[8] = {0x02, 0x80, 0x00, 0x80, 0x08, 0x00, 0x41, 0x01};
    ck_assert_int_eq(hrl_mit_decode_reply(&R, ext, 8, &r), 0);
    ck_assert_int_eq(r.id, 2);
    ck_assert(r.extended);
    ck_assert_double_eq_tol(r.temp_c, 25.0, 1e-12);
    ck_assert_int_eq(r.error, HRL_MIT_ERR_OVER_TEMP);
    ck_assert_double_eq_tol(r.p, 32768.0 * 25 / 65535 - 12.5, 1e-12);
    ck_assert_double_eq_tol(r.t, 2048.0 * 50 / 4095 - 25, 1e-12);
    /* and back */
    uint8_t b2[8];
    ck_assert_int_eq(hrl_mit_encode_reply(&R, &r, b2), 8);
    ck_assert_mem_eq(b2, ext, 8);

    const uint8_t top[6] = {0x01, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
    hrl_mit_decode_reply(&R, top, 6, &r);
    ck_assert_double_eq_tol(r.p, 12.5, 1e-12);
    ck_assert_double_eq_tol(r.v, 50, 1e-12);
    ck_assert_double_eq_tol(r.t, 25, 1e-12);
    const uint8_t bottom[6] = {0x01, 0, 0, 0, 0, 0};
    hrl_mit_decode_reply(&R, bottom, 6, &r);
    ck_assert_double_eq_tol(r.p, -12.5, 1e-12);
    ck_assert_double_eq_tol(r.v, -50, 1e-12);
    ck_assert_double_eq_tol(r.t, -25, 1e-12);
    for (int len = 0; len <= 8; len++)
        if (len != 6 && len != 8) ck_assert_int_eq(hrl_mit_decode_reply(&R, ext, len, &r), -1);
}
END_TEST

START_TEST(reply_position_wraps_not_saturates)
{
    uint8_t b[8];
    hrl_mit_reply_t r;
    /* 13.5 rad is one rad past the top: the firmware's counter wraps to -11.5 */
    hrl_mit_encode_reply(&R, &(hrl_mit_reply_t){.id = 1, .p = 13.5}, b);
    hrl_mit_decode_reply(&R, b, 6, &r);
    ck_assert_double_eq_tol(r.p, -11.5, 25.0 / 65535);
}
END_TEST

START_TEST(special_frames)
{
    uint8_t b[8];
    hrl_mit_encode_special(HRL_MIT_ENTER, b);
    EXPECT_BYTES(b, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFC);
    ck_assert_int_eq(hrl_mit_decode_special(b, 8), HRL_MIT_ENTER);
    hrl_mit_encode_special(HRL_MIT_EXIT, b);
    ck_assert_int_eq(b[7], 0xFD);
    ck_assert_int_eq(hrl_mit_decode_special(b, 8), HRL_MIT_EXIT);
    hrl_mit_encode_special(HRL_MIT_ZERO, b);
    ck_assert_int_eq(b[7], 0xFE);
    ck_assert_int_eq(hrl_mit_decode_special(b, 8), HRL_MIT_ZERO);
    ck_assert_int_eq(hrl_mit_decode_special(b, 7), HRL_MIT_NONE);
    b[7] = 0xFB;
    ck_assert_int_eq(hrl_mit_decode_special(b, 8), HRL_MIT_NONE);
    b[7] = 0xFC;
    b[3] = 0xFE;
    ck_assert_int_eq(hrl_mit_decode_special(b, 8), HRL_MIT_NONE);
}
END_TEST

START_TEST(unwrap_tracks_turns)
{
    hrl_mit_unwrap_t u = {0};
    ck_assert_double_eq_tol(hrl_mit_unwrap(&u, &R, 12.0), 12.0, 1e-12);
    ck_assert_double_eq_tol(hrl_mit_unwrap(&u, &R, -12.4), 12.6, 1e-12); /* wrapped upward */
    ck_assert_double_eq_tol(hrl_mit_unwrap(&u, &R, -5.0), 20.0, 1e-12);
    ck_assert_double_eq_tol(hrl_mit_unwrap(&u, &R, 12.3), 12.3, 1e-12); /* and back down */
    ck_assert_double_eq_tol(hrl_mit_unwrap(&u, &R, -12.0), 13.0, 1e-12);
    ck_assert_double_eq_tol(hrl_mit_unwrap(&u, &R, 12.4), 12.4, 1e-12);
    ck_assert_double_eq_tol(hrl_mit_unwrap(&u, &R, -12.0), 13.0, 1e-12);
    ck_assert_double_eq_tol(hrl_mit_unwrap(&u, &R, -11.0), 14.0, 1e-12);
}
END_TEST

START_TEST(signal_decode)
{
    hrl_can_signal_t le16 = {.start = 0, .length = 2, .is_signed = true, .scale = 0.01};
    const uint8_t a[8] = {0x18, 0xFC, 0x12, 0x34, 0x80, 0x00, 0x00, 0xFF};
    ck_assert_double_eq_tol(hrl_can_signal_decode(&le16, a), -10.0, 1e-12); /* 0xFC18 = -1000 */
    hrl_can_signal_t be16u = {.start = 2, .length = 2, .big_endian = true, .scale = 1, .offset = -100};
    ck_assert_double_eq_tol(hrl_can_signal_decode(&be16u, a), 4660 - 100, 1e-12);
    hrl_can_signal_t le16u = {.start = 2, .length = 2, .scale = 1};
    ck_assert_double_eq_tol(hrl_can_signal_decode(&le16u, a), 0x3412, 1e-12);
    hrl_can_signal_t be24s = {.start = 4, .length = 3, .big_endian = true, .is_signed = true, .scale = 1};
    ck_assert_double_eq_tol(hrl_can_signal_decode(&be24s, a), -8388608.0, 1e-9);
    const uint8_t ones[4] = {0xFF, 0xFF, 0xFF, 0xFF};
    hrl_can_signal_t le32s = {.start = 0, .length = 4, .is_signed = true, .scale = 0.5};
    ck_assert_double_eq_tol(hrl_can_signal_decode(&le32s, ones), -0.5, 1e-12);
    hrl_can_signal_t le32u = {.start = 0, .length = 4, .scale = 1};
    ck_assert_double_eq_tol(hrl_can_signal_decode(&le32u, ones), 4294967295.0, 1e-3);
    hrl_can_signal_t u8 = {.start = 7, .length = 1, .scale = 2, .offset = 1};
    ck_assert_double_eq_tol(hrl_can_signal_decode(&u8, a), 511.0, 1e-12);
}
END_TEST

START_TEST(signal_encode_round_trip_and_saturation)
{
    uint8_t b[8] = {0};
    hrl_can_signal_t le16 = {.start = 0, .length = 2, .is_signed = true, .scale = 0.01};
    hrl_can_signal_encode(&le16, -10.0, b);
    EXPECT_BYTES(b, 0x18, 0xFC);
    hrl_can_signal_encode(&le16, 400.0, b); /* 40000 counts > 32767 */
    EXPECT_BYTES(b, 0xFF, 0x7F);
    hrl_can_signal_encode(&le16, -400.0, b);
    EXPECT_BYTES(b, 0x00, 0x80);
    hrl_can_signal_t be16u = {.start = 2, .length = 2, .big_endian = true, .scale = 1, .offset = -100};
    hrl_can_signal_encode(&be16u, 4560, b);
    EXPECT_BYTES(b + 2, 0x12, 0x34);
    hrl_can_signal_encode(&be16u, -1000, b); /* below raw 0 */
    EXPECT_BYTES(b + 2, 0x00, 0x00);
    for (double x = -300; x < 300; x += 1.234) {
        hrl_can_signal_encode(&le16, x, b);
        ck_assert_double_eq_tol(hrl_can_signal_decode(&le16, b), x, 0.005 + 1e-9);
    }
}
END_TEST

START_TEST(signal_check)
{
    hrl_can_signal_t s = {.start = 2, .length = 2, .scale = 1};
    ck_assert_int_eq(hrl_can_signal_check(&s, 4), 0);
    ck_assert_int_eq(hrl_can_signal_check(&s, 3), -1);
    s.length = 5;
    ck_assert_int_eq(hrl_can_signal_check(&s, 8), -1);
    s.length = 2;
    s.scale = 0;
    ck_assert_int_eq(hrl_can_signal_check(&s, 8), -1);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("can_codec");
    TCase *tc = tcase_create("mit");
    tcase_add_checked_fixture(tc, setup, NULL);
    tcase_add_test(tc, cmd_min_max_saturate);
    tcase_add_test(tc, cmd_zero_and_worked_example);
    tcase_add_test(tc, cmd_round_trip_within_one_step);
    tcase_add_test(tc, reply_short_and_extended);
    tcase_add_test(tc, reply_position_wraps_not_saturates);
    tcase_add_test(tc, special_frames);
    tcase_add_test(tc, unwrap_tracks_turns);
    suite_add_tcase(s, tc);
    TCase *ts = tcase_create("signal");
    tcase_add_test(ts, signal_decode);
    tcase_add_test(ts, signal_encode_round_trip_and_saturation);
    tcase_add_test(ts, signal_check);
    suite_add_tcase(s, ts);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
