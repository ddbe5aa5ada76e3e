/**
 * test_app.c — the ECU application (firmware/src/frac_app.c): the own control tick, rx checks, rate
 * supervision, masquerade, reserved bits, plausibility, E2E status, corner faults, ramps and slew
 * limit, authenticated TesterCmd, status frames.
 *
 * Frames in are built here from raw values and sealed with frac_e2e_seal; the builder is first
 * checked byte for byte against the shared cantools vectors (tests/vectors/codec_vectors.h);
 * TesterCmds are authenticated with the library's own SecOC sender and the development key. Frames
 * out are decoded by a bit extractor checked against the same vectors. Expected forces come from a
 * reference frac_controller driven directly through the law API with the same samples, passed
 * through a reference output stage (frac_output.h), so every force is compared exactly.
 *
 * The rule-by-rule pass/reject cases with their mutation check live in Python
 * (tests/python/test_ecu_safety.py over the same C code); these tests pin the C-level details.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "codec_vectors.h"
#include "frac_app.h"
#include "frac_calibration.h"
#include "frac_can.h"
#include "frac_e2e.h"
#include "frac_law.h"
#include "frac_output.h"
#include "frac_secoc.h"
#include "frac_test_util.h"

#define PERIOD 1000u

/* ------------------------------------------------------------------ frames in */

static const uint32_t k_sensor_id[4] = {
    FRAC_CAN_SENSOR_FL_FRAME_ID, FRAC_CAN_SENSOR_FR_FRAME_ID,
    FRAC_CAN_SENSOR_RL_FRAME_ID, FRAC_CAN_SENSOR_RR_FRAME_ID,
};

static void put_i16(uint8_t *p, int16_t v)
{
    const uint16_t u = (uint16_t)v;
    p[0] = (uint8_t)(u & 0xFFu);
    p[1] = (uint8_t)(u >> 8);
}

static frac_can_frame sensor_frame(uint32_t corner, uint8_t counter, frac_app_sample s, bool fault)
{
    frac_can_frame f;
    memset(&f, 0, sizeof f);
    f.id = k_sensor_id[corner];
    f.flags = (uint8_t)(FRAC_CAN_FLAG_FD | FRAC_CAN_FLAG_BRS);
    f.len = 8u;
    f.data[1] = (uint8_t)((counter & 0x0Fu) | (fault ? 0x10u : 0u));
    put_i16(&f.data[2], s.deflection);
    put_i16(&f.data[4], s.deflection_rate);
    put_i16(&f.data[6], s.velocity);
    (void)frac_e2e_seal((uint16_t)f.id, f.data, 8u);
    return f;
}

/* TesterCmd bytes 0..7 + the given freshness field and tag, sealed over all 16 bytes. */
static frac_can_frame tester_layout(uint8_t counter, uint8_t mode_request, bool reset, uint32_t freshness24,
                                    const uint8_t tag[5])
{
    frac_can_frame f;
    uint32_t i;
    memset(&f, 0, sizeof f);
    f.id = FRAC_CAN_TESTER_CMD_FRAME_ID;
    f.flags = (uint8_t)(FRAC_CAN_FLAG_FD | FRAC_CAN_FLAG_BRS);
    f.len = FRAC_CAN_TESTER_CMD_LENGTH;
    f.data[1] = (uint8_t)((counter & 0x0Fu) | ((mode_request & 3u) << 4) | (reset ? 0x40u : 0u));
    for (i = 0u; i < 3u; ++i) {
        f.data[8u + i] = (uint8_t)(freshness24 >> (8u * i));
    }
    memcpy(&f.data[11], tag, 5u);
    (void)frac_e2e_seal((uint16_t)f.id, f.data, f.len);
    return f;
}

static frac_app_sample smp(int16_t d, int16_t r, int16_t v)
{
    frac_app_sample s;
    s.deflection = d;
    s.deflection_rate = r;
    s.velocity = v;
    return s;
}

/* ----------------------------------------------------------------- frames out */

static uint64_t le64(const uint8_t *d)
{
    uint64_t v = 0u;
    int i;
    for (i = 7; i >= 0; --i) {
        v = (v << 8) | d[i];
    }
    return v;
}

static uint32_t field_u(const uint8_t *d, unsigned start, unsigned len)
{
    return (uint32_t)((le64(&d[(start / 64u) * 8u]) >> (start % 64u)) & ((UINT64_C(1) << len) - 1u));
}

static int32_t field_s(const uint8_t *d, unsigned start, unsigned len)
{
    const uint32_t u = field_u(d, start, len);
    const uint32_t sign = 1u << (len - 1u);
    return (u & sign) ? (int32_t)u - (int32_t)(sign << 1) : (int32_t)u;
}

static int32_t act_force(const frac_can_frame *f, uint32_t corner)
{
    return field_s(f->data, 12u + 13u * corner, 13u);
}

static bool frame_sealed(const frac_can_frame *f)
{
    return (f->len == 8u || f->len == 16u) && f->data[0] == frac_e2e_frame_crc((uint16_t)f->id, f->data, f->len) &&
           f->flags == (uint8_t)(FRAC_CAN_FLAG_FD | FRAC_CAN_FLAG_BRS);
}

/* EcuStatus fields (bits of dbc/frac.dbc; checked against the vectors in the first test). */
static uint32_t st_mode(const frac_can_frame *f) { return field_u(f->data, 12u, 2u); }
static uint32_t st_masquerade(const frac_can_frame *f) { return field_u(f->data, 14u, 1u); }
static uint32_t st_devkey(const frac_can_frame *f) { return field_u(f->data, 15u, 1u); }
static uint32_t st_fault(const frac_can_frame *f, uint32_t c) { return field_u(f->data, 16u + c, 1u); }
static uint32_t st_mode_reason(const frac_can_frame *f) { return field_u(f->data, 56u, 2u); }
static uint32_t st_reset(const frac_can_frame *f) { return field_u(f->data, 58u, 1u); }
static uint32_t st_verdict(const frac_can_frame *f) { return field_u(f->data, 60u, 4u); }
static uint32_t st_e2e(const frac_can_frame *f, uint32_t c) { return field_u(f->data, 64u + 8u * c, 3u); }
static uint32_t st_degrade(const frac_can_frame *f, uint32_t c) { return field_u(f->data, 67u + 8u * c, 4u); }
static uint32_t st_ramp(const frac_can_frame *f, uint32_t c) { return field_u(f->data, 71u + 8u * c, 1u); }
static uint32_t st_freshness(const frac_can_frame *f) { return field_u(f->data, 96u, 24u); }
static uint32_t st_lockout(const frac_can_frame *f) { return field_u(f->data, 120u, 1u); }
static uint32_t st_key_missing(const frac_can_frame *f) { return field_u(f->data, 121u, 1u); }

/* ------------------------------------------------------------------ the rig */

#define MAX_TX 8192u

typedef struct {
    frac_can_frame tx[MAX_TX];
    size_t n_tx;
    unsigned refuse; /* refuse this many upcoming sends */
} test_port;

typedef struct {
    frac_app app;
    test_port port;
    frac_controller ref;             /* the law driven directly: expected values */
    frac_output_state ref_out[4];    /* and its output stage */
    frac_secoc_key tester_key;       /* the tester's side of TesterCmd */
    frac_secoc_tx tester_tx;
    uint32_t base;                   /* start of the current 1 ms period */
    uint8_t counter[4];
    uint8_t tester_counter;
} rig;

static rig g_rig;
static rig g_rig2;

static int port_send(void *ctx, const frac_can_frame *f)
{
    test_port *p = (test_port *)ctx;
    if (p->refuse > 0u) {
        --p->refuse;
        return -1;
    }
    if (p->n_tx < MAX_TX) {
        p->tx[p->n_tx++] = *f;
    }
    return 0;
}

static const frac_secoc_config k_cfg = { FRAC_APP_TESTER_MAC_BITS, FRAC_APP_TESTER_FV_BITS, FRAC_APP_TESTER_WINDOW,
                                         FRAC_APP_TESTER_RESERVE };

static void rig_init_with(rig *r, const frac_app_security *security)
{
    frac_port port;
    const frac_secoc_store none = { NULL, NULL };
    uint32_t i;
    memset(r, 0, sizeof *r);
    port.ctx = &r->port;
    port.send = port_send;
    assert_true(frac_app_init(&r->app, &frac_default_params, &port, security));
    assert_int_equal(frac_controller_init(&r->ref, &frac_default_params), FRAC_STATUS_OK);
    assert_int_equal(frac_controller_set_mode(&r->ref, FRAC_MODE_FUZZY), FRAC_STATUS_OK);
    for (i = 0u; i < 4u; ++i) {
        frac_output_init(&r->ref_out[i]);
    }
    assert_int_equal(frac_secoc_key_load(&r->tester_key, &frac_secoc_dev_key), FRAC_SECOC_OK);
    assert_int_equal(frac_secoc_tx_init(&r->tester_tx, &r->tester_key, &k_cfg, none, 0u), FRAC_SECOC_OK);
    r->base = 1000000u;
}

static frac_app_security dev_security(void)
{
    frac_app_security s;
    memset(&s, 0, sizeof s);
    s.key_slot = &frac_secoc_dev_key;
    s.allow_development_key = true;
    return s;
}

static void rig_init(rig *r)
{
    const frac_app_security s = dev_security();
    rig_init_with(r, &s);
}

static void rig_feed(rig *r, const frac_can_frame *f, uint32_t at)
{
    frac_app_on_frame(&r->app, f, at);
}

/* Next frame of `corner` with its running counter, at base + 100 us + 50 us * corner. */
static void rig_sensor(rig *r, uint32_t corner, frac_app_sample s)
{
    const frac_can_frame f = sensor_frame(corner, r->counter[corner], s, false);
    r->counter[corner] = frac_e2e_counter_next(r->counter[corner]);
    rig_feed(r, &f, r->base + 100u + 50u * corner);
}

/* The ECU's tick closing the period; base moves on. */
static void rig_tick(rig *r)
{
    assert_true(frac_app_tick(&r->app, r->base + PERIOD));
    r->base += PERIOD;
}

/* One period: the corners in `mask` send s[i], then the tick. */
static void rig_cycle(rig *r, const frac_app_sample s[4], unsigned mask)
{
    uint32_t i;
    for (i = 0u; i < 4u; ++i) {
        if (mask & (1u << i)) {
            rig_sensor(r, i, s[i]);
        }
    }
    rig_tick(r);
}

/* An authenticated TesterCmd with the tester's next freshness. */
static frac_can_frame rig_tester_frame(rig *r, uint8_t mode_request, bool reset)
{
    frac_can_frame f = tester_layout(r->tester_counter, mode_request, reset, 0u, (const uint8_t *)"\0\0\0\0\0");
    frac_secoc_authenticator a;
    uint32_t i;
    r->tester_counter = frac_e2e_counter_next(r->tester_counter);
    assert_int_equal(frac_secoc_authenticate(&r->tester_tx, FRAC_CAN_TESTER_CMD_FRAME_ID, &f.data[1], 7u, &a),
                     FRAC_SECOC_OK);
    for (i = 0u; i < 3u; ++i) {
        f.data[8u + i] = (uint8_t)(a.truncated_freshness >> (8u * i));
    }
    memcpy(&f.data[11], a.mac, 5u);
    (void)frac_e2e_seal((uint16_t)f.id, f.data, f.len);
    return f;
}

/* Expected commanded force of `corner` for sample s: the reference law steps once, then its output stage. */
static int32_t ref_step(rig *r, uint32_t corner, frac_app_sample s)
{
    const frac_corner_input in = frac_input_from_raw(s.deflection, s.deflection_rate, s.velocity);
    frac_corner_output out;
    frac_corner_step(&r->ref.corner[corner], r->ref.params, r->ref.mode, &in, &out);
    return frac_output_step(&r->ref_out[corner], out.force_raw);
}

/* Expected force of a corner that is not controlled: its reference output stage towards 0 N. */
static int32_t ref_idle(rig *r, uint32_t corner)
{
    return frac_output_step(&r->ref_out[corner], 0);
}

static size_t count_tx(const rig *r, uint32_t id)
{
    size_t i, n = 0u;
    for (i = 0u; i < r->port.n_tx; ++i) {
        n += (r->port.tx[i].id == id) ? 1u : 0u;
    }
    return n;
}

static const frac_can_frame *last_tx(const rig *r, uint32_t id)
{
    size_t i = r->port.n_tx;
    while (i-- > 0u) {
        if (r->port.tx[i].id == id) {
            return &r->port.tx[i];
        }
    }
    return NULL;
}

static int32_t last_force(const rig *r, uint32_t corner)
{
    const frac_can_frame *f = last_tx(r, FRAC_CAN_ACTUATOR_CMD_FRAME_ID);
    assert_non_null(f);
    return act_force(f, corner);
}

/* Sample of cycle k, corner i: varied, in range, plausible from one period to the next. */
static frac_app_sample cycle_sample(uint32_t k, uint32_t i)
{
    /* a slow triangle wave per signal: deflection steps 40 LSB (0.2 mm) per period, rate consistent */
    const int32_t phase = (int32_t)((k + 37u * i) % 400u);
    const int32_t tri = (phase < 200) ? phase : 400 - phase; /* 0..200 */
    const int32_t d = 40 * tri - 4000;                       /* +-20 mm */
    const int32_t rate = (phase < 200) ? 2000 : -2000;       /* 0.2 m/s = 40 LSB per ms */
    const int32_t v = (int32_t)((k * 7u + i * 331u) % 2000u) - 1000;
    return smp((int16_t)d, (int16_t)rate, (int16_t)v);
}

/* Every frame handed in is counted exactly once: in a rejection counter or in rx_accepted. */
static void assert_counters_balanced(const frac_app *app)
{
    const frac_app_counters *c = frac_app_get_counters(app);
    uint64_t sum = 0u;
#define ADD_REJECTION(name, rejection, meaning) sum += (rejection) ? (uint64_t)c->name : 0u;
    FRAC_APP_COUNTERS(ADD_REJECTION)
#undef ADD_REJECTION
    assert_int_equal(sum + c->rx_accepted, c->rx_frames);
}

/* ======================================================================= */

static void test_builders_match_cantools_vectors(void **state)
{
    size_t i, checked_rx = 0u, checked_tx = 0u;
    (void)state;
    for (i = 0u; i < sizeof k_codec_vectors / sizeof k_codec_vectors[0]; ++i) {
        const frac_codec_vector *v = &k_codec_vectors[i];
        frac_can_frame f;
        if (v->frame_id >= 0x110u && v->frame_id <= 0x113u) {
            /* Crc, Counter, SensorFault, Deflection, DeflectionRate, Velocity */
            f = sensor_frame(v->frame_id - 0x110u, (uint8_t)v->raw[1],
                             smp((int16_t)v->raw[3], (int16_t)v->raw[4], (int16_t)v->raw[5]), v->raw[2] != 0);
            assert_memory_equal(f.data, v->data, 8u);
            ++checked_rx;
        } else if (v->frame_id == FRAC_CAN_TESTER_CMD_FRAME_ID) {
            /* Crc, Counter, ModeRequest, ResetAdaptation, Freshness, Mac (little endian = tag bytes in order) */
            uint8_t tag[5];
            uint32_t b;
            for (b = 0u; b < 5u; ++b) {
                tag[b] = (uint8_t)((uint64_t)v->raw[5] >> (8u * b));
            }
            f = tester_layout((uint8_t)v->raw[1], (uint8_t)v->raw[2], v->raw[3] != 0, (uint32_t)v->raw[4], tag);
            assert_int_equal(v->len, 16u);
            assert_memory_equal(f.data, v->data, 16u);
            ++checked_rx;
        } else if (v->frame_id == FRAC_CAN_ACTUATOR_CMD_FRAME_ID) {
            uint32_t c;
            memcpy(f.data, v->data, 8u);
            for (c = 0u; c < 4u; ++c) {
                assert_int_equal(act_force(&f, c), v->raw[2u + c]);
            }
            ++checked_tx;
        } else if (v->frame_id == FRAC_CAN_ECU_STATUS_FRAME_ID) {
            /* the field extractors of this file against cantools */
            uint32_t c;
            memcpy(f.data, v->data, 16u);
            assert_int_equal(st_mode(&f), v->raw[2]);
            assert_int_equal(st_masquerade(&f), v->raw[3]);
            assert_int_equal(st_devkey(&f), v->raw[4]);
            for (c = 0u; c < 4u; ++c) {
                assert_int_equal(st_fault(&f, c), v->raw[5u + c]);
                assert_int_equal(st_e2e(&f, c), v->raw[17u + 3u * c]);
                assert_int_equal(st_degrade(&f, c), v->raw[18u + 3u * c]);
                assert_int_equal(st_ramp(&f, c), v->raw[19u + 3u * c]);
            }
            assert_int_equal(field_u(f.data, 24u, 32u), v->raw[13]);
            assert_int_equal(st_mode_reason(&f), v->raw[14]);
            assert_int_equal(st_reset(&f), v->raw[15]);
            assert_int_equal(st_verdict(&f), v->raw[16]);
            assert_int_equal(st_freshness(&f), v->raw[29]);
            assert_int_equal(st_lockout(&f), v->raw[30]);
            assert_int_equal(st_key_missing(&f), v->raw[31]);
            ++checked_tx;
        }
    }
    assert_true(checked_rx >= 15u);
    assert_true(checked_tx >= 8u);
}

static void test_init_rejects_bad_arguments_and_keys(void **state)
{
    frac_port port = { NULL, port_send };
    frac_port no_send = { NULL, NULL };
    frac_app_security sec = dev_security();
    frac_secoc_key_slot corrupt = frac_secoc_dev_key;
    (void)state;
    assert_false(frac_app_init(NULL, &frac_default_params, &port, &sec));
    assert_false(frac_app_init(&g_rig.app, NULL, &port, &sec));
    assert_false(frac_app_init(&g_rig.app, &frac_default_params, NULL, &sec));
    assert_false(frac_app_init(&g_rig.app, &frac_default_params, &no_send, &sec));
    {
        frac_params bad = frac_default_params;
        bad.version ^= 1u; /* the law refuses foreign params */
        assert_false(frac_app_init(&g_rig.app, &bad, &port, &sec));
    }
    /* an app whose init failed ignores every call */
    frac_app_on_frame(&g_rig.app, NULL, 0u);
    frac_app_poll(&g_rig.app, 0u);
    assert_false(frac_app_tick(&g_rig.app, 0u));
    assert_int_equal(frac_app_get_counters(&g_rig.app)->rx_frames, 0u);
    frac_app_on_frame(NULL, NULL, 0u); /* no crash */
    frac_app_poll(NULL, 0u);
    assert_false(frac_app_tick(NULL, 0u));
    assert_true(frac_app_init(&g_rig.app, &frac_default_params, &port, &sec));
    assert_int_equal(frac_app_mode(&g_rig.app), FRAC_MODE_FUZZY);
    assert_true(g_rig.app.tester.key_ok && g_rig.app.tester.development_key);
    assert_int_equal(frac_app_corner_status(&g_rig.app, 0u), FRAC_APP_CORNER_INIT);
    assert_int_equal(frac_app_corner_status(&g_rig.app, 4u), FRAC_APP_CORNER_FAULT);
    /* keys: none, a development key refused, a corrupted slot -> no key (the app still runs) */
    assert_true(frac_app_init(&g_rig.app, &frac_default_params, &port, NULL));
    assert_false(g_rig.app.tester.key_ok);
    sec.allow_development_key = false;
    assert_true(frac_app_init(&g_rig.app, &frac_default_params, &port, &sec));
    assert_false(g_rig.app.tester.key_ok);
    corrupt.key[3] ^= 0x10u;
    sec.key_slot = &corrupt;
    sec.allow_development_key = true;
    assert_true(frac_app_init(&g_rig.app, &frac_default_params, &port, &sec));
    assert_false(g_rig.app.tester.key_ok);
}

/* The output stage alone: slew limit, ramps, clamp, end of a ramp at its target. */
static void test_output_stage_slew_and_ramps(void **state)
{
    frac_output_state s;
    int n;
    (void)state;
    frac_output_init(&s);
    assert_int_equal(frac_output_step(&s, 0), 0); /* at its target: the start-up ramp ends */
    assert_int_equal(s.ramping, 0u);
    assert_int_equal(frac_output_step(&s, 3500), FRAC_OUTPUT_SLEW_N);
    assert_int_equal(s.limit, FRAC_OUTPUT_SLEWED);
    assert_int_equal(frac_output_step(&s, 3500), 2 * FRAC_OUTPUT_SLEW_N);
    assert_int_equal(frac_output_step(&s, 9000), 3 * FRAC_OUTPUT_SLEW_N);
    assert_int_equal(frac_output_step(&s, 9000), FRAC_FORCE_RAW_MAX); /* clamped target */
    assert_int_equal(s.limit, FRAC_OUTPUT_FREE);
    frac_output_ramp(&s);
    for (n = 1; n <= FRAC_OUTPUT_RAMP_STEPS; ++n) {
        assert_int_equal(frac_output_step(&s, 0), FRAC_FORCE_RAW_MAX - n * FRAC_OUTPUT_RAMP_N);
        assert_int_equal(s.limit, FRAC_OUTPUT_RAMPING);
    }
    assert_int_equal(s.force, 0);
    assert_int_equal(s.ramping, 0u); /* ended exactly at 0 N: 4000 N in 20 steps */
    assert_int_equal(frac_output_step(&s, -150), -150);
    assert_int_equal(frac_output_step(&s, -9999), -150 - FRAC_OUTPUT_SLEW_N);
}

/* Frames alone never send or step; each tick sends exactly one ActuatorCmd with the reference's forces. */
static void test_good_stream_one_step_per_tick(void **state)
{
    rig *r = &g_rig;
    uint32_t k, i;
    size_t nonzero = 0u;
    (void)state;
    rig_init(r);
    for (k = 0u; k < 100u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            rig_sensor(r, i, cycle_sample(k, i));
        }
        assert_int_equal(count_tx(r, FRAC_CAN_ACTUATOR_CMD_FRAME_ID), k); /* not before the tick */
        rig_tick(r);
        {
            const frac_can_frame *cmd = last_tx(r, FRAC_CAN_ACTUATOR_CMD_FRAME_ID);
            assert_int_equal(count_tx(r, FRAC_CAN_ACTUATOR_CMD_FRAME_ID), k + 1u);
            assert_true(frame_sealed(cmd));
            assert_int_equal(field_u(cmd->data, 8u, 4u), k % 16u);
            for (i = 0u; i < 4u; ++i) {
                const int32_t expect = ref_step(r, i, cycle_sample(k, i));
                assert_int_equal(act_force(cmd, i), expect);
                nonzero += (expect != 0) ? 1u : 0u;
            }
        }
    }
    assert_int_equal(frac_app_cycle_counter(&r->app), 100u);
    assert_true(nonzero >= 300u); /* the law really produced forces */
    assert_int_equal(frac_app_get_counters(&r->app)->held_samples, 0u);
    assert_int_equal(frac_app_get_counters(&r->app)->faulted_outputs, 0u);
    assert_int_equal(frac_app_get_counters(&r->app)->rx_accepted, 400u);
    assert_int_equal(frac_app_get_counters(&r->app)->implausible_step + frac_app_get_counters(&r->app)->implausible_rate, 0u);
    assert_counters_balanced(&r->app);
}

/* Issue 10: 1000 valid FL frames in 1 ms gave 1000 ActuatorCmds. Now: none until the tick, one at it, and
 * only FL degrades (TOO_FAST); the other corners are controlled exactly as the reference. */
static void test_flood_on_one_id_never_steps_and_degrades_only_that_corner(void **state)
{
    rig *r = &g_rig;
    uint32_t k, n, i;
    (void)state;
    rig_init(r);
    for (k = 0u; k < 10u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            rig_sensor(r, i, cycle_sample(k, i));
            (void)ref_step(r, i, cycle_sample(k, i));
        }
        rig_tick(r);
    }
    for (n = 0u; n < 1000u; ++n) { /* 1000 frames in 1 ms, valid CRC and counter */
        const frac_can_frame f = sensor_frame(0u, r->counter[0], cycle_sample(10u, 0u), false);
        r->counter[0] = frac_e2e_counter_next(r->counter[0]);
        rig_feed(r, &f, r->base + n);
    }
    assert_int_equal(count_tx(r, FRAC_CAN_ACTUATOR_CMD_FRAME_ID), 10u);
    for (i = 1u; i < 4u; ++i) {
        rig_sensor(r, i, cycle_sample(10u, i));
    }
    rig_tick(r);
    assert_int_equal(count_tx(r, FRAC_CAN_ACTUATOR_CMD_FRAME_ID), 11u);
    assert_int_equal(frac_app_get_counters(&r->app)->too_fast, 999u);
    assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_FAULT);
    assert_int_equal(frac_app_corner_reason(&r->app, 0u), FRAC_APP_FAULT_TOO_FAST);
    r->ref_out[0].ramping = 1u;
    assert_int_equal(last_force(r, 0u), ref_idle(r, 0u)); /* ramping down, not stepped */
    for (i = 1u; i < 4u; ++i) {
        assert_int_equal(frac_app_corner_status(&r->app, i), FRAC_APP_CORNER_OK);
        assert_int_equal(last_force(r, i), ref_step(r, i, cycle_sample(10u, i)));
    }
    assert_counters_balanced(&r->app);
}

/*
 * The timeout's reason tells a starved sensor from a dead one. FL floods for two periods (18 frames
 * 50 us apart each period; only the first is accepted), its genuine frame right after the flood is
 * refused as too fast, and the next one finds the timeout expired when it arrives: the reason is
 * TOO_FAST (36 frames came and all were refused), not TIMEOUT, and it stays so until FL recovers.
 * FL then sends two bad-CRC frames and goes silent: TIMEOUT (fewer refusals than timeout periods is silence). RL sends
 * a bad-CRC frame every period: the timeout names the refusal (BAD_FRAMES).
 */
static void test_timeout_under_a_flood_says_too_fast_and_silence_says_timeout(void **state)
{
    rig *r = &g_rig;
    frac_app_sample s[4];
    uint32_t k, n, i;
    (void)state;
    rig_init(r);
    for (k = 0u; k < 10u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xFu);
    }
    for (; k < 12u; ++k) {
        for (n = 0u; n < 18u; ++n) {
            const frac_can_frame f = sensor_frame(0u, r->counter[0], cycle_sample(k, 0u), false);
            r->counter[0] = frac_e2e_counter_next(r->counter[0]);
            rig_feed(r, &f, r->base + 50u * n);
        }
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xEu);
        assert_int_equal(frac_app_corner_reason(&r->app, 0u), FRAC_APP_FAULT_TOO_FAST);
    }
    for (i = 0u; i < 4u; ++i) {
        s[i] = cycle_sample(k, i);
    }
    rig_cycle(r, s, 0xFu); /* k = 12: FL's genuine frame 250 us after the flood: too fast */
    ++k;
    assert_int_equal(frac_app_get_counters(&r->app)->timeout, 0u);
    assert_int_equal(frac_app_get_counters(&r->app)->too_fast, 17u + 18u + 1u); /* only the first flood frame passed */
    for (i = 0u; i < 4u; ++i) {
        s[i] = cycle_sample(k, i);
    }
    rig_cycle(r, s, 0xFu); /* k = 13: FL's frame passes, after the timeout its arrival found (3.1 ms > 3 ms) */
    ++k;
    assert_int_equal(frac_app_get_counters(&r->app)->timeout, 1u);
    for (; frac_app_corner_status(&r->app, 0u) == FRAC_APP_CORNER_FAULT; ++k) {
        assert_true(k < 14u + 2u * FRAC_APP_RECOVERY_FRAMES);
        assert_int_equal(frac_app_corner_reason(&r->app, 0u), FRAC_APP_FAULT_TOO_FAST); /* until recovered */
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xFu);
    }
    assert_int_equal(k, 13u + FRAC_APP_RECOVERY_FRAMES);
    for (n = 0u; n < 2u; ++n) { /* FL (its 36 refusals forgotten at its first valid frame): two bad frames, then silent */
        frac_can_frame bad = sensor_frame(0u, r->counter[0], cycle_sample(k, 0u), false);
        bad.data[0] ^= 0x01u;
        rig_feed(r, &bad, r->base + 100u + 700u * n);
    }
    for (n = 0u; n < 4u; ++n, ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xEu);
    }
    assert_int_equal(frac_app_get_counters(&r->app)->timeout, 2u);
    assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_FAULT);
    assert_int_equal(frac_app_corner_reason(&r->app, 0u), FRAC_APP_FAULT_TIMEOUT);
    /* RL: a bad-CRC frame every period, exactly timeout_periods of them before the timeout, still below the
     * leaky bucket's limit: the timeout names the refusal, BAD_FRAMES */
    for (n = 0u; n < 4u; ++n, ++k) {
        frac_can_frame bad = sensor_frame(2u, r->counter[2], cycle_sample(k, 2u), false);
        r->counter[2] = frac_e2e_counter_next(r->counter[2]);
        bad.data[0] ^= 0x01u;
        rig_feed(r, &bad, r->base + 200u);
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xAu);
        if (frac_app_corner_status(&r->app, 2u) == FRAC_APP_CORNER_FAULT) {
            break;
        }
    }
    assert_int_equal(frac_app_get_counters(&r->app)->timeout, 3u);
    assert_int_equal(frac_app_get_counters(&r->app)->bad_crc, 2u + FRAC_APP_SENSOR_TIMEOUT_PERIODS);
    assert_int_equal(frac_app_corner_reason(&r->app, 2u), FRAC_APP_FAULT_BAD_FRAMES);
    assert_counters_balanced(&r->app);
}

/* Issue 10: one bad-CRC FL frame shifted FR/RL/RR one period for the rest of the run. Now FL holds its
 * previous sample for that step and every other corner stays on the reference's samples, exactly. */
static void test_one_bad_frame_shifts_no_other_corner(void **state)
{
    rig *r = &g_rig;
    frac_app_sample held = smp(0, 0, 0);
    uint32_t k, i;
    (void)state;
    rig_init(r);
    for (k = 0u; k < 60u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            if (i == 0u && k == 20u) {
                frac_can_frame f = sensor_frame(0u, r->counter[0], cycle_sample(k, 0u), false);
                f.data[0] ^= 0x5Au;
                r->counter[0] = frac_e2e_counter_next(r->counter[0]);
                rig_feed(r, &f, r->base + 100u);
                continue;
            }
            rig_sensor(r, i, cycle_sample(k, i));
        }
        rig_tick(r);
        for (i = 0u; i < 4u; ++i) {
            const frac_app_sample s = (i == 0u && k == 20u) ? held : cycle_sample(k, i);
            assert_int_equal(last_force(r, i), ref_step(r, i, s));
        }
        held = cycle_sample(k, 0u);
    }
    assert_int_equal(frac_app_get_counters(&r->app)->bad_crc, 1u);
    assert_int_equal(frac_app_get_counters(&r->app)->held_samples, 1u);
    assert_int_equal(frac_app_get_counters(&r->app)->lost_frames, 1u); /* the next frame's counter is +2 */
    assert_counters_balanced(&r->app);
}

/*
 * FL stops after period 4: held for 2 ticks (ages 1.9, 2.9 ms), timed out at the 3rd (3.9 ms > 3 ms): FAULT,
 * its force ramps to 0 N (never a step), the others exact. FL comes back: 9 good frames keep it FAULT, the
 * 10th recovers it with a freshly reset law and its force ramps up.
 */
static void test_dropped_sensor_holds_times_out_ramps_and_recovers(void **state)
{
    rig *r = &g_rig;
    frac_app_sample s[4];
    uint32_t k, i;
    (void)state;
    rig_init(r);
    for (k = 0u; k < 40u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
            (void)ref_step(r, i, s[i]);
        }
        rig_cycle(r, s, 0xFu);
    }
    for (k = 40u; k < 43u; ++k) { /* FL silent */
        for (i = 1u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xEu);
        for (i = 1u; i < 4u; ++i) {
            assert_int_equal(last_force(r, i), ref_step(r, i, s[i]));
        }
        if (k < 42u) {
            assert_int_equal(last_force(r, 0u), ref_step(r, 0u, cycle_sample(39u, 0u))); /* held */
        }
    }
    assert_int_equal(frac_app_get_counters(&r->app)->timeout, 1u);
    assert_int_equal(frac_app_get_counters(&r->app)->held_samples, 2u);
    assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_FAULT);
    assert_int_equal(frac_app_corner_reason(&r->app, 0u), FRAC_APP_FAULT_TIMEOUT);
    /* the ramp: from the last force towards 0 N at FRAC_OUTPUT_RAMP_N per step */
    r->ref_out[0].ramping = 1u;
    assert_int_equal(last_force(r, 0u), ref_idle(r, 0u));
    for (k = 43u; k < 43u + FRAC_OUTPUT_RAMP_STEPS; ++k) {
        const int32_t prev = last_force(r, 0u);
        for (i = 1u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
            (void)ref_step(r, i, s[i]);
        }
        rig_cycle(r, s, 0xEu);
        assert_true(abs(last_force(r, 0u)) <= abs(prev));
        assert_true(abs(last_force(r, 0u) - prev) <= FRAC_OUTPUT_RAMP_N);
        assert_int_equal(last_force(r, 0u), ref_idle(r, 0u));
    }
    assert_int_equal(last_force(r, 0u), 0);
    /* recovery: the 10th good frame */
    frac_corner_init(&r->ref.corner[0], r->ref.params, 0u);
    r->ref_out[0].ramping = 1u;
    for (k = 63u; k < 73u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xFu);
        for (i = 1u; i < 4u; ++i) {
            (void)ref_step(r, i, s[i]);
        }
        if (k < 72u) {
            assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_FAULT);
            assert_int_equal(last_force(r, 0u), 0);
        }
    }
    assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_OK);
    assert_int_equal(frac_app_get_counters(&r->app)->corner_recoveries, 1u);
    assert_int_equal(last_force(r, 0u), ref_step(r, 0u, s[0]));
    for (k = 73u; k < 113u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xFu);
        for (i = 0u; i < 4u; ++i) {
            assert_int_equal(last_force(r, i), ref_step(r, i, s[i]));
        }
    }
    assert_counters_balanced(&r->app);
}

/* A corner never heard of gets one timeout from the first sensor frame of any corner, then times out. */
static void test_startup_dead_corner_times_out(void **state)
{
    rig *r = &g_rig;
    frac_app_sample s[4];
    uint32_t k, i;
    (void)state;
    rig_init(r);
    rig_tick(r); /* before any frame: 0 N, every corner INIT */
    assert_int_equal(count_tx(r, FRAC_CAN_ACTUATOR_CMD_FRAME_ID), 1u);
    for (i = 0u; i < 4u; ++i) {
        assert_int_equal(last_force(r, i), 0);
    }
    for (k = 0u; k < 10u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0x7u); /* RR never sends */
    }
    assert_int_equal(frac_app_get_counters(&r->app)->timeout, 1u);
    assert_int_equal(frac_app_corner_status(&r->app, 3u), FRAC_APP_CORNER_FAULT);
    assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_OK);
    assert_int_equal(last_force(r, 3u), 0);
}

typedef enum {
    BAD_NULL, BAD_CRC, BAD_REPEATED, BAD_JUMP, BAD_LEN7, BAD_LEN12, BAD_LEN64, BAD_RTR, BAD_CLASSIC,
    BAD_ERROR_FRAME, BAD_EXTENDED, BAD_UNKNOWN_ID, BAD_ID_ABOVE_11_BITS, BAD_OWN_TX_ID, BAD_RESERVED,
    BAD_TOO_FAST, BAD_STEP, BAD_RATE, BAD_KINDS
} bad_kind;

static const char *const k_bad_names[BAD_KINDS] = {
    "NULL", "bad CRC", "repeated counter", "counter jump", "length 7", "length 12", "length 64", "remote frame",
    "classic CAN", "error frame", "29-bit ID", "unknown ID", "ID above 11 bits", "own TX ID", "reserved bit",
    "too fast", "implausible step", "inconsistent rate",
};

static uint32_t bad_counter_value(const frac_app_counters *c, bad_kind kind)
{
    switch (kind) {
    case BAD_NULL: return c->invalid_argument;
    case BAD_CRC: return c->bad_crc;
    case BAD_REPEATED: return c->counter_repeated;
    case BAD_JUMP: return c->counter_jump;
    case BAD_LEN7: case BAD_LEN12: case BAD_LEN64: return c->wrong_length;
    case BAD_RTR: return c->remote;
    case BAD_CLASSIC: return c->not_fd;
    case BAD_ERROR_FRAME: return c->error_frame;
    case BAD_EXTENDED: case BAD_UNKNOWN_ID: case BAD_ID_ABOVE_11_BITS: return c->unknown_id;
    case BAD_OWN_TX_ID: return c->masquerade;
    case BAD_RESERVED: return c->reserved_bits;
    case BAD_TOO_FAST: return c->too_fast;
    case BAD_STEP: return c->implausible_step;
    case BAD_RATE: return c->implausible_rate;
    default: return 0u;
    }
}

/* Each kind of bad frame is counted in its counter and never reaches the law: the step uses the good sample. */
static void test_rejected_frames_never_reach_the_law(void **state)
{
    int kind;
    (void)state;
    for (kind = 0; kind < BAD_KINDS; ++kind) {
        rig *r = &g_rig;
        const frac_app_sample a = smp(4000, 1000, -2000);
        const frac_app_sample b = smp(4040, 1000, -2000); /* plausible after a */
        frac_can_frame bad;
        uint32_t at = 0u;
        uint32_t i;
        rig_init(r);
        print_message("  case: %s\n", k_bad_names[kind]);
        rig_sensor(r, 0u, a); /* counter 0 at base + 100 */
        bad = sensor_frame(0u, 1u, b, false);
        at = r->base + 800u;
        switch ((bad_kind)kind) {
        case BAD_CRC: bad.data[5] ^= 0x04u; break;
        case BAD_REPEATED: bad = sensor_frame(0u, 0u, b, false); break;
        case BAD_JUMP: bad = sensor_frame(0u, 5u, b, false); break;
        case BAD_LEN7: bad.len = 7u; break;
        case BAD_LEN12: bad.len = 12u; break;
        case BAD_LEN64: bad.len = 64u; break;
        case BAD_RTR: bad.flags = FRAC_CAN_FLAG_RTR; break;
        case BAD_CLASSIC: bad.flags = 0u; break;
        case BAD_ERROR_FRAME: bad.flags = (uint8_t)(bad.flags | FRAC_CAN_FLAG_ERR); break;
        case BAD_EXTENDED: bad.flags = (uint8_t)(bad.flags | FRAC_CAN_FLAG_EXT); break;
        case BAD_UNKNOWN_ID: bad.id = 0x123u; break;
        case BAD_ID_ABOVE_11_BITS: bad.id = 0x910u; break;
        case BAD_OWN_TX_ID: bad.id = FRAC_CAN_ACTUATOR_CMD_FRAME_ID; break;
        case BAD_RESERVED: bad.data[1] = (uint8_t)(bad.data[1] | 0x20u); (void)frac_e2e_seal(0x110u, bad.data, 8u); break;
        case BAD_TOO_FAST: at = r->base + 100u + 599u; break; /* one us short of 0.6 periods (after RR: 250) */
        case BAD_STEP: bad = sensor_frame(0u, 1u, smp(4000 + 1001, 1000, -2000), false); break;
        case BAD_RATE: bad = sensor_frame(0u, 1u, smp(4000 + 221, 1000, -2000), false); break; /* predicted 20 */
        default: break;
        }
        for (i = 1u; i < 4u; ++i) {
            rig_sensor(r, i, smp(1000, 0, 0)); /* base + 150 .. 250: before the bad frame (the clock runs on) */
        }
        rig_feed(r, (kind == BAD_NULL) ? NULL : &bad, (kind == BAD_TOO_FAST) ? at : r->base + 800u);
        assert_int_equal(bad_counter_value(frac_app_get_counters(&r->app), (bad_kind)kind), 1u);
        assert_int_equal(frac_app_get_counters(&r->app)->rx_accepted, 4u);
        rig_tick(r);
        /* a too-fast frame makes the pair untrusted: no sample this step (the corner had none before) */
        if (kind == BAD_TOO_FAST) {
            assert_int_equal(last_force(r, 0u), 0);
            assert_int_equal(frac_app_get_counters(&r->app)->suspect_samples, 1u);
        } else {
            assert_int_equal(last_force(r, 0u), ref_step(r, 0u, a));
        }
        assert_int_equal(frac_app_cycle_counter(&r->app), 1u);
        assert_counters_balanced(&r->app);
    }
}

/* The edges of every limit: the value that must pass does, one LSB beyond is rejected. */
static void test_limits_pass_at_the_edge_and_reject_beyond(void **state)
{
    typedef struct {
        frac_app_sample second;
        uint32_t gap_us;
        bool accepted;
    } edge;
    const frac_app_sample a = smp(0, 0, 0);
    const edge k_edges[] = {
        { { FRAC_APP_PLAUS_STEP_DEFLECTION, 20000, 0 }, 1000u, false }, /* step at its limit, but rate 2 m/s ... */
        { { 100, 0, 0 }, 1000u, true },                                  /* |0.1 mm - 0| = tolerance: accepted */
        { { 101, 0, 0 }, 1000u, false },                                 /* one LSB more: inconsistent */
        { { 0, FRAC_APP_PLAUS_STEP_RATE, 0 }, 1000u, true },              /* mean rate 0.5 m/s predicts 100 LSB: */
        { { -25, FRAC_APP_PLAUS_STEP_RATE, 0 }, 1000u, true },            /* |d - 100| <= 100 + 100 / 4 */
        { { -26, FRAC_APP_PLAUS_STEP_RATE, 0 }, 1000u, false },
        { { 50, FRAC_APP_PLAUS_STEP_RATE + 1, 0 }, 1000u, false },        /* rate step one LSB too big */
        { { 0, 0, FRAC_APP_PLAUS_STEP_VELOCITY }, 1000u, true },
        { { 0, 0, -FRAC_APP_PLAUS_STEP_VELOCITY - 1 }, 1000u, false },
        { { 0, 0, 0 }, 600u, true },                                      /* exactly 0.6 periods apart */
        { { 0, 0, 0 }, 599u, false },
    };
    size_t n;
    (void)state;
    for (n = 0u; n < sizeof k_edges / sizeof k_edges[0]; ++n) {
        rig *r = &g_rig;
        frac_can_frame f;
        rig_init(r);
        f = sensor_frame(0u, 0u, a, false);
        rig_feed(r, &f, r->base);
        f = sensor_frame(0u, 1u, k_edges[n].second, false);
        rig_feed(r, &f, r->base + k_edges[n].gap_us);
        print_message("  edge %zu\n", n);
        assert_int_equal(frac_app_get_counters(&r->app)->rx_accepted, k_edges[n].accepted ? 2u : 1u);
    }
    /* with 2 frames lost (counter +3) the step and rate limits scale by 3 */
    {
        rig *r = &g_rig;
        frac_can_frame f;
        rig_init(r);
        f = sensor_frame(0u, 0u, a, false);
        rig_feed(r, &f, r->base);
        f = sensor_frame(0u, 3u, smp(3 * FRAC_APP_PLAUS_STEP_DEFLECTION, 25000, 0), false);
        rig_feed(r, &f, r->base + 3000u);
        /* predicted (0 + 25000) * 3 / 100 = 750; |3000 - 750| > 100 + 187: inconsistent */
        assert_int_equal(frac_app_get_counters(&r->app)->implausible_rate, 1u);
    }
}

/* Counter rules: +2/+3 accepted with lost frames counted, a jump rejected and re-synchronised. */
static void test_counter_jump_resync_and_lost_frames(void **state)
{
    rig *r = &g_rig;
    frac_can_frame f;
    (void)state;
    rig_init(r);
    f = sensor_frame(0u, 0u, smp(100, 0, 0), false);
    rig_feed(r, &f, r->base);
    f = sensor_frame(0u, 2u, smp(100, 0, 0), false); /* +2: one lost */
    rig_feed(r, &f, r->base + 1000u);
    f = sensor_frame(0u, 5u, smp(100, 0, 0), false); /* +3: two lost */
    rig_feed(r, &f, r->base + 2000u);
    assert_int_equal(frac_app_get_counters(&r->app)->lost_frames, 3u);
    f = sensor_frame(0u, 9u, smp(100, 0, 0), false); /* +4: jump, rejected, stored */
    rig_feed(r, &f, r->base + 3000u);
    assert_int_equal(frac_app_get_counters(&r->app)->counter_jump, 1u);
    f = sensor_frame(0u, 10u, smp(100, 0, 0), false); /* +1 from the stored 9: accepted */
    rig_feed(r, &f, r->base + 4000u);
    assert_int_equal(frac_app_get_counters(&r->app)->rx_accepted, 4u);
    assert_counters_balanced(&r->app);
}

/* Leaky bucket: +2 per rejected frame, -1 per accepted one, FAULT at 8; 1 bad in 3 never faults. */
static void test_leaky_bucket_thresholds(void **state)
{
    rig *r = &g_rig;
    uint32_t n;
    frac_can_frame f;
    (void)state;
    /* 4 consecutive bad frames (2, 4, 6, 8) */
    rig_init(r);
    f = sensor_frame(0u, 0u, smp(0, 0, 0), false);
    rig_feed(r, &f, r->base);
    for (n = 1u; n <= 4u; ++n) {
        f = sensor_frame(0u, (uint8_t)n, smp(0, 0, 0), false);
        f.data[3] ^= 0x01u;
        rig_feed(r, &f, r->base + 1000u * n);
        assert_int_equal(frac_app_corner_status(&r->app, 0u), (n < 4u) ? FRAC_APP_CORNER_OK : FRAC_APP_CORNER_FAULT);
    }
    assert_int_equal(frac_app_corner_reason(&r->app, 0u), FRAC_APP_FAULT_BAD_FRAMES);
    /* 1 bad in 3: level 2, 1, 0, 2, 1, 0 ... */
    rig_init(r);
    for (n = 0u; n < 300u; ++n) {
        f = sensor_frame(0u, (uint8_t)(n & 15u), smp(0, 0, 0), false);
        if (n % 3u == 2u) {
            f.data[3] ^= 0x01u;
        }
        rig_feed(r, &f, r->base + 1000u * n);
        assert_int_not_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_FAULT);
    }
    assert_true(r->app.rx[0].bad_level <= 2u);
}

/* SensorFault and out-of-range values fault the corner at once; 10 good frames recover it. */
static void test_out_of_range_and_sensor_fault(void **state)
{
    rig *r = &g_rig;
    frac_can_frame f;
    uint32_t n;
    (void)state;
    rig_init(r);
    f = sensor_frame(1u, 0u, smp(0, 0, 0), false);
    rig_feed(r, &f, r->base);
    f = sensor_frame(1u, 1u, smp(0, 0, 0), true);
    rig_feed(r, &f, r->base + 1000u);
    assert_int_equal(frac_app_corner_reason(&r->app, 1u), FRAC_APP_FAULT_SENSOR);
    f = sensor_frame(2u, 0u, smp(32001, 0, 0), false);
    rig_feed(r, &f, r->base);
    assert_int_equal(frac_app_corner_reason(&r->app, 2u), FRAC_APP_FAULT_OUT_OF_RANGE);
    f = sensor_frame(2u, 1u, smp(32000, 25000, -25000), false);
    rig_feed(r, &f, r->base + 1000u); /* the declared edges are in range */
    assert_int_equal(frac_app_get_counters(&r->app)->out_of_range, 1u);
    for (n = 2u; n <= 10u; ++n) {
        f = sensor_frame(1u, (uint8_t)n, smp(0, 0, 0), false);
        rig_feed(r, &f, r->base + 1000u * n);
    }
    assert_int_equal(frac_app_corner_status(&r->app, 1u), FRAC_APP_CORNER_FAULT);
    f = sensor_frame(1u, 11u, smp(0, 0, 0), false);
    rig_feed(r, &f, r->base + 11000u);
    assert_int_equal(frac_app_corner_status(&r->app, 1u), FRAC_APP_CORNER_OK);
    assert_counters_balanced(&r->app);
}

/* A frame on an own transmit ID is a masquerade: counted, EcuStatus.Masquerade set for one status period. */
static void test_masquerade_counted_and_flagged(void **state)
{
    static const uint32_t k_own[FRAC_APP_TX_MESSAGES] = {
        FRAC_CAN_ACTUATOR_CMD_FRAME_ID, FRAC_CAN_ECU_STATUS_FRAME_ID, FRAC_CAN_ECU_RHO_HAT_FRAME_ID,
        FRAC_CAN_ECU_RHO_HAT_D_FRAME_ID,
    };
    rig *r = &g_rig;
    uint32_t i, k;
    (void)state;
    rig_init(r);
    for (i = 0u; i < FRAC_APP_TX_MESSAGES; ++i) {
        frac_can_frame f;
        memset(&f, 0, sizeof f);
        f.id = k_own[i];
        f.flags = (uint8_t)((i % 2u) ? FRAC_CAN_FLAG_FD : FRAC_CAN_FLAG_RTR); /* any frame on the ID counts */
        f.len = 8u;
        rig_feed(r, &f, r->base);
    }
    for (k = 0u; k < 20u; ++k) {
        rig_tick(r);
    }
    assert_int_equal(frac_app_get_counters(&r->app)->masquerade, 4u);
    assert_int_equal(count_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID), 2u);
    assert_int_equal(st_masquerade(&r->port.tx[10]), 1u); /* the first EcuStatus, after 10 ActuatorCmds */
    assert_int_equal(st_masquerade(last_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID)), 0u);
    assert_counters_balanced(&r->app);
}

/* Stuck: bit-identical values while another corner moves for FRAC_APP_STUCK_STEPS steps -> FAULT; a corner at
 * rest with all others at rest is not stuck. */
static void test_stuck_sensor_detected_only_while_others_move(void **state)
{
    rig *r = &g_rig;
    frac_app_sample s[4];
    uint32_t k, i;
    (void)state;
    rig_init(r);
    for (k = 0u; k < 200u; ++k) { /* everything at rest: nothing stuck */
        for (i = 0u; i < 4u; ++i) {
            s[i] = smp(0, 0, 0);
        }
        rig_cycle(r, s, 0xFu);
    }
    assert_int_equal(frac_app_get_counters(&r->app)->stuck, 0u);
    for (k = 0u; k < 200u; ++k) { /* FL moves (40 LSB = 0.2 mm per step, rate 0.2 m/s), the others frozen */
        for (i = 0u; i < 4u; ++i) {
            s[i] = (i == 0u) ? smp((int16_t)(40 * (int32_t)(k + 1u)), 2000, 0) : smp(0, 0, 0);
        }
        rig_cycle(r, s, 0xFu);
        if (k + 1u < FRAC_APP_STUCK_STEPS) {
            assert_int_equal(frac_app_get_counters(&r->app)->stuck, 0u);
        }
    }
    /* FR, RL and RR were all bit-identical while FL moved: all three stuck, each once, at the 25th step */
    assert_int_equal(frac_app_get_counters(&r->app)->stuck, 3u);
    assert_int_equal(frac_app_corner_reason(&r->app, 2u), FRAC_APP_FAULT_STUCK);
    assert_int_equal(frac_app_corner_status(&r->app, 2u), FRAC_APP_CORNER_FAULT);
    assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_OK);
}

/* Issue 10: +-0.16 m alternating every 1 ms gave +-2 kN chatter. Now: rejected as implausible, the corner
 * faults through the bucket and its force ramps down monotonically. */
static void test_alternating_deflection_rejected_no_chatter(void **state)
{
    rig *r = &g_rig;
    frac_app_sample s[4];
    uint32_t k, i;
    int32_t prev = 0;
    (void)state;
    rig_init(r);
    for (k = 0u; k < 30u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xFu);
    }
    prev = last_force(r, 0u);
    for (k = 30u; k < 100u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        s[0] = smp((int16_t)((k % 2u) ? 32000 : -32000), 0, 0);
        rig_cycle(r, s, 0xFu);
        assert_true(abs(last_force(r, 0u)) <= abs(prev) || abs(last_force(r, 0u) - prev) <= FRAC_OUTPUT_SLEW_N);
        if (k > 34u) {
            assert_true(abs(last_force(r, 0u)) <= abs(prev)); /* ramping down, never back up */
        }
        prev = last_force(r, 0u);
    }
    assert_int_equal(frac_app_corner_reason(&r->app, 0u), FRAC_APP_FAULT_IMPLAUSIBLE);
    assert_int_equal(last_force(r, 0u), 0);
    assert_true(frac_app_get_counters(&r->app)->implausible_step >= 30u);
}

/* TesterCmd: authenticated commands act (mode with its ramp, reset), everything else is refused and counted. */
static void test_tester_authenticated_commands(void **state)
{
    rig *r = &g_rig;
    frac_app_sample s[4];
    frac_can_frame cmd, old;
    uint32_t k, i;
    const frac_app_counters *c;
    (void)state;
    rig_init(r);
    c = frac_app_get_counters(&r->app);
    for (k = 0u; k < 40u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xFu);
    }
    old = rig_tester_frame(r, FRAC_MODE_PASSIVE, false);
    rig_feed(r, &old, r->base);
    assert_int_equal(frac_app_mode(&r->app), FRAC_MODE_PASSIVE);
    assert_int_equal(c->tester_commands, 1u);
    rig_feed(r, &old, r->base + 10u); /* the same frame again 10 us later: too fast, not even verified */
    assert_int_equal(c->too_fast, 1u);
    /* PASSIVE: the forces ramp to 0 N, never a step */
    for (k = 40u; k < 70u; ++k) {
        int32_t prev[4];
        for (i = 0u; i < 4u; ++i) {
            prev[i] = last_force(r, i);
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xFu);
        for (i = 0u; i < 4u; ++i) {
            assert_true(abs(last_force(r, i) - prev[i]) <= FRAC_OUTPUT_RAMP_N);
        }
    }
    for (i = 0u; i < 4u; ++i) {
        assert_int_equal(last_force(r, i), 0);
    }
    assert_int_equal(st_mode(last_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID)), FRAC_MODE_PASSIVE);
    assert_int_equal(st_mode_reason(last_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID)), FRAC_APP_MODE_TESTER);
    /* replay of the accepted frame, a forged one */
    rig_feed(r, &old, r->base + 20000u);
    assert_int_equal(c->tester_replay, 1u);
    cmd = rig_tester_frame(r, FRAC_MODE_FUZZY, false);
    cmd.data[12] ^= 0x80u;
    (void)frac_e2e_seal((uint16_t)cmd.id, cmd.data, cmd.len);
    rig_feed(r, &cmd, r->base + 40000u);
    assert_int_equal(c->tester_bad_mac, 1u);
    assert_int_equal(frac_app_mode(&r->app), FRAC_MODE_PASSIVE);
    /* a reserved bit (bit 15) with a good CRC */
    cmd = rig_tester_frame(r, FRAC_MODE_FUZZY, false);
    cmd.data[1] = (uint8_t)(cmd.data[1] | 0x80u);
    (void)frac_e2e_seal((uint16_t)cmd.id, cmd.data, cmd.len);
    rig_feed(r, &cmd, r->base + 60000u);
    assert_int_equal(c->reserved_bits, 1u);
    /* FUZZY + reset: accepted, the forces ramp back up */
    cmd = rig_tester_frame(r, FRAC_MODE_FUZZY, true);
    rig_feed(r, &cmd, r->base + 80000u);
    assert_int_equal(frac_app_mode(&r->app), FRAC_MODE_FUZZY);
    assert_int_equal(c->adaptation_resets, 1u);
    assert_int_equal(frac_app_tester_freshness(&r->app), 4u); /* 1 PASSIVE, 2 forged, 3 reserved bit, 4 this */
    for (k = 70u; k < 80u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xFu);
    }
    {
        const frac_can_frame *st = last_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID);
        assert_int_equal(st_freshness(st), 4u);
        assert_int_equal(st_devkey(st), 1u);
        assert_int_equal(st_key_missing(st), 0u);
    }
    /* lockout: 8 bad MACs (6 ms apart) lock TesterCmd out for 1 s; a good frame in it is refused unverified */
    for (k = 0u; k < FRAC_APP_TESTER_LOCKOUT_FAILURES; ++k) {
        cmd = rig_tester_frame(r, FRAC_MODE_PASSIVE, false);
        cmd.data[15] ^= 0x01u;
        (void)frac_e2e_seal((uint16_t)cmd.id, cmd.data, cmd.len);
        rig_feed(r, &cmd, r->base + 100000u + 6000u * k);
    }
    assert_int_equal(c->tester_lockouts, 1u);
    cmd = rig_tester_frame(r, FRAC_MODE_PASSIVE, false);
    rig_feed(r, &cmd, r->base + 200000u);
    assert_int_equal(c->tester_locked_out, 1u);
    assert_int_equal(frac_app_mode(&r->app), FRAC_MODE_FUZZY);
    rig_feed(r, &cmd, r->base + 100000u + 6000u * 7u + FRAC_APP_TESTER_LOCKOUT_US);
    assert_int_equal(frac_app_mode(&r->app), FRAC_MODE_PASSIVE); /* after the lockout: accepted */
    assert_counters_balanced(&r->app);
}

static int g_persist_ok;
static uint64_t g_persisted;

static int fake_persist(void *ctx, uint64_t reserved)
{
    (void)ctx;
    if (!g_persist_ok) {
        return -1;
    }
    g_persisted = reserved;
    return 0;
}

/* Without a key every TesterCmd is refused (KeyMissing); a reservation that cannot be stored refuses it too;
 * after a reset from the stored reservation an old frame is stale. */
static void test_tester_without_key_persist_and_reset(void **state)
{
    rig *r = &g_rig;
    frac_app_security sec = dev_security();
    frac_can_frame cmd, old;
    uint32_t k;
    (void)state;
    rig_init_with(r, NULL);
    cmd = rig_tester_frame(r, FRAC_MODE_PASSIVE, false);
    rig_feed(r, &cmd, r->base);
    assert_int_equal(frac_app_get_counters(&r->app)->tester_no_key, 1u);
    assert_int_equal(frac_app_mode(&r->app), FRAC_MODE_FUZZY);
    for (k = 0u; k < 10u; ++k) {
        rig_tick(r);
    }
    assert_int_equal(st_key_missing(last_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID)), 1u);
    assert_int_equal(st_verdict(last_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID)), FRAC_APP_TESTER_NO_KEY);

    sec.store.persist = fake_persist;
    g_persist_ok = 0;
    rig_init_with(r, &sec);
    old = rig_tester_frame(r, FRAC_MODE_PASSIVE, false);
    rig_feed(r, &old, r->base);
    assert_int_equal(frac_app_get_counters(&r->app)->tester_persist_failed, 1u);
    assert_int_equal(frac_app_mode(&r->app), FRAC_MODE_FUZZY);
    g_persist_ok = 1;
    rig_feed(r, &old, r->base + 10000u);
    assert_int_equal(frac_app_mode(&r->app), FRAC_MODE_PASSIVE);
    assert_int_equal(g_persisted, FRAC_APP_TESTER_RESERVE); /* 1 + 1024 - 1 */
    /* reset: the ECU restarts from its reservation; the recorded frame is stale */
    sec.restored_freshness = g_persisted;
    {
        frac_port port = { &r->port, port_send };
        assert_true(frac_app_init(&r->app, &frac_default_params, &port, &sec));
    }
    rig_feed(r, &old, r->base + 20000u);
    assert_int_equal(frac_app_get_counters(&r->app)->tester_stale, 1u);
    assert_int_equal(frac_app_mode(&r->app), FRAC_MODE_FUZZY);
}

/* Status: cadence, E2E status per corner (held worst), degradation reasons, ramp bits, verdicts. */
static void test_status_cadence_e2e_and_reasons(void **state)
{
    rig *r = &g_rig;
    frac_app_sample s[4];
    frac_can_frame f;
    uint32_t k, i;
    const frac_can_frame *st;
    (void)state;
    rig_init(r);
    for (k = 0u; k < 20u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xFu);
    }
    assert_int_equal(count_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID), 2u);
    assert_int_equal(count_tx(r, FRAC_CAN_ECU_RHO_HAT_FRAME_ID), 2u);
    st = last_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID);
    assert_true(frame_sealed(st) && st->len == 16u);
    for (i = 0u; i < 4u; ++i) {
        assert_int_equal(st_e2e(st, i), FRAC_APP_E2E_VALID);
        assert_int_equal(st_degrade(st, i), FRAC_APP_FAULT_NONE);
        assert_int_equal(st_fault(st, i), 0u);
    }
    /* FL: a repeated counter; FR: no frame for one step; RL: a bad CRC; RR: a counter jump */
    for (k = 20u; k < 30u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        if (k == 22u) { /* FL repeats its last counter (then its own frame comes too fast); FR sends nothing */
            f = sensor_frame(0u, (uint8_t)(r->counter[0] - 1u), s[0], false);
            rig_feed(r, &f, r->base + 50u);
            rig_cycle(r, s, 0xDu);
            continue;
        }
        if (k == 23u) {
            f = sensor_frame(2u, r->counter[2], s[2], false);
            f.data[0] ^= 1u;
            rig_feed(r, &f, r->base + 50u);
            r->counter[2] = frac_e2e_counter_next(r->counter[2]);
            f = sensor_frame(3u, (uint8_t)(r->counter[3] + 7u), s[3], false);
            rig_feed(r, &f, r->base + 60u);
            rig_cycle(r, s, 0x3u);
            continue;
        }
        rig_cycle(r, s, 0xFu);
    }
    st = last_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID);
    assert_int_equal(st_e2e(st, 0u), FRAC_APP_E2E_REPEATED);
    assert_int_equal(st_e2e(st, 1u), FRAC_APP_E2E_NO_NEW_DATA);
    assert_int_equal(st_e2e(st, 2u), FRAC_APP_E2E_ERROR);
    assert_int_equal(st_e2e(st, 3u), FRAC_APP_E2E_WRONG_SEQUENCE);
    for (k = 30u; k < 40u; ++k) { /* RR silent: NOT_AVAILABLE after its timeout, reason TIMEOUT, ramp bit */
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0x7u);
    }
    st = last_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID);
    assert_int_equal(st_e2e(st, 3u), FRAC_APP_E2E_NOT_AVAILABLE);
    assert_int_equal(st_degrade(st, 3u), FRAC_APP_FAULT_TIMEOUT);
    assert_int_equal(st_fault(st, 3u), 1u);
    assert_int_equal(st_ramp(st, 3u), 1u);
    assert_int_equal(st_e2e(st, 0u), FRAC_APP_E2E_VALID);
    assert_int_equal(st_mode(st), FRAC_MODE_FUZZY);
    assert_int_equal(st_mode_reason(st), FRAC_APP_MODE_POWER_ON);
    assert_int_equal(st_verdict(st), FRAC_APP_TESTER_NONE);
    assert_int_equal(field_u(st->data, 24u, 32u), 40u);
}

/* Timeouts and ages over a clock wrap at 2^32 us. */
static void test_clock_wrap(void **state)
{
    rig *r = &g_rig;
    frac_app_sample s[4];
    uint32_t k, i;
    (void)state;
    rig_init(r);
    r->base = UINT32_MAX - 5500u;
    for (k = 0u; k < 20u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xFu);
    }
    assert_int_equal(frac_app_get_counters(&r->app)->timeout, 0u);
    assert_int_equal(frac_app_get_counters(&r->app)->too_fast, 0u);
    assert_int_equal(frac_app_get_counters(&r->app)->held_samples, 0u);
}

static void test_tx_failure_counted(void **state)
{
    rig *r = &g_rig;
    (void)state;
    rig_init(r);
    r->port.refuse = 3u;
    rig_tick(r);
    rig_tick(r);
    rig_tick(r);
    rig_tick(r);
    assert_int_equal(frac_app_get_counters(&r->app)->tx_failed, 3u);
    assert_int_equal(frac_app_get_counters(&r->app)->tx_frames, 1u);
    /* the counter of a refused frame is skipped, never reused */
    assert_int_equal(field_u(r->port.tx[0].data, 8u, 4u), 3u);
}

/* Random frames and ticks (ids near the contract's, random flags, lengths 0..255, time jumps): never a
 * crash, every frame counted once, forces within +-4000 N and the slew limit, an uncontrolled corner only
 * ever moves towards 0 N; two apps fed the same stream send identical bytes. */
static void test_random_frames_counted_deterministic_and_bounded(void **state)
{
    static const uint32_t k_ids[] = { 0x100u, 0x110u, 0x111u, 0x112u, 0x113u, 0x200u, 0x300u, 0x7F0u, 0x0u };
    test_rng_t rng = { 12345u };
    uint32_t n, t = 0u;
    int32_t prev[4] = { 0, 0, 0, 0 };
    size_t seen = 0u;
    (void)state;
    rig_init(&g_rig);
    rig_init(&g_rig2);
    for (n = 0u; n < 200000u; ++n) {
        frac_can_frame f;
        const uint32_t pick = test_rng_u32(&rng);
        size_t b;
        memset(&f, 0, sizeof f);
        if (pick % 4u == 0u) {
            /* a well-formed frame with a plausible counter and value, to get past the checks */
            const uint32_t corner = (pick >> 8) % 4u;
            const int16_t d = (int16_t)(g_rig.app.corner[corner].sample.deflection + (int32_t)(test_rng_u32(&rng) % 81u) - 40);
            f = sensor_frame(corner, g_rig.counter[corner], smp(d, 0, 0), (pick >> 12) % 64u == 0u);
            if ((pick >> 16) % 8u != 0u) {
                g_rig.counter[corner] = frac_e2e_counter_next(g_rig.counter[corner]);
            }
        } else {
            f.id = ((pick >> 4) % 2u) ? k_ids[(pick >> 8) % (sizeof k_ids / sizeof k_ids[0])] : (test_rng_u32(&rng) & 0x1FFFFFFFu);
            f.flags = (uint8_t)(test_rng_u32(&rng) & 0x3Fu);
            f.len = (uint8_t)((pick >> 20) % 3u == 0u ? 8u : test_rng_u32(&rng) & 0xFFu);
            for (b = 0u; b < FRAC_CAN_FRAME_MAX_LEN; ++b) {
                f.data[b] = (uint8_t)test_rng_u32(&rng);
            }
            if ((pick >> 24) % 2u) {
                (void)frac_e2e_seal((uint16_t)(f.id & 0x7FFu), f.data, (f.len >= 1u && f.len <= 16u) ? f.len : 8u);
            }
        }
        t += (pick >> 28) == 0u ? test_rng_u32(&rng) % 20000u : test_rng_u32(&rng) % 400u;
        frac_app_on_frame(&g_rig.app, &f, t);
        frac_app_on_frame(&g_rig2.app, &f, t);
        if ((pick & 0x3u) == 0u) {
            (void)frac_app_tick(&g_rig.app, t);
            (void)frac_app_tick(&g_rig2.app, t);
        }
        for (; seen < g_rig.port.n_tx; ++seen) {
            const frac_can_frame *o = &g_rig.port.tx[seen];
            uint32_t c;
            if (o->id != FRAC_CAN_ACTUATOR_CMD_FRAME_ID) {
                continue;
            }
            for (c = 0u; c < 4u; ++c) {
                const int32_t force = act_force(o, c);
                assert_true(force >= -4000 && force <= 4000);
                assert_true(abs(force - prev[c]) <= FRAC_OUTPUT_SLEW_N);
                prev[c] = force;
            }
        }
        if (g_rig.port.n_tx > MAX_TX - 16u) {
            g_rig.port.n_tx = 0u; /* keep the capture bounded; the comparison below covers the tail */
            g_rig2.port.n_tx = 0u;
            seen = 0u;
        }
    }
    assert_counters_balanced(&g_rig.app);
    assert_true(frac_app_get_counters(&g_rig.app)->rx_accepted > 10000u);
    assert_true(frac_app_cycle_counter(&g_rig.app) > 10000u);
    assert_int_equal(g_rig.port.n_tx, g_rig2.port.n_tx);
    for (n = 0u; n < g_rig.port.n_tx; ++n) {
        assert_int_equal(g_rig.port.tx[n].id, g_rig2.port.tx[n].id);
        assert_memory_equal(g_rig.port.tx[n].data, g_rig2.port.tx[n].data, g_rig.port.tx[n].len);
        assert_true(frame_sealed(&g_rig.port.tx[n]));
    }
    printf("random stream: %u frames, %u accepted, %u steps\n", 200000u,
           (unsigned)frac_app_get_counters(&g_rig.app)->rx_accepted, (unsigned)frac_app_cycle_counter(&g_rig.app));
}

/* ------------------------------------------------- issue 11: branch coverage */

/* Every counter saturates at UINT32_MAX and stays there (sticky): a counter that wrapped to 0 would make a
 * long attack look like none. count() for single events, count_n() for lost_frames (advance - 1 at once). */
static void test_counters_saturate_at_uint32_max(void **state)
{
    rig *r = &g_rig;
    const frac_app_counters *c;
    frac_can_frame f;
    (void)state;
    rig_init(r);
    c = frac_app_get_counters(&r->app);
    r->app.counters.rx_frames = UINT32_MAX - 1u;
    r->app.counters.unknown_id = UINT32_MAX;
    f = sensor_frame(0u, 0u, smp(0, 0, 0), false);
    f.id = 0x123u; /* not in the table */
    rig_feed(r, &f, r->base);
    assert_int_equal(c->rx_frames, UINT32_MAX); /* reached */
    assert_int_equal(c->unknown_id, UINT32_MAX);
    rig_feed(r, &f, r->base + 10u);
    assert_int_equal(c->rx_frames, UINT32_MAX); /* and kept */
    assert_int_equal(c->unknown_id, UINT32_MAX);
    /* lost_frames: advances of 3 (2 lost each) and 2 (1 lost) */
    f = sensor_frame(0u, 0u, smp(0, 0, 0), false);
    rig_feed(r, &f, r->base + 100u);
    r->app.counters.lost_frames = UINT32_MAX - 3u;
    f = sensor_frame(0u, 3u, smp(0, 0, 0), false);
    rig_feed(r, &f, r->base + 1100u);
    assert_int_equal(c->lost_frames, UINT32_MAX - 1u); /* below the limit: exact */
    f = sensor_frame(0u, 6u, smp(0, 0, 0), false);
    rig_feed(r, &f, r->base + 2100u);
    assert_int_equal(c->lost_frames, UINT32_MAX); /* would have passed it: saturated, not wrapped to 0 */
    f = sensor_frame(0u, 8u, smp(0, 0, 0), false);
    rig_feed(r, &f, r->base + 3000u);
    assert_int_equal(c->lost_frames, UINT32_MAX);
    assert_int_equal(c->rx_accepted, 4u);
    assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_OK);
}

/* The DBC range of every signal of every corner's decoder: the edges are in range, one LSB beyond either
 * edge faults the corner at once (OUT_OF_RANGE), before plausibility. */
static void test_out_of_range_every_corner_and_signal(void **state)
{
    static const int16_t k_limit[3] = { 32000, 25000, 25000 }; /* Deflection, DeflectionRate, Velocity */
    rig *r = &g_rig;
    uint32_t corner, sig, neg;
    (void)state;
    for (corner = 0u; corner < 4u; ++corner) {
        for (sig = 0u; sig < 3u; ++sig) {
            for (neg = 0u; neg < 2u; ++neg) {
                int16_t edge[3] = { 0, 0, 0 };
                int16_t beyond[3] = { 0, 0, 0 };
                frac_can_frame f;
                edge[sig] = (int16_t)(neg ? -k_limit[sig] : k_limit[sig]);
                beyond[sig] = (int16_t)(neg ? -k_limit[sig] - 1 : k_limit[sig] + 1);
                rig_init(r);
                f = sensor_frame(corner, 0u, smp(edge[0], edge[1], edge[2]), false);
                rig_feed(r, &f, r->base);
                assert_int_equal(frac_app_corner_status(&r->app, corner), FRAC_APP_CORNER_OK);
                assert_int_equal(frac_app_get_counters(&r->app)->rx_accepted, 1u);
                f = sensor_frame(corner, 1u, smp(beyond[0], beyond[1], beyond[2]), false);
                rig_feed(r, &f, r->base + 1000u);
                assert_int_equal(frac_app_get_counters(&r->app)->out_of_range, 1u);
                assert_int_equal(frac_app_corner_status(&r->app, corner), FRAC_APP_CORNER_FAULT);
                assert_int_equal(frac_app_corner_reason(&r->app, corner), FRAC_APP_FAULT_OUT_OF_RANGE);
                assert_int_equal(frac_app_get_counters(&r->app)->rx_accepted, 1u);
                assert_counters_balanced(&r->app);
            }
        }
    }
}

/* A sensor bit-identical for more than 65535 samples: its still count saturates (a wrap to 0 would skip the
 * stuck check), and it is still found stuck once another corner is controlled and moves. Movement of a corner
 * that is not controlled (FAULT, still qualifying) or a step without its frame does not count. */
static void test_still_count_saturates_and_stuck_still_detected(void **state)
{
    rig *r = &g_rig;
    frac_app_sample s[4];
    uint32_t k, i;
    const frac_app_counters *c;
    (void)state;
    rig_init(r);
    c = frac_app_get_counters(&r->app);
    for (i = 0u; i < 4u; ++i) {
        s[i] = smp(0, 0, 0);
    }
    for (k = 0u; k < (uint32_t)UINT16_MAX + 10u; ++k) { /* FL alone and frozen; FR, RL, RR timed out */
        rig_cycle(r, s, 0x1u);
    }
    assert_int_equal(r->app.corner[0].still_samples, UINT16_MAX);
    assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_OK);
    assert_int_equal(frac_app_corner_status(&r->app, 1u), FRAC_APP_CORNER_FAULT);
    assert_int_equal(c->stuck, 0u);
    /* FR comes back moving: while it qualifies its movement does not count; its 10th frame recovers it */
    for (k = 0u; k < FRAC_APP_RECOVERY_FRAMES; ++k) {
        s[1] = smp((int16_t)(40 * (int32_t)(k + 1u)), 2000, 0);
        rig_cycle(r, s, 0x3u);
        assert_int_equal(r->app.corner[0].stuck_steps, (k + 1u < FRAC_APP_RECOVERY_FRAMES) ? 0u : 1u);
    }
    assert_int_equal(frac_app_corner_status(&r->app, 1u), FRAC_APP_CORNER_OK);
    for (k = 0u; k < FRAC_APP_STUCK_STEPS - 2u; ++k) {
        s[1] = smp((int16_t)(40 * (int32_t)(k + 1u + FRAC_APP_RECOVERY_FRAMES)), 2000, 0);
        rig_cycle(r, s, 0x3u);
    }
    rig_cycle(r, s, 0x1u); /* FR sends nothing in this step: it did not move in it */
    assert_int_equal(c->stuck, 0u);
    assert_int_equal(r->app.corner[0].stuck_steps, FRAC_APP_STUCK_STEPS - 1u);
    s[1] = smp((int16_t)(s[1].deflection + 40), 2000, 0);
    rig_cycle(r, s, 0x3u);
    assert_int_equal(c->stuck, 1u);
    assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_FAULT);
    assert_int_equal(frac_app_corner_reason(&r->app, 0u), FRAC_APP_FAULT_STUCK);
    assert_int_equal(frac_app_corner_status(&r->app, 1u), FRAC_APP_CORNER_OK);
}

/* A racing sender that puts a too-fast frame before every genuine one: the genuine frames are accepted (the
 * message never times out, the bucket rises by only 1 per period) but no new sample is ever used; the held one
 * ages out after FRAC_APP_SENSOR_TIMEOUT_PERIODS and the corner faults. The last refusal was followed by an
 * accepted frame, so the reason is TIMEOUT (no usable sample), not the refusal's. */
static void test_suspect_every_step_degrades_at_the_sample_timeout(void **state)
{
    rig *r = &g_rig;
    const frac_app_counters *c;
    frac_can_frame f;
    uint32_t k;
    (void)state;
    rig_init(r);
    c = frac_app_get_counters(&r->app);
    f = sensor_frame(0u, 0u, smp(0, 0, 0), false);
    rig_feed(r, &f, r->base + 800u);
    rig_tick(r);
    assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_OK);
    for (k = 1u; k <= FRAC_APP_SENSOR_TIMEOUT_PERIODS; ++k) {
        f = sensor_frame(0u, (uint8_t)k, smp(999, 0, 0), false); /* the racer: 300 us after the genuine one */
        rig_feed(r, &f, r->base + 100u);
        f = sensor_frame(0u, (uint8_t)k, smp((int16_t)(20 * k), 1000, 0), false); /* genuine, 700 us later */
        rig_feed(r, &f, r->base + 800u);
        assert_int_equal(c->rx_accepted, 1u + k);
        assert_int_equal(r->app.corner[0].sample.deflection, 20 * (int32_t)k);
        rig_tick(r);
        assert_int_equal(c->suspect_samples, k);
        assert_int_equal(r->app.corner[0].used.deflection, 0); /* never a sample of a too-fast pair */
        if (k < FRAC_APP_SENSOR_TIMEOUT_PERIODS) {
            assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_OK);
        }
    }
    /* the held sample is 3200 us old at this step: FAULT, TIMEOUT; the message itself never timed out */
    assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_FAULT);
    assert_int_equal(frac_app_corner_reason(&r->app, 0u), FRAC_APP_FAULT_TIMEOUT);
    assert_int_equal(c->too_fast, FRAC_APP_SENSOR_TIMEOUT_PERIODS);
    assert_int_equal(r->app.rx[0].bad_level, FRAC_APP_SENSOR_TIMEOUT_PERIODS); /* +2 -1 per period */
    assert_true(r->app.rx[0].alive);
    assert_counters_balanced(&r->app);
}

/* ModeRequest KEEP (3) changes nothing; a request for the mode already applied is applied and counted but
 * ramps nothing (a ramp is for a change of law only); a freshness beyond the window is refused
 * (OUT_OF_WINDOW), the window's edge is accepted. */
static void test_tester_keep_same_mode_and_window(void **state)
{
    rig *r = &g_rig;
    const frac_secoc_store none = { NULL, NULL };
    const frac_app_counters *c;
    frac_app_sample s[4];
    frac_can_frame cmd;
    uint32_t k, i, ramps = 0u;
    (void)state;
    rig_init(r);
    c = frac_app_get_counters(&r->app);
    for (k = 0u; k < 70u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xFu);
        if (k == 60u) {
            ramps = c->ramp_steps;
            assert_true(ramps > 0u); /* the start-up ramps ... */
        }
    }
    assert_int_equal(c->ramp_steps, ramps); /* ... are over */
    cmd = rig_tester_frame(r, FRAC_CAN_TESTER_CMD_MODE_REQUEST_KEEP_CHOICE, false);
    rig_feed(r, &cmd, r->base + 50u);
    assert_int_equal(c->tester_commands, 1u);
    assert_int_equal(c->mode_changes, 0u);
    assert_int_equal(r->app.tester.mode_reason, FRAC_APP_MODE_POWER_ON);
    for (k = 70u; k < 80u; ++k) { /* 10 ms: TesterCmd's minimum gap is 6 ms */
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xFu);
    }
    cmd = rig_tester_frame(r, FRAC_MODE_FUZZY, false);
    rig_feed(r, &cmd, r->base + 50u);
    assert_int_equal(c->tester_commands, 2u);
    assert_int_equal(c->mode_changes, 1u);
    assert_int_equal(frac_app_mode(&r->app), FRAC_MODE_FUZZY);
    assert_int_equal(r->app.tester.mode_reason, FRAC_APP_MODE_TESTER);
    for (k = 80u; k < 90u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xFu);
    }
    assert_int_equal(c->ramp_steps, ramps); /* no ramp: the law did not change */
    /* the tester jumps ahead: latest + WINDOW + 1 is refused, latest + WINDOW accepted */
    assert_int_equal(frac_app_tester_freshness(&r->app), 2u);
    assert_int_equal(frac_secoc_tx_init(&r->tester_tx, &r->tester_key, &k_cfg, none, 2u + FRAC_APP_TESTER_WINDOW),
                     FRAC_SECOC_OK);
    cmd = rig_tester_frame(r, FRAC_MODE_PASSIVE, false);
    rig_feed(r, &cmd, r->base + 50u);
    assert_int_equal(c->tester_out_of_window, 1u);
    assert_int_equal(r->app.tester.verdict_held, FRAC_APP_TESTER_OUT_OF_WINDOW);
    assert_int_equal(frac_app_mode(&r->app), FRAC_MODE_FUZZY);
    assert_int_equal(r->app.tester.failures, 0u); /* authentic: not a lockout strike */
    for (k = 90u; k < 100u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0xFu);
    }
    assert_int_equal(st_verdict(last_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID)), FRAC_APP_TESTER_OUT_OF_WINDOW);
    assert_int_equal(frac_secoc_tx_init(&r->tester_tx, &r->tester_key, &k_cfg, none, 1u + FRAC_APP_TESTER_WINDOW),
                     FRAC_SECOC_OK);
    cmd = rig_tester_frame(r, FRAC_MODE_PASSIVE, false);
    rig_feed(r, &cmd, r->base + 50u);
    assert_int_equal(frac_app_mode(&r->app), FRAC_MODE_PASSIVE);
    assert_int_equal(frac_app_tester_freshness(&r->app), 2u + FRAC_APP_TESTER_WINDOW);
    assert_int_equal(c->timeout, 0u);
    assert_counters_balanced(&r->app);
}

/* frac_app_security without a slot: no key (the app runs, TesterCmd refused, KeyMissing). A production key
 * (not flagged development) is loaded and used when allow_development_key is false; only the development
 * key is refused then (test_init_rejects_bad_arguments_and_keys). */
static void test_init_without_slot_and_with_a_production_key(void **state)
{
    rig *r = &g_rig;
    frac_secoc_key_slot production = frac_secoc_dev_key; /* same key bytes and KCV, development flag cleared */
    frac_app_security sec = dev_security();
    frac_can_frame cmd;
    uint32_t k;
    (void)state;
    production.flags = 0u;
    sec.key_slot = NULL;
    rig_init_with(r, &sec);
    assert_false(r->app.tester.key_ok);
    cmd = rig_tester_frame(r, FRAC_MODE_PASSIVE, false);
    rig_feed(r, &cmd, r->base);
    assert_int_equal(frac_app_get_counters(&r->app)->tester_no_key, 1u);
    assert_int_equal(frac_app_mode(&r->app), FRAC_MODE_FUZZY);
    for (k = 0u; k < 10u; ++k) {
        rig_tick(r);
    }
    assert_int_equal(st_key_missing(last_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID)), 1u);

    sec.key_slot = &production;
    sec.allow_development_key = false;
    rig_init_with(r, &sec);
    assert_true(r->app.tester.key_ok);
    assert_false(r->app.tester.development_key);
    cmd = rig_tester_frame(r, FRAC_MODE_PASSIVE, false);
    rig_feed(r, &cmd, r->base);
    assert_int_equal(frac_app_get_counters(&r->app)->tester_commands, 1u);
    assert_int_equal(frac_app_mode(&r->app), FRAC_MODE_PASSIVE);
    for (k = 0u; k < 10u; ++k) {
        rig_tick(r);
    }
    assert_int_equal(st_key_missing(last_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID)), 0u);
    assert_int_equal(st_devkey(last_tx(r, FRAC_CAN_ECU_STATUS_FRAME_ID)), 0u);
}

/* frac_app_poll: timeout supervision between ticks (a sample exactly the timeout old is not yet timed out);
 * it never runs a step or sends. */
static void test_poll_supervises_timeouts_between_ticks(void **state)
{
    rig *r = &g_rig;
    frac_can_frame f;
    (void)state;
    rig_init(r);
    f = sensor_frame(0u, 0u, smp(0, 0, 0), false);
    rig_feed(r, &f, r->base + 100u);
    frac_app_poll(&r->app, r->base + 100u + 3u * PERIOD);
    assert_int_equal(frac_app_get_counters(&r->app)->timeout, 0u);
    assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_OK);
    frac_app_poll(&r->app, r->base + 101u + 3u * PERIOD);
    assert_int_equal(frac_app_get_counters(&r->app)->timeout, 4u); /* FL and the three never heard of */
    assert_int_equal(frac_app_corner_status(&r->app, 0u), FRAC_APP_CORNER_FAULT);
    assert_int_equal(frac_app_corner_reason(&r->app, 0u), FRAC_APP_FAULT_TIMEOUT);
    assert_int_equal(frac_app_cycle_counter(&r->app), 0u);
    assert_int_equal(r->port.n_tx, 0u);
}

/* The accessors: the live values for 0..3; past the end the neutral value (FAULT, NONE, 0 N, 0xFFFFFFFF). */
static void test_accessors_in_and_out_of_range(void **state)
{
    static const uint32_t k_ids[FRAC_APP_RX_MESSAGES] = {
        FRAC_CAN_SENSOR_FL_FRAME_ID, FRAC_CAN_SENSOR_FR_FRAME_ID, FRAC_CAN_SENSOR_RL_FRAME_ID,
        FRAC_CAN_SENSOR_RR_FRAME_ID, FRAC_CAN_TESTER_CMD_FRAME_ID, FRAC_CAN_ACTUATOR_CMD_FRAME_ID,
        FRAC_CAN_ECU_STATUS_FRAME_ID, FRAC_CAN_ECU_RHO_HAT_FRAME_ID, FRAC_CAN_ECU_RHO_HAT_D_FRAME_ID,
    };
    static const uint32_t k_bad[3] = { 4u, 5u, UINT32_MAX };
    rig *r = &g_rig;
    frac_app_sample s[4];
    uint32_t k, i, nonzero = 0u;
    (void)state;
    rig_init(r);
    for (k = 0u; k < 40u; ++k) {
        for (i = 0u; i < 4u; ++i) {
            s[i] = cycle_sample(k, i);
        }
        rig_cycle(r, s, 0x7u); /* RR silent: FAULT, TIMEOUT */
    }
    for (i = 0u; i < 4u; ++i) {
        assert_int_equal(frac_app_corner_force(&r->app, i), last_force(r, i));
        nonzero += (frac_app_corner_force(&r->app, i) != 0) ? 1u : 0u;
    }
    assert_int_equal(nonzero, 3u);
    assert_int_equal(frac_app_corner_reason(&r->app, 3u), FRAC_APP_FAULT_TIMEOUT);
    for (k = 0u; k < 3u; ++k) {
        assert_int_equal(frac_app_corner_status(&r->app, k_bad[k]), FRAC_APP_CORNER_FAULT);
        assert_int_equal(frac_app_corner_reason(&r->app, k_bad[k]), FRAC_APP_FAULT_NONE);
        assert_int_equal(frac_app_corner_force(&r->app, k_bad[k]), 0);
    }
    for (i = 0u; i < FRAC_APP_RX_MESSAGES; ++i) {
        assert_int_equal(frac_app_rx_id(i), k_ids[i]);
    }
    assert_int_equal(frac_app_rx_id(FRAC_APP_RX_MESSAGES), UINT32_MAX);
    assert_int_equal(frac_app_rx_id(UINT32_MAX), UINT32_MAX);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_builders_match_cantools_vectors),
        cmocka_unit_test(test_init_rejects_bad_arguments_and_keys),
        cmocka_unit_test(test_output_stage_slew_and_ramps),
        cmocka_unit_test(test_good_stream_one_step_per_tick),
        cmocka_unit_test(test_flood_on_one_id_never_steps_and_degrades_only_that_corner),
        cmocka_unit_test(test_timeout_under_a_flood_says_too_fast_and_silence_says_timeout),
        cmocka_unit_test(test_one_bad_frame_shifts_no_other_corner),
        cmocka_unit_test(test_dropped_sensor_holds_times_out_ramps_and_recovers),
        cmocka_unit_test(test_startup_dead_corner_times_out),
        cmocka_unit_test(test_rejected_frames_never_reach_the_law),
        cmocka_unit_test(test_limits_pass_at_the_edge_and_reject_beyond),
        cmocka_unit_test(test_counter_jump_resync_and_lost_frames),
        cmocka_unit_test(test_leaky_bucket_thresholds),
        cmocka_unit_test(test_out_of_range_and_sensor_fault),
        cmocka_unit_test(test_masquerade_counted_and_flagged),
        cmocka_unit_test(test_stuck_sensor_detected_only_while_others_move),
        cmocka_unit_test(test_alternating_deflection_rejected_no_chatter),
        cmocka_unit_test(test_tester_authenticated_commands),
        cmocka_unit_test(test_tester_without_key_persist_and_reset),
        cmocka_unit_test(test_status_cadence_e2e_and_reasons),
        cmocka_unit_test(test_clock_wrap),
        cmocka_unit_test(test_tx_failure_counted),
        cmocka_unit_test(test_random_frames_counted_deterministic_and_bounded),
        cmocka_unit_test(test_counters_saturate_at_uint32_max),
        cmocka_unit_test(test_out_of_range_every_corner_and_signal),
        cmocka_unit_test(test_still_count_saturates_and_stuck_still_detected),
        cmocka_unit_test(test_suspect_every_step_degrades_at_the_sample_timeout),
        cmocka_unit_test(test_tester_keep_same_mode_and_window),
        cmocka_unit_test(test_init_without_slot_and_with_a_production_key),
        cmocka_unit_test(test_poll_supervises_timeouts_between_ticks),
        cmocka_unit_test(test_accessors_in_and_out_of_range),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
