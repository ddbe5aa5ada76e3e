#define _POSIX_C_SOURCE 200809L
/**
 * @file test_ecu_xcp_nvm.c
 * @brief The stored calibration page (frac_ecu_xcp_nvm_image / frac_ecu_xcp_nvm_load, docs/xcp.md 11.8).
 *
 * - an image of a changed working page loads into a freshly booted ECU: its working page is then
 *   byte for byte the stored one, the law runs on it, and the next steps obey the stored F_max;
 * - every kind of bad image (size, magic, format, params version, CRC, a read-only constant of another
 *   calibration, a writable element outside its A2L limits or off its quantum, rho_hat_max below
 *   rho_hat(0)) is refused with its own verdict, counted, and leaves the working page = the reference,
 *   so the ECU's ActuatorCmd frames stay bit-identical to an ECU that never saw an image;
 * - the linux port's file store (firmware/ports/linux/frac_cal_store.c): a missing file is "none", a
 *   written file loads back, a truncated or corrupted one is refused, the write leaves no temporary file.
 */
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "frac_cal_store.h"
#include "frac_guard.h"
#include "frac_test_ecu_xcp.h"

static ecu g_a;
static ecu g_b;
static uint8_t g_image[FRAC_ECU_XCP_NVM_BYTES];

/* region offsets (frac_xcp_chars): force_limit = F_max, constant_kd, rho_hat_max, beta (read-only) */
#define OFF_FORCE_LIMIT (FRAC_ECU_XCP_NVM_HEADER_BYTES + (uint32_t)offsetof(frac_params, force_limit) - FRAC_XCP_MAP_CAL_FIRST)
#define OFF_RHO_HAT_MAX (FRAC_ECU_XCP_NVM_HEADER_BYTES + (uint32_t)offsetof(frac_params, rho_hat_max) - FRAC_XCP_MAP_CAL_FIRST)
#define OFF_BETA (FRAC_ECU_XCP_NVM_HEADER_BYTES + (uint32_t)offsetof(frac_params, beta) - FRAC_XCP_MAP_CAL_FIRST)
#define OFF_RESERVED (FRAC_ECU_XCP_NVM_HEADER_BYTES + (uint32_t)offsetof(frac_params, reserved) - FRAC_XCP_MAP_CAL_FIRST)
#define OFF_FAM_KD (FRAC_ECU_XCP_NVM_HEADER_BYTES + FRAC_XCP_MAP_CAL_END - FRAC_XCP_MAP_CAL_FIRST + 4u * FRAC_FAM_POINTS)
#define PAYLOAD_END (FRAC_ECU_XCP_NVM_HEADER_BYTES + FRAC_ECU_XCP_NVM_PAYLOAD_BYTES)

static void put_i32(uint8_t *p, int32_t v)
{
    const uint32_t u = (uint32_t)v;
    p[0] = (uint8_t)u;
    p[1] = (uint8_t)(u >> 8);
    p[2] = (uint8_t)(u >> 16);
    p[3] = (uint8_t)(u >> 24);
}

static void reseal(uint8_t *image)
{
    put_i32(&image[PAYLOAD_END], (int32_t)frac_guard_crc32(image, PAYLOAD_END));
}

/* One 1 ms step of a plausible trajectory at 1.5 m/s (forces near the limit): four sensor frames, then the
 * application's tick and the DAQ event. Step k of every ECU gets the same frames. */
static void step(ecu *e, uint32_t k)
{
    const int16_t r = 15000;
    const int16_t d = (int16_t)(5000 + (int32_t)k * 300); /* next_deflection at a constant rate */
    uint32_t c;
    e->log.n = 0u;
    for (c = 0u; c < 4u; ++c) {
        ecu_sensor(e, c, d, r, (int16_t)(r / 2));
    }
    ecu_tick(e);
}

static int16_t actuator_force(const ecu *e, uint32_t corner)
{
    const frac_can_frame *act = last_actuator(e);
    assert_non_null(act);
    return act_force(act, corner);
}

static bool working_is_reference(const frac_ecu_xcp *ex)
{
    return memcmp((const uint8_t *)&ex->cal + FRAC_XCP_MAP_CAL_FIRST,
                  (const uint8_t *)&frac_default_params + FRAC_XCP_MAP_CAL_FIRST,
                  FRAC_XCP_MAP_CAL_END - FRAC_XCP_MAP_CAL_FIRST) == 0 &&
           memcmp(ex->fam_lambda, frac_default_params.fam_lambda, sizeof ex->fam_lambda) == 0 &&
           memcmp(ex->fam_kd, frac_default_params.fam_kd, sizeof ex->fam_kd) == 0;
}

/* An image of the reference page with F_max = 50 N. */
static void make_image_fmax_50(void)
{
    ecu_init(&g_a, true);
    g_a.ex.cal.force_limit = 50 * 65536;
    assert_int_equal(frac_ecu_xcp_nvm_image(&g_a.ex, g_image, sizeof g_image), FRAC_ECU_XCP_NVM_BYTES);
}

static void test_image_round_trip_takes_effect(void **state)
{
    uint32_t k;
    uint8_t again[FRAC_ECU_XCP_NVM_BYTES];
    (void)state;
    assert_int_equal(FRAC_ECU_XCP_NVM_BYTES, 2232u); /* documented in docs/xcp.md 11.8 */
    assert_int_equal(frac_ecu_xcp_nvm_image(&g_a.ex, g_image, FRAC_ECU_XCP_NVM_BYTES - 1u), 0u);
    make_image_fmax_50();
    ecu_init(&g_b, true); /* the next power-on */
    assert_int_equal(frac_ecu_xcp_nvm_load(&g_b.ex, g_image, sizeof g_image), FRAC_ECU_XCP_NVM_OK);
    assert_int_equal(frac_ecu_xcp_counters_get(&g_b.ex)->nvm_loaded, 1u);
    assert_int_equal(g_b.ex.cal.force_limit, 50 * 65536);
    assert_ptr_equal(g_b.app.law.params, &g_b.ex.cal);
    /* the image of the loaded page is the stored image: nothing lost, nothing added */
    assert_int_equal(frac_ecu_xcp_nvm_image(&g_b.ex, again, sizeof again), sizeof again);
    assert_memory_equal(again, g_image, sizeof again);
    ecu_init(&g_a, true); /* the same power-on without the image: far above 50 N on this road */
    for (k = 0u; k < 60u; ++k) {
        uint32_t c;
        step(&g_b, k);
        step(&g_a, k);
        for (c = 0u; c < 4u; ++c) {
            const int16_t f = actuator_force(&g_b, c);
            assert_true(f >= -50 && f <= 50); /* from 0 at power-on, within the stored F_max at every step */
        }
    }
    assert_true(actuator_force(&g_a, 0u) > 200 || actuator_force(&g_a, 0u) < -200);
    assert_true(actuator_force(&g_b, 0u) == 50 || actuator_force(&g_b, 0u) == -50); /* saturated, not idle */
}

/* Spoil a valid image in one way; reseal: recompute the CRC so the later checks are reached. */
static uint32_t spoil(uint32_t which, uint8_t *image)
{
    switch (which) {
    case 0u: return FRAC_ECU_XCP_NVM_BYTES - 1u;                       /* truncated */
    case 1u: image[0] ^= 0x01u; return FRAC_ECU_XCP_NVM_BYTES;          /* magic */
    case 2u: image[4] = 2u; return FRAC_ECU_XCP_NVM_BYTES;              /* format 2 */
    case 3u: image[8] ^= 0x01u; return FRAC_ECU_XCP_NVM_BYTES;          /* params version */
    case 4u: image[12] ^= 0x01u; reseal(image); return FRAC_ECU_XCP_NVM_BYTES; /* payload length */
    case 5u: image[OFF_FAM_KD + 40u] ^= 0x10u; return FRAC_ECU_XCP_NVM_BYTES;  /* one bit flipped */
    case 6u: image[OFF_BETA] ^= 0x01u; reseal(image); return FRAC_ECU_XCP_NVM_BYTES; /* other calibration */
    case 7u: image[OFF_RESERVED] = 1u; reseal(image); return FRAC_ECU_XCP_NVM_BYTES;  /* padding */
    case 8u: put_i32(&image[OFF_FORCE_LIMIT], 4001 * 65536); reseal(image); return FRAC_ECU_XCP_NVM_BYTES;
    case 9u: put_i32(&image[OFF_FORCE_LIMIT], 50 * 65536 + 1); reseal(image); return FRAC_ECU_XCP_NVM_BYTES;
    case 10u: put_i32(&image[OFF_FAM_KD + 4u * 128u], -1); reseal(image); return FRAC_ECU_XCP_NVM_BYTES;
    default: put_i32(&image[OFF_RHO_HAT_MAX], frac_default_params.rho_hat_initial - 1); reseal(image);
        return FRAC_ECU_XCP_NVM_BYTES; /* rho_hat_max < rho_hat(0) */
    }
}

static void test_every_bad_image_is_refused_and_changes_nothing(void **state)
{
    static const frac_ecu_xcp_nvm_result k_expected[] = {
        FRAC_ECU_XCP_NVM_SIZE, FRAC_ECU_XCP_NVM_MAGIC, FRAC_ECU_XCP_NVM_FORMAT, FRAC_ECU_XCP_NVM_PARAMS_VERSION,
        FRAC_ECU_XCP_NVM_SIZE, FRAC_ECU_XCP_NVM_CRC, FRAC_ECU_XCP_NVM_READ_ONLY, FRAC_ECU_XCP_NVM_READ_ONLY,
        FRAC_ECU_XCP_NVM_LIMITS, FRAC_ECU_XCP_NVM_LIMITS, FRAC_ECU_XCP_NVM_LIMITS, FRAC_ECU_XCP_NVM_LIMITS,
    };
    uint32_t which;
    (void)state;
    for (which = 0u; which < sizeof k_expected / sizeof k_expected[0]; ++which) {
        uint8_t bad[FRAC_ECU_XCP_NVM_BYTES];
        uint32_t len;
        uint32_t k;
        make_image_fmax_50();
        memcpy(bad, g_image, sizeof bad);
        len = spoil(which, bad);
        ecu_init(&g_a, true);
        ecu_init(&g_b, false); /* never saw an image, has no XCP */
        print_message("case %u: %s\n", (unsigned)which, frac_ecu_xcp_nvm_describe(k_expected[which]));
        assert_int_equal(frac_ecu_xcp_nvm_load(&g_a.ex, bad, len), k_expected[which]);
        assert_int_equal(frac_ecu_xcp_counters_get(&g_a.ex)->nvm_refused, 1u);
        assert_int_equal(frac_ecu_xcp_counters_get(&g_a.ex)->nvm_loaded, 0u);
        assert_true(working_is_reference(&g_a.ex));
        for (k = 0u; k < 50u; ++k) {
            step(&g_a, k);
            step(&g_b, k);
            assert_int_equal(g_a.log.n, g_b.log.n);
            assert_memory_equal(g_a.log.tx, g_b.log.tx, g_a.log.n * sizeof g_a.log.tx[0]);
        }
    }
    assert_int_equal(frac_ecu_xcp_nvm_load(&g_a.ex, NULL, 0u), FRAC_ECU_XCP_NVM_SIZE);
    assert_string_equal(frac_ecu_xcp_nvm_describe(FRAC_ECU_XCP_NVM_CRC), "CRC-32 mismatch (corrupted)");
    assert_string_equal(frac_ecu_xcp_nvm_describe((frac_ecu_xcp_nvm_result)99), "unknown verdict");
    memset(&g_b.ex, 0, sizeof g_b.ex);
    assert_int_equal(frac_ecu_xcp_nvm_load(&g_b.ex, g_image, sizeof g_image), FRAC_ECU_XCP_NVM_NOT_READY);
}

/* ---- the linux port's file store --------------------------------------------------------------- */

static void temp_path(char *out, size_t n, const char *name)
{
    const char *dir = getenv("TMPDIR");
    (void)snprintf(out, n, "%s/frac-cal-store-%ld-%s", (dir != NULL && dir[0] != '\0') ? dir : "/tmp",
                   (long)getpid(), name);
    (void)remove(out);
}

static void test_file_store_round_trip_and_refusals(void **state)
{
    char path[512];
    char tmp[600];
    char msg[256];
    FILE *f;
    (void)state;
    temp_path(path, sizeof path, "cal.bin");

    ecu_init(&g_a, true);
    assert_int_equal(frac_cal_store_load(path, &g_a.ex, msg, sizeof msg), FRAC_CAL_STORE_NONE);
    assert_true(working_is_reference(&g_a.ex));
    assert_int_equal(frac_ecu_xcp_counters_get(&g_a.ex)->nvm_refused, 0u); /* no image is no refusal */

    g_a.ex.cal.force_limit = 1234 * 65536;
    assert_int_equal(frac_cal_store_write(path, &g_a.ex), 0);
    (void)snprintf(tmp, sizeof tmp, "%s.tmp", path);
    assert_int_equal(access(tmp, F_OK), -1); /* renamed over the file, nothing left behind */

    ecu_init(&g_b, true);
    assert_int_equal(frac_cal_store_load(path, &g_b.ex, msg, sizeof msg), FRAC_CAL_STORE_LOADED);
    assert_int_equal(g_b.ex.cal.force_limit, 1234 * 65536);
    assert_non_null(strstr(msg, "loaded"));

    /* a torn write (a power cut mid-write without the rename) would leave a short file: refused */
    f = fopen(path, "r+b");
    assert_non_null(f);
    assert_int_equal(ftruncate(fileno(f), 1000), 0);
    (void)fclose(f);
    ecu_init(&g_b, true);
    assert_int_equal(frac_cal_store_load(path, &g_b.ex, msg, sizeof msg), FRAC_CAL_STORE_REFUSED);
    assert_non_null(strstr(msg, "wrong size"));
    assert_true(working_is_reference(&g_b.ex));
    assert_int_equal(frac_ecu_xcp_counters_get(&g_b.ex)->nvm_refused, 1u);

    /* a longer file is refused too (not silently cut) */
    assert_int_equal(frac_cal_store_write(path, &g_a.ex), 0);
    f = fopen(path, "ab");
    assert_non_null(f);
    assert_int_equal(fputc(0, f), 0);
    (void)fclose(f);
    ecu_init(&g_b, true);
    assert_int_equal(frac_cal_store_load(path, &g_b.ex, msg, sizeof msg), FRAC_CAL_STORE_REFUSED);
    assert_true(working_is_reference(&g_b.ex));

    /* an unwritable place: the write fails and says so (-1), the working page is untouched */
    assert_int_equal(frac_cal_store_write("/nonexistent-dir/cal.bin", &g_a.ex), -1);
    assert_int_equal(g_a.ex.cal.force_limit, 1234 * 65536);
    (void)remove(path);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_image_round_trip_takes_effect),
        cmocka_unit_test(test_every_bad_image_is_refused_and_changes_nothing),
        cmocka_unit_test(test_file_store_round_trip_and_refusals),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
