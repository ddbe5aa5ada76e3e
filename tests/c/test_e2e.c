/**
 * @file test_e2e.c
 * @brief cmocka tests of the E2E boundaries (frac_e2e.h) the generated mutants of frac_e2e.c found
 *        unpinned (tests/mutation/auto_mutate.py, group e2e): the shortest frame (2 bytes), the length
 *        limits, the max_delta clamp at both ends, the delta == max_delta edge, the CRC of 1- and 2-byte
 *        frames.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>

#include <cmocka.h>

#include "frac_e2e.h"

#define ID 0x123u

static void frame(uint8_t *p, size_t len, uint8_t counter)
{
    size_t i;
    for (i = 2u; i < len; i++) {
        p[i] = (uint8_t)(0x40u + i);
    }
    p[1] = (uint8_t)(counter & 0x0Fu);
    (void)frac_e2e_seal(ID, p, len);
}

static frac_e2e_verdict check(frac_e2e_rx_state *st, uint8_t counter, size_t len, size_t expected, uint8_t max_delta)
{
    uint8_t p[8] = { 0u };
    frame(p, len, counter);
    return frac_e2e_check(st, ID, p, len, expected, max_delta);
}

static void test_shortest_frame_is_two_bytes(void **state)
{
    frac_e2e_rx_state st = { 0u, false };
    uint8_t one[1] = { 0u };
    (void)state;
    assert_int_equal(check(&st, 3u, 2u, 2u, 1u), FRAC_E2E_OK); /* CRC + counter: accepted */
    assert_int_equal(check(&st, 4u, 2u, 2u, 1u), FRAC_E2E_OK);
    one[0] = frac_e2e_frame_crc(ID, one, 1u);
    assert_int_equal(frac_e2e_check(&st, ID, one, 1u, 1u, 1u), FRAC_E2E_BAD_LENGTH); /* no counter byte */
    assert_int_equal(frac_e2e_check(&st, ID, one, 0u, 0u, 1u), FRAC_E2E_BAD_LENGTH);
    assert_int_equal(check(&st, 5u, 3u, 2u, 1u), FRAC_E2E_BAD_LENGTH); /* longer than the DBC's */
    assert_int_equal(check(&st, 5u, 2u, 3u, 1u), FRAC_E2E_BAD_LENGTH); /* shorter than the DBC's */
}

static void test_max_delta_zero_means_one(void **state)
{
    frac_e2e_rx_state st = { 0u, false };
    (void)state;
    assert_int_equal(check(&st, 0u, 8u, 8u, 0u), FRAC_E2E_OK);
    assert_int_equal(check(&st, 1u, 8u, 8u, 0u), FRAC_E2E_OK);             /* +1: fine with max_delta 0 */
    assert_int_equal(check(&st, 3u, 8u, 8u, 0u), FRAC_E2E_WRONG_SEQUENCE); /* +2: not allowed */
}

static void test_delta_at_and_beyond_max_delta(void **state)
{
    frac_e2e_rx_state st = { 0u, false };
    (void)state;
    assert_int_equal(check(&st, 14u, 8u, 8u, 3u), FRAC_E2E_OK);
    assert_int_equal(check(&st, 1u, 8u, 8u, 3u), FRAC_E2E_OK_LOST_FRAMES); /* 14 -> 1: +3 across the wrap */
    assert_int_equal(check(&st, 2u, 8u, 8u, 3u), FRAC_E2E_OK);
    assert_int_equal(check(&st, 6u, 8u, 8u, 3u), FRAC_E2E_WRONG_SEQUENCE); /* +4 */
    assert_int_equal(check(&st, 8u, 8u, 8u, 3u), FRAC_E2E_OK_LOST_FRAMES); /* resynchronised on 6: +2 */
    assert_int_equal(check(&st, 8u, 8u, 8u, 3u), FRAC_E2E_REPEATED);
    assert_int_equal(check(&st, 7u, 8u, 8u, 15u), FRAC_E2E_OK_LOST_FRAMES); /* repeated frame kept 8: +15 */
    assert_int_equal(check(&st, 6u, 8u, 8u, 200u), FRAC_E2E_OK_LOST_FRAMES); /* clamped to 15: +15 */
}

static void test_crc_of_one_and_two_byte_frames(void **state)
{
    uint8_t a[2] = { 0u, 0x05u };
    uint8_t b[2] = { 0u, 0x06u };
    const uint8_t id_only[2] = { (uint8_t)(ID & 0xFFu), (uint8_t)(ID >> 8) };
    (void)state;
    /* a 1-byte frame's CRC covers the data ID only; a 2-byte frame's covers payload[1] too */
    assert_int_equal(frac_e2e_frame_crc(ID, a, 1u), frac_e2e_crc8h2f(id_only, 2u));
    assert_int_not_equal(frac_e2e_frame_crc(ID, a, 2u), frac_e2e_frame_crc(ID, b, 2u));
    assert_int_not_equal(frac_e2e_frame_crc(ID, a, 2u), frac_e2e_frame_crc(ID, a, 1u));
    assert_int_equal(frac_e2e_frame_crc(ID | 0x800u, a, 2u), frac_e2e_frame_crc(ID, a, 2u)); /* 11-bit ID */
    assert_int_equal(frac_e2e_counter_next(15u), 0u);
    assert_int_equal(frac_e2e_counter_next(0x1Fu), 0u); /* input taken mod 16 */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shortest_frame_is_two_bytes),
        cmocka_unit_test(test_max_delta_zero_means_one),
        cmocka_unit_test(test_delta_at_and_beyond_max_delta),
        cmocka_unit_test(test_crc_of_one_and_two_byte_frames),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
