/**
 * @file test_guard.c
 * @brief cmocka tests of the run-time integrity checks (frac_guard.h): a sealed, freshly initialised
 *        controller passes; each corruption the guard claims to catch is reported with its own bit,
 *        and the check reads nothing through a foreign params pointer.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "frac_calibration.h"
#include "frac_guard.h"
#include "frac_law.h"

typedef struct rig {
    frac_params params; /* a RAM copy of the calibration, as an ECU that loads it from NVM */
    frac_controller ctrl;
    frac_guard guard;
} rig;

static void rig_init(rig *r)
{
    memcpy(&r->params, &frac_default_params, sizeof r->params);
    assert_int_equal(frac_controller_init(&r->ctrl, &r->params), FRAC_STATUS_OK);
    assert_int_equal(frac_controller_set_mode(&r->ctrl, FRAC_MODE_FUZZY), FRAC_STATUS_OK);
    frac_guard_seal(&r->guard, &r->params);
}

static void test_crc32_check_value(void **state)
{
    (void)state;
    /* the CRC-32/ISO-HDLC check value of "123456789" */
    assert_int_equal(frac_guard_crc32((const uint8_t *)"123456789", 9u), 0xCBF43926u);
    assert_int_equal(frac_guard_crc32((const uint8_t *)"", 0u), 0u);
}

static void test_clean_context_passes(void **state)
{
    rig r;
    (void)state;
    rig_init(&r);
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), 0u);
    r.ctrl.mode = FRAC_MODE_PASSIVE; /* every valid mode passes */
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), 0u);
    r.ctrl.mode = FRAC_MODE_CONSTANT_GAINS;
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), 0u);
}

static void test_each_corruption_has_its_bit(void **state)
{
    rig r;
    frac_params other;
    (void)state;

    rig_init(&r);
    memcpy(&other, &r.params, sizeof other);
    r.ctrl.params = &other; /* an identical block elsewhere: still not the sealed one */
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), FRAC_GUARD_PARAMS_POINTER);
    r.ctrl.params = NULL;
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), FRAC_GUARD_PARAMS_POINTER);

    rig_init(&r);
    r.params.version ^= 1u; /* also changes the CRC */
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), FRAC_GUARD_PARAMS_VERSION | FRAC_GUARD_PARAMS_CRC);

    rig_init(&r);
    r.params.k0[2] ^= 1 << 7; /* one bit of one gain */
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), FRAC_GUARD_PARAMS_CRC);

    rig_init(&r);
    r.ctrl.mode = 3u;
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), FRAC_GUARD_MODE);

    rig_init(&r);
    r.ctrl.corner[1].rho_hat = -1;
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), FRAC_GUARD_STATE_RANGE);
    rig_init(&r);
    r.ctrl.corner[3].rho_hat = r.params.rho_hat_max + 1;
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), FRAC_GUARD_STATE_RANGE);
    rig_init(&r);
    r.ctrl.corner[0].s_int = r.params.s_max + 1;
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), FRAC_GUARD_STATE_RANGE);
    rig_init(&r);
    r.ctrl.corner[2].s_int = -1;
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), FRAC_GUARD_STATE_RANGE);
    rig_init(&r);
    r.ctrl.corner[2].index = 3u;
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), FRAC_GUARD_STATE_RANGE);

    /* the bounds themselves are in range */
    rig_init(&r);
    r.ctrl.corner[0].rho_hat = r.params.rho_hat_max;
    r.ctrl.corner[0].s_int = r.params.s_max;
    r.ctrl.corner[1].rho_hat = 0;
    r.ctrl.corner[1].s_int = 0;
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), 0u);
}

static void test_unsealed_null_params(void **state)
{
    rig r;
    (void)state;
    rig_init(&r);
    frac_guard_seal(&r.guard, NULL);
    assert_int_equal(r.guard.params_crc, 0u);
    assert_int_equal(frac_guard_check(&r.guard, &r.ctrl), FRAC_GUARD_PARAMS_POINTER);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc32_check_value),
        cmocka_unit_test(test_clean_context_passes),
        cmocka_unit_test(test_each_corruption_has_its_bit),
        cmocka_unit_test(test_unsealed_null_params),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
