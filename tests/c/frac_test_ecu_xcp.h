/**
 * @file frac_test_ecu_xcp.h
 * @brief Test rig of the ECU with its XCP binding (tests/c/test_ecu_xcp.c, test_ecu_xcp_nvm.c): the
 *        application and the binding on a logging port, the port's receive path and tick, plausible
 *        sensor frames, the ActuatorCmd forces. Include once per test program (static definitions).
 */
#ifndef FRAC_TEST_ECU_XCP_H
#define FRAC_TEST_ECU_XCP_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "frac_app.h"
#include "frac_calibration.h"
#include "frac_can.h"
#include "frac_e2e.h"
#include "frac_ecu_xcp.h"

#define MAX_TX 64u

typedef struct {
    frac_can_frame tx[MAX_TX];
    uint32_t n;
} port_log;

typedef struct {
    frac_app app;
    frac_ecu_xcp ex;
    port_log log;
    uint8_t counter[4];
    uint32_t now;
} ecu;

static const uint8_t k_key[16] = { 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15 };
static const uint8_t k_nonce[16] = { 0xA5 };

static inline int log_send(void *ctx, const frac_can_frame *f)
{
    port_log *l = (port_log *)ctx;
    if (l->n < MAX_TX) {
        l->tx[l->n++] = *f;
    }
    return 0;
}

static inline void ecu_init(ecu *e, bool with_xcp)
{
    frac_port port;
    memset(e, 0, sizeof *e);
    port.ctx = &e->log;
    port.send = log_send;
    assert_true(frac_app_init(&e->app, &frac_default_params, &port, NULL)); /* no key: TesterCmd is not used */
    if (with_xcp) {
        assert_true(frac_ecu_xcp_init(&e->ex, &e->app, &frac_default_params, &port, k_key, k_nonce));
    }
    e->now = 1000000u;
}

static inline void put_i16(uint8_t *p, int16_t v)
{
    p[0] = (uint8_t)((uint16_t)v & 0xFFu);
    p[1] = (uint8_t)((uint16_t)v >> 8);
}

static const uint32_t k_sensor_id[4] = { FRAC_CAN_SENSOR_FL_FRAME_ID, FRAC_CAN_SENSOR_FR_FRAME_ID,
                                         FRAC_CAN_SENSOR_RL_FRAME_ID, FRAC_CAN_SENSOR_RR_FRAME_ID };

/* The port's receive path: XCP first (never the application's rx checks), then the application. */
static inline void ecu_frame(ecu *e, const frac_can_frame *f)
{
    if (e->ex.ready && frac_ecu_xcp_on_frame(&e->ex, f, e->now)) {
        return;
    }
    frac_app_on_frame(&e->app, f, e->now);
}

/* One period later: the application's own tick runs the control step, then the DAQ event of the step. */
static inline void ecu_tick(ecu *e)
{
    e->now += 1000u;
    assert_true(frac_app_tick(&e->app, e->now));
    if (e->ex.ready) {
        frac_ecu_xcp_step_done(&e->ex, e->now);
    }
}

/* deflection LSB 5 um, rate LSB 0.1 mm/s: one period at rate r moves the deflection by r / 50 */
static inline int16_t next_deflection(int16_t d, int16_t r_prev, int16_t r)
{
    return (int16_t)(d + ((int32_t)r_prev + (int32_t)r) / 100);
}

static inline void ecu_sensor(ecu *e, uint32_t corner, int16_t d, int16_t r, int16_t v)
{
    frac_can_frame f;
    memset(&f, 0, sizeof f);
    f.id = k_sensor_id[corner];
    f.flags = (uint8_t)(FRAC_CAN_FLAG_FD | FRAC_CAN_FLAG_BRS);
    f.len = 8u;
    f.data[1] = (uint8_t)(e->counter[corner] & 0x0Fu);
    put_i16(&f.data[2], d);
    put_i16(&f.data[4], r);
    put_i16(&f.data[6], v);
    (void)frac_e2e_seal((uint16_t)f.id, f.data, 8u);
    e->counter[corner] = frac_e2e_counter_next(e->counter[corner]);
    ecu_frame(e, &f);
}

static inline int16_t act_force(const frac_can_frame *f, uint32_t corner)
{
    uint64_t v = 0u;
    int i;
    uint32_t u;
    for (i = 7; i >= 0; --i) {
        v = (v << 8) | f->data[i];
    }
    u = (uint32_t)((v >> (12u + 13u * corner)) & 0x1FFFu);
    return (int16_t)((u & 0x1000u) ? (int32_t)u - 0x2000 : (int32_t)u);
}

static inline const frac_can_frame *last_actuator(const ecu *e)
{
    uint32_t i;
    for (i = e->log.n; i-- > 0u;) {
        if (e->log.tx[i].id == FRAC_CAN_ACTUATOR_CMD_FRAME_ID) {
            return &e->log.tx[i];
        }
    }
    return NULL;
}

#endif /* FRAC_TEST_ECU_XCP_H */
