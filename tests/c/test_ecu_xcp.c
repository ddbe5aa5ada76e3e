/**
 * @file test_ecu_xcp.c
 * @brief The ECU's XCP binding (firmware/src/frac_ecu_xcp.c) on the real application and law.
 *
 * - a write received between two sensor frames of one set takes effect as a whole at that set's step
 *   (the application's own tick, frac_app_tick, after the set: the law's force within the new F_max,
 *   the commanded force following through the output stage's slew limit);
 * - seed & key: the CMAC key unlocks, a wrong key closes the session and locks seeds out for 1 s;
 * - 20000 random XCP packets while the car drives: every commanded force within +-4000 N, the
 *   working page always passes frac_params_check and the A2L limits; and while nothing is unlocked
 *   (the attacker's view) every output frame is bit-identical to an ECU without XCP.
 *
 * Sensor samples are a plausible trajectory (deflection change = reported rate x 1 ms), so the
 * application's plausibility checks accept them and the law really runs.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "frac_app.h"
#include "frac_calibration.h"
#include "frac_can.h"
#include "frac_cmac.h"
#include "frac_e2e.h"
#include "frac_ecu_xcp.h"
#include "frac_test_ecu_xcp.h"

static ecu g_a; /* with XCP */
static ecu g_b; /* without XCP: the reference */

/* One XCP request; returns the response frame (NULL if none) out of the log. */
static const frac_can_frame *xcp(ecu *e, const uint8_t *req, uint8_t len)
{
    frac_can_frame f;
    uint32_t i;
    memset(&f, 0, sizeof f);
    f.id = FRAC_CAN_XCP_REQUEST_FRAME_ID;
    f.flags = (uint8_t)(FRAC_CAN_FLAG_FD | FRAC_CAN_FLAG_BRS);
    f.len = len;
    memcpy(f.data, req, len);
    e->log.n = 0u;
    ecu_frame(e, &f);
    for (i = 0u; i < e->log.n; ++i) {
        if (e->log.tx[i].id == FRAC_CAN_XCP_RESPONSE_FRAME_ID) {
            return &e->log.tx[i];
        }
    }
    return NULL;
}

static void expected_key(uint8_t resource, const uint8_t *seed, uint8_t *key)
{
    frac_cmac_key k;
    uint8_t msg[18];
    msg[0] = 0x4Bu;
    msg[1] = resource;
    memcpy(&msg[2], seed, 16u);
    frac_cmac_key_init(&k, k_key);
    frac_cmac(&k, msg, sizeof msg, key);
}

/* CONNECT + GET_SEED/UNLOCK of CAL/PAG (and DAQ); the key is right unless `wrong`. Returns UNLOCK's PID. */
static uint8_t connect_unlock(ecu *e, bool wrong)
{
    static const uint8_t connect[2] = { 0xFF, 0x00 };
    const uint8_t get_seed[3] = { 0xF8, 0x00, FRAC_XCP_RES_CALPAG };
    uint8_t unlock[18] = { 0xF7, 16u };
    const frac_can_frame *r = xcp(e, connect, 2u);
    assert_non_null(r);
    assert_int_equal(r->data[0], 0xFF);
    r = xcp(e, get_seed, 3u);
    assert_non_null(r);
    assert_int_equal(r->data[0], 0xFF);
    assert_int_equal(r->data[1], 16u);
    expected_key(FRAC_XCP_RES_CALPAG, &r->data[2], &unlock[2]);
    if (wrong) {
        unlock[5] ^= 0x01u;
    }
    r = xcp(e, unlock, 18u);
    assert_non_null(r);
    return r->data[0];
}

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

/* SHORT_DOWNLOAD of one int32 at an XCP address; returns PID << 8 | ERR code: 0xFF00 for the positive
 * response, which is the PID alone (len 1), 0xFEcc for an ERR (len 2). Only the response's own bytes are
 * read: bytes past a frame's len are don't-care (frac_port.h) and here are the slave's uninitialised
 * stack, so reading data[1] of a positive response made the result depend on the optimisation level. */
static uint16_t write_i32(ecu *e, uint32_t address, int32_t value)
{
    uint8_t req[12] = { 0xED, 4u, 0u, 0u };
    const frac_can_frame *r;
    put_u32(&req[4], address);
    put_u32(&req[8], (uint32_t)value);
    r = xcp(e, req, 12u);
    assert_non_null(r);
    if (r->data[0] == 0xFFu) {
        assert_int_equal(r->len, 1u);
        return 0xFF00u;
    }
    assert_int_equal(r->data[0], 0xFEu);
    assert_int_equal(r->len, 2u);
    return (uint16_t)(0xFE00u | r->data[1]);
}

#define FORCE_LIMIT_ADDRESS (FRAC_XCP_MAP_CAL_ADDRESS + (uint32_t)offsetof(frac_params, force_limit))

static void drive_set(ecu *e, int16_t d, int16_t r)
{
    uint32_t c;
    e->log.n = 0u;
    for (c = 0u; c < 4u; ++c) {
        ecu_sensor(e, c, d, r, (int16_t)(r / 2));
    }
    ecu_tick(e);
}

static void test_write_between_frames_of_a_set_applies_whole_at_that_step(void **state)
{
    const frac_can_frame *act;
    int16_t before[4];
    int16_t d = 5000;
    const int16_t r = 15000; /* 1.5 m/s: forces near the limit */
    uint32_t c, k;
    (void)state;
    ecu_init(&g_a, true);
    assert_int_equal(connect_unlock(&g_a, false), 0xFF);
    for (k = 0u; k < 50u; ++k) {
        drive_set(&g_a, d, r);
        d = next_deflection(d, r, r);
    }
    act = last_actuator(&g_a);
    assert_non_null(act);
    assert_true(act_force(act, 0u) > 100 || act_force(act, 0u) < -100);
    for (c = 0u; c < 4u; ++c) {
        before[c] = act_force(act, c);
    }
    /* half a set, then the write, then the rest: the step of this set runs on F_max = 50 N */
    g_a.log.n = 0u;
    ecu_sensor(&g_a, 0u, d, r, (int16_t)(r / 2));
    ecu_sensor(&g_a, 1u, d, r, (int16_t)(r / 2));
    assert_null(last_actuator(&g_a));
    assert_int_equal(write_i32(&g_a, FORCE_LIMIT_ADDRESS, 50 * 65536), 0xFF00u);
    g_a.log.n = 0u;
    ecu_sensor(&g_a, 2u, d, r, (int16_t)(r / 2));
    ecu_sensor(&g_a, 3u, d, r, (int16_t)(r / 2));
    assert_null(last_actuator(&g_a)); /* frames never step: the tick does */
    ecu_tick(&g_a);
    d = next_deflection(d, r, r);
    act = last_actuator(&g_a);
    assert_non_null(act);
    for (c = 0u; c < 4u; ++c) {
        const int16_t law = frac_force_to_raw(g_a.app.law.corner[c].force);
        const int32_t moved = (int32_t)act_force(act, c) - (int32_t)before[c];
        assert_true(law >= -50 && law <= 50); /* the whole set's step on the new page */
        assert_true(moved >= -FRAC_OUTPUT_SLEW_N && moved <= FRAC_OUTPUT_SLEW_N); /* the output stage's slew */
    }
    for (k = 0u; k < 5u; ++k) { /* within 4000 N / FRAC_OUTPUT_SLEW_N steps at the new limit */
        drive_set(&g_a, d, r);
        d = next_deflection(d, r, r);
    }
    act = last_actuator(&g_a);
    assert_non_null(act);
    for (c = 0u; c < 4u; ++c) {
        assert_true(act_force(act, c) >= -50 && act_force(act, c) <= 50);
    }
    /* refused values change nothing: above 4000 N, not whole newtons, 0 N */
    assert_int_equal(write_i32(&g_a, FORCE_LIMIT_ADDRESS, 4001 * 65536), 0xFE22u);
    assert_int_equal(write_i32(&g_a, FORCE_LIMIT_ADDRESS, 65536 + 1), 0xFE22u);
    assert_int_equal(write_i32(&g_a, FORCE_LIMIT_ADDRESS, 0), 0xFE22u);
    assert_int_equal(g_a.ex.cal.force_limit, 50 * 65536);
    assert_int_equal(frac_ecu_xcp_counters_get(&g_a.ex)->writes_out_of_limits, 3u);
    /* the reference page: the law back on flash values at once */
    {
        static const uint8_t to_ref[4] = { 0xEB, 0x01, 0x00, 0x01 };
        const frac_can_frame *res = xcp(&g_a, to_ref, 4u);
        assert_non_null(res);
        assert_int_equal(res->data[0], 0xFF);
        assert_ptr_equal(g_a.app.law.params, &frac_default_params);
    }
}

static void test_wrong_key_closes_and_locks_out(void **state)
{
    static const uint8_t get_status[1] = { 0xFD };
    (void)state;
    ecu_init(&g_a, true);
    assert_int_equal(connect_unlock(&g_a, true), 0xFE);
    assert_null(xcp(&g_a, get_status, 1u)); /* session closed: a disconnected slave answers nothing */
    {
        static const uint8_t connect[2] = { 0xFF, 0x00 };
        static const uint8_t get_seed[3] = { 0xF8, 0x00, FRAC_XCP_RES_CALPAG };
        const frac_can_frame *r;
        assert_non_null(xcp(&g_a, connect, 2u));
        g_a.now += FRAC_ECU_XCP_LOCKOUT_US - 1u;
        r = xcp(&g_a, get_seed, 3u);
        assert_non_null(r);
        assert_int_equal(r->data[0], 0xFEu);
        assert_int_equal(r->len, 2u);
        assert_int_equal(r->data[1], FRAC_XCP_ERR_RESOURCE_TEMPORARY_NOT_ACCESSIBLE);
        g_a.now += 1u;
    }
    assert_int_equal(connect_unlock(&g_a, false), 0xFF);
    assert_int_equal(frac_ecu_xcp_counters_get(&g_a.ex)->seeds_refused, 1u);
}

static uint32_t lcg(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

static const uint8_t k_commands[] = { 0xFF, 0xFE, 0xFD, 0xFC, 0xFB, 0xFA, 0xF9, 0xF8, 0xF7, 0xF6, 0xF5, 0xF4,
                                      0xF3, 0xF0, 0xED, 0xEB, 0xEA, 0xE9, 0xE4, 0xE3, 0xE2, 0xE1, 0xE0, 0xDF,
                                      0xDE, 0xDD, 0xDC, 0xDA, 0xD9, 0xD7, 0xD6, 0xD5, 0xD4, 0xD3, 0x00, 0x42 };

/* A random packet: a real command code, random parameters; addresses mostly into the map. */
static uint8_t random_packet(uint32_t *s, uint8_t *p)
{
    static const uint32_t bases[4] = { FRAC_XCP_MAP_CAL_ADDRESS, FRAC_XCP_MAP_FAM_LAMBDA_ADDRESS,
                                       FRAC_XCP_MAP_FAM_KD_ADDRESS, FRAC_XCP_MAP_MEAS_ADDRESS };
    const uint8_t len = (uint8_t)(1u + lcg(s) % 64u);
    uint8_t i;
    for (i = 0u; i < len; ++i) {
        p[i] = (uint8_t)lcg(s);
    }
    p[0] = k_commands[lcg(s) % sizeof k_commands];
    if ((p[0] == 0xF6 || p[0] == 0xF4 || p[0] == 0xED) && len >= 8u && (lcg(s) & 3u) != 0u) {
        put_u32(&p[4], bases[lcg(s) % 4u] + (lcg(s) % 280u) * 4u); /* mostly on element boundaries */
        p[3] = 0u;
    }
    if ((p[0] == 0xED || p[0] == 0xF0) && (lcg(s) & 1u) != 0u) {
        const uint32_t data = (p[0] == 0xED) ? 8u : 2u;
        p[1] = (uint8_t)(4u * (1u + lcg(s) % 4u)); /* one to four int32, often plausible values */
        for (i = 0u; i < p[1] / 4u; ++i) {
            put_u32(&p[data + 4u * i], (lcg(s) & 1u) ? (lcg(s) % (1u << 26)) : (uint32_t)lcg(s) << 8);
        }
        return (len < data + p[1]) ? (uint8_t)(data + p[1]) : len;
    }
    return len;
}

static void fuzz_run(bool unlock_first)
{
    uint32_t seed = unlock_first ? 0x1234u : 0x9876u;
    uint32_t k, j, c;
    uint8_t pkt[64];
    int16_t d = 0;
    int16_t r = 0;
    ecu_init(&g_a, true);
    ecu_init(&g_b, false);
    if (unlock_first) {
        assert_int_equal(connect_unlock(&g_a, false), 0xFF);
    }
    for (k = 0u; k < 2000u; ++k) {
        /* a random but plausible trajectory: rate steps <= 0.25 m/s per ms, deflection within +-0.15 m */
        const int16_t r_prev = r;
        int32_t r_next = (int32_t)r + (int32_t)(lcg(&seed) % 5001u) - 2500;
        if ((d > 26000 && r_next > 0) || (d < -26000 && r_next < 0)) {
            r_next = r - ((r > 0) ? 2500 : -2500); /* turn back before the range end */
        }
        r = (int16_t)((r_next > 20000) ? 20000 : ((r_next < -20000) ? -20000 : r_next));
        d = next_deflection(d, r_prev, r);
        for (j = 0u; j < 10u; ++j) { /* 10 packets per control step: 20000 in all */
            const uint8_t n = random_packet(&seed, pkt);
            if (pkt[0] == 0xF7) {
                pkt[0] = 0xFD; /* no random UNLOCK: the locked run stays locked, the other not locked out */
            }
            if (unlock_first && (!frac_xcp_connected(&g_a.ex.xcp) || (frac_xcp_locked(&g_a.ex.xcp) & FRAC_XCP_RES_CALPAG) != 0u)) {
                (void)connect_unlock(&g_a, false); /* after a random DISCONNECT/CONNECT */
            }
            (void)xcp(&g_a, pkt, n);
            assert_int_equal(frac_params_check(g_a.app.law.params), FRAC_STATUS_OK);
        }
        g_a.log.n = 0u;
        g_b.log.n = 0u;
        for (c = 0u; c < 4u; ++c) {
            ecu_sensor(&g_a, c, d, r, (int16_t)(r / 3));
            ecu_sensor(&g_b, c, d, r, (int16_t)(r / 3));
        }
        ecu_tick(&g_a);
        ecu_tick(&g_b);
        {
            const frac_can_frame *fa = last_actuator(&g_a);
            const frac_can_frame *fb = last_actuator(&g_b);
            assert_non_null(fa);
            assert_non_null(fb);
            for (c = 0u; c < 4u; ++c) {
                assert_true(act_force(fa, c) >= -4000 && act_force(fa, c) <= 4000);
            }
            if (!unlock_first) {
                assert_memory_equal(fa->data, fb->data, 8u); /* locked: XCP cannot touch control */
            }
        }
    }
    /* the trajectory was plausible: the reference ECU ended with every corner controlled (the law ran) */
    for (c = 0u; c < 4u; ++c) {
        assert_int_equal(frac_app_corner_status(&g_b.app, c), FRAC_APP_CORNER_OK);
    }
    /* the working page is inside every A2L limit */
    for (k = 0u; k < FRAC_XCP_CHAR_COUNT; ++k) {
        const frac_xcp_char *ch = &frac_xcp_chars[k];
        const uint8_t *base = g_a.ex.regions[ch->region].data + ch->offset;
        if ((ch->flags & FRAC_XCP_CHAR_WRITABLE) == 0u) {
            assert_memory_equal(base, g_a.ex.regions[ch->region].reference + ch->offset, (size_t)ch->count * ch->size);
            continue;
        }
        for (j = 0u; j < ch->count; ++j) {
            int64_t v;
            if (ch->size == 8u) {
                memcpy(&v, base + 8u * j, 8u);
            } else {
                int32_t w;
                memcpy(&w, base + 4u * j, 4u);
                v = w;
            }
            assert_true(v >= ch->min && v <= ch->max);
        }
    }
}

static void test_fuzz_locked_changes_no_output_bit(void **state)
{
    (void)state;
    fuzz_run(false);
    assert_true(frac_xcp_get_counters(&g_a.ex.xcp)->packets > 10000u);
    assert_int_equal(frac_xcp_get_counters(&g_a.ex.xcp)->writes_committed, 0u);
}

static void test_fuzz_unlocked_keeps_forces_and_page_in_limits(void **state)
{
    (void)state;
    fuzz_run(true);
    /* the fuzzer really wrote (and was refused): the test can fail */
    assert_true(frac_ecu_xcp_counters_get(&g_a.ex)->writes_out_of_limits > 0u);
    assert_true(frac_xcp_get_counters(&g_a.ex.xcp)->writes_committed > 0u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_write_between_frames_of_a_set_applies_whole_at_that_step),
        cmocka_unit_test(test_wrong_key_closes_and_locks_out),
        cmocka_unit_test(test_fuzz_locked_changes_no_output_bit),
        cmocka_unit_test(test_fuzz_unlocked_keeps_forces_and_page_in_limits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
