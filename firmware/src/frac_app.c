/**
 * @file frac_app.c
 * @brief The FRAC ECU application (see frac_app.h and docs/ecu.md).
 *
 * Layout of this file:
 *   1. law adapter     - the only code that knows the law's API (frac_law.h)
 *   2. rx check table  - one const row per received ID
 *   3. supervision     - leaky bucket, corner faults, timeouts, rejections
 *   4. handlers        - sensor content and plausibility, TesterCmd authentication
 *   5. control step    - stuck check, law per controlled corner, output stage, transmit
 *   6. public API      - init, on_frame (THE check loop), poll, tick, accessors
 */
#include "frac_app.h"

#include <stddef.h>
#include <string.h>

#include "frac_can.h"
#include "frac_e2e.h"
#include "frac_fixed.h"
#include "frac_output.h"
#include "frac_secoc.h"

#define STD_ID_MASK 0x7FFu
#define SENSOR_PERIOD_US (FRAC_CAN_SENSOR_FL_CYCLE_TIME_MS * 1000u)
#define TESTER_GAP_US (FRAC_CAN_TESTER_CMD_MIN_GAP_MS * 1000u)
#define NO_CORNER 0xFFu
#define NO_FRAME 0xFFu       /* frac_app_corner.e2e_step before the first frame of a step */
#define RHO_RAW_MAX 8191u    /* 13-bit unsigned fields of EcuRhoHat / EcuRhoHatD */
#define MIN_GAP_US(period_us) ((period_us) * FRAC_APP_MIN_GAP_NUM / FRAC_APP_MIN_GAP_DEN)

enum { TX_ACTUATOR = 0, TX_STATUS = 1, TX_RHO = 2, TX_RHO_D = 3 };

static void count(uint32_t *counter)
{
    if (*counter != UINT32_MAX) {
        ++*counter;
    }
}

static void count_n(uint32_t *counter, uint32_t n)
{
    *counter = (UINT32_MAX - *counter < n) ? UINT32_MAX : *counter + n;
}

static int32_t abs32(int32_t v)
{
    return (v < 0) ? -v : v;
}

/* ======================================================================= */
/* 1. Law adapter                                                           */
/* ======================================================================= */
/* Everything the app needs from the law, in one place. */

typedef struct {
    int16_t force_raw;      /* N, ActuatorCmd raw */
    bool saturated;         /* the law's output clamp acted */
    uint16_t rho_hat_raw;   /* EcuRhoHat raw, 0.005 per LSB */
    uint16_t rho_hat_d_raw; /* EcuRhoHatD raw, 0.01 N per LSB */
} law_result;

/* round_half_up(q * num / 2^shift), clamped to 0..RHO_RAW_MAX (13-bit unsigned field). */
static uint16_t to_u13(int32_t q, int64_t num, uint32_t shift)
{
    const int64_t scaled = frac_shr_rnd_i64((int64_t)q * num, shift);
    if (scaled <= 0) {
        return 0u;
    }
    return (scaled >= (int64_t)RHO_RAW_MAX) ? (uint16_t)RHO_RAW_MAX : (uint16_t)scaled;
}

/* frac_controller_init leaves the law PASSIVE; the ECU starts in FRAC_FUZZY. */
static bool law_init(frac_controller *law, const frac_params *params)
{
    if (frac_controller_init(law, params) != FRAC_STATUS_OK) {
        return false;
    }
    return frac_controller_set_mode(law, FRAC_MODE_FUZZY) == FRAC_STATUS_OK;
}

static void law_set_mode(frac_controller *law, frac_mode_t mode)
{
    (void)frac_controller_set_mode(law, mode);
}

static void law_reset_adaptation(frac_controller *law)
{
    frac_controller_reset_adaptation(law);
}

/* Filters and adaptation of one corner back to their init values. */
static void law_reset_corner(frac_controller *law, uint32_t corner)
{
    frac_corner_init(&law->corner[corner], law->params, (uint8_t)corner);
}

static void law_step_corner(frac_controller *law, uint32_t corner, const frac_app_sample *s,
                            law_result *r)
{
    const frac_corner_input in = frac_input_from_raw(s->deflection, s->deflection_rate, s->velocity);
    const frac_corner *c = &law->corner[corner];
    frac_corner_output out;

    frac_corner_step(&law->corner[corner], law->params, law->mode, &in, &out);
    /* within +-FRAC_FORCE_RAW_MAX: the law clamps to F_max <= FRAC_FORCE_RAW_MAX (frac_params_check)
     * and frac_force_to_raw to the DBC range */
    r->force_raw = out.force_raw;
    r->saturated = out.saturated != 0u;
    /* rho_hat Q6.26 -> 0.005: q * 200 / 2^26 = q * 25 / 2^23; rho_d Q16.16 N -> 0.01 N: q * 25 / 2^14 */
    r->rho_hat_raw = to_u13(c->rho_hat, 25, FRAC_F_SIGMA - 3u);
    r->rho_hat_d_raw = to_u13(c->rho_d, 25, FRAC_F_N - 2u);
}

/* ======================================================================= */
/* 2. Receive checks: data, not code                                        */
/* ======================================================================= */

typedef struct {
    bool fault;        /* SensorFault bit */
    bool in_range;     /* every raw value inside the DBC's declared [min, max] */
    frac_app_sample sample;
} sensor_frame;

/* What a row supervises. */
typedef enum {
    RX_SENSOR = 0,  /* a corner's sensor: rate, E2E (CRC + counter), content, plausibility, bucket */
    RX_COMMAND = 1, /* TesterCmd: rate, CRC, reserved bits, then SecOC */
    RX_OWN = 2      /* one of the ECU's own transmit IDs: any frame is a masquerade */
} rx_kind;

struct rx_check;
/* Effect of a frame that passed the table's checks; returns true if accepted (counts its own rejections). */
typedef bool (*rx_handler)(frac_app *app, const struct rx_check *chk, const uint8_t *payload, uint32_t now_us);
/* Generated-codec unpack of one sensor message into the common layout; false if the unpack fails. */
typedef bool (*sensor_decoder)(const uint8_t *payload, size_t len, sensor_frame *out);

typedef struct rx_check {
    uint16_t id;             /* 11-bit CAN ID */
    uint8_t len;             /* payload bytes (DBC length) */
    uint8_t slot;            /* index into frac_app.rx: the row's own index */
    uint8_t corner;          /* FRAC_CORNER_*, or NO_CORNER */
    uint8_t kind;            /* rx_kind */
    uint32_t min_gap_us;     /* minimum inter-arrival (FRAC_APP_MIN_GAP_*); 0 = not supervised */
    uint32_t period_us;      /* nominal cycle (sensors); 0: spontaneous */
    uint8_t timeout_periods; /* silence > timeout_periods * period_us = timeout; 0 = not supervised */
    uint8_t max_delta;       /* largest accepted counter advance; 0 = counter not checked */
    uint8_t bad_limit;       /* leaky bucket limit; 0 = no bucket */
    const uint8_t *reserved; /* len bytes, 1 = bit must be 0 (generated from the DBC); NULL = none */
    rx_handler handler;
    sensor_decoder decode;   /* sensors only */
} rx_check;

static bool on_sensor(frac_app *app, const rx_check *chk, const uint8_t *payload, uint32_t now_us);
static bool on_tester(frac_app *app, const rx_check *chk, const uint8_t *payload, uint32_t now_us);

/* The unpack of the row's own length cannot fail (on_sensor checks the length first); the check stays, in
 * each decoder: zero-initialising the struct instead, to have one check in on_sensor, cost 56 bytes of M0+
 * flash per the 4 decoders, more than the ecu_app budget had left. */
#define DEFINE_SENSOR_DECODER(name, msg)                                                     \
    static bool name(const uint8_t *payload, size_t len, sensor_frame *out)                  \
    {                                                                                        \
        struct frac_can_##msg##_t m;                                                         \
        if (frac_can_##msg##_unpack(&m, payload, len) != 0) {                                \
            return false;                                                                    \
        }                                                                                    \
        out->fault = (m.sensor_fault != 0u);                                                 \
        out->in_range = frac_can_##msg##_deflection_is_in_range(m.deflection) &&             \
                        frac_can_##msg##_deflection_rate_is_in_range(m.deflection_rate) &&   \
                        frac_can_##msg##_velocity_is_in_range(m.velocity);                   \
        out->sample.deflection = m.deflection;                                               \
        out->sample.deflection_rate = m.deflection_rate;                                     \
        out->sample.velocity = m.velocity;                                                   \
        return true;                                                                         \
    }

DEFINE_SENSOR_DECODER(decode_sensor_fl, sensor_fl)
DEFINE_SENSOR_DECODER(decode_sensor_fr, sensor_fr)
DEFINE_SENSOR_DECODER(decode_sensor_rl, sensor_rl)
DEFINE_SENSOR_DECODER(decode_sensor_rr, sensor_rr)

/* Reserved-bit masks, one home: the DBC (generated into frac_can.h). */
static const uint8_t k_reserved_fl[FRAC_CAN_SENSOR_FL_LENGTH] = FRAC_CAN_SENSOR_FL_RESERVED_BITS;
static const uint8_t k_reserved_fr[FRAC_CAN_SENSOR_FR_LENGTH] = FRAC_CAN_SENSOR_FR_RESERVED_BITS;
static const uint8_t k_reserved_rl[FRAC_CAN_SENSOR_RL_LENGTH] = FRAC_CAN_SENSOR_RL_RESERVED_BITS;
static const uint8_t k_reserved_rr[FRAC_CAN_SENSOR_RR_LENGTH] = FRAC_CAN_SENSOR_RR_RESERVED_BITS;
static const uint8_t k_reserved_tester[FRAC_CAN_TESTER_CMD_LENGTH] = FRAC_CAN_TESTER_CMD_RESERVED_BITS;

/*
 * One row per received ID, keyed by its slot: the sensor frame of corner c is row c (slot = row =
 * corner, which frac_app.rx, frac_app.corner and control_step rely on), TesterCmd the row after
 * them, then the ECU's own transmit IDs (masquerade supervision).
 */
#define SENSOR_ROW(c, MSG, decoder, mask)                                                              \
    [c] = { .id = FRAC_CAN_##MSG##_FRAME_ID, .len = FRAC_CAN_##MSG##_LENGTH, .slot = (c), .corner = (c),  \
            .kind = RX_SENSOR, .min_gap_us = MIN_GAP_US(SENSOR_PERIOD_US), .period_us = SENSOR_PERIOD_US,  \
            .timeout_periods = FRAC_APP_SENSOR_TIMEOUT_PERIODS, .max_delta = FRAC_APP_SENSOR_MAX_DELTA,    \
            .bad_limit = FRAC_APP_BAD_LIMIT, .reserved = (mask), .handler = on_sensor, .decode = (decoder) }
#define OWN_ROW(i, MSG)                                                                                   \
    [FRAC_APP_RX_OWN_FIRST + (i)] = { .id = FRAC_CAN_##MSG##_FRAME_ID, .len = FRAC_CAN_##MSG##_LENGTH,      \
                                      .slot = FRAC_APP_RX_OWN_FIRST + (i), .corner = NO_CORNER, .kind = RX_OWN, \
                                      .min_gap_us = 0u, .period_us = 0u, .timeout_periods = 0u, .max_delta = 0u, \
                                      .bad_limit = 0u, .reserved = NULL, .handler = NULL, .decode = NULL }

static const rx_check k_rx_checks[FRAC_APP_RX_MESSAGES] = {
    SENSOR_ROW(FRAC_CORNER_FL, SENSOR_FL, decode_sensor_fl, k_reserved_fl),
    SENSOR_ROW(FRAC_CORNER_FR, SENSOR_FR, decode_sensor_fr, k_reserved_fr),
    SENSOR_ROW(FRAC_CORNER_RL, SENSOR_RL, decode_sensor_rl, k_reserved_rl),
    SENSOR_ROW(FRAC_CORNER_RR, SENSOR_RR, decode_sensor_rr, k_reserved_rr),
    /* spontaneous: no timeout, no counter window (the SecOC freshness decides what is new), no bucket */
    [FRAC_APP_RX_TESTER] = { .id = FRAC_CAN_TESTER_CMD_FRAME_ID, .len = FRAC_CAN_TESTER_CMD_LENGTH,
                             .slot = FRAC_APP_RX_TESTER, .corner = NO_CORNER, .kind = RX_COMMAND,
                             .min_gap_us = MIN_GAP_US(TESTER_GAP_US), .period_us = 0u, .timeout_periods = 0u,
                             .max_delta = 0u, .bad_limit = 0u, .reserved = k_reserved_tester,
                             .handler = on_tester, .decode = NULL },
    OWN_ROW(TX_ACTUATOR, ACTUATOR_CMD),
    OWN_ROW(TX_STATUS, ECU_STATUS),
    OWN_ROW(TX_RHO, ECU_RHO_HAT),
    OWN_ROW(TX_RHO_D, ECU_RHO_HAT_D),
};
FRAC_STATIC_ASSERT(sizeof k_rx_checks / sizeof k_rx_checks[0] == FRAC_APP_RX_MESSAGES, one_rx_row_per_message);
FRAC_STATIC_ASSERT(FRAC_APP_RX_TESTER == FRAC_N_CORNERS, sensor_rows_come_first);
FRAC_STATIC_ASSERT(FRAC_CAN_TESTER_CMD_LENGTH == FRAC_APP_TESTER_MAC_FIRST + FRAC_APP_TESTER_MAC_BITS / 8u,
                   tester_mac_ends_the_frame);

/* The TesterCmd SecOC configuration (docs/security.md 1.3): both ends use the same. */
static const frac_secoc_config k_tester_secoc = {
    FRAC_APP_TESTER_MAC_BITS, FRAC_APP_TESTER_FV_BITS, FRAC_APP_TESTER_WINDOW, FRAC_APP_TESTER_RESERVE
};

static const rx_check *find_check(uint32_t id)
{
    size_t i;
    for (i = 0u; i < sizeof k_rx_checks / sizeof k_rx_checks[0]; ++i) {
        if (k_rx_checks[i].id == id) {
            return &k_rx_checks[i];
        }
    }
    return NULL;
}

static uint32_t timeout_us(const rx_check *chk)
{
    return chk->period_us * (uint32_t)chk->timeout_periods;
}

static bool reserved_bits_set(const rx_check *chk, const uint8_t *payload)
{
    uint8_t any = 0u;
    size_t i;
    if (chk->reserved == NULL) {
        return false;
    }
    for (i = 0u; i < chk->len; ++i) {
        any = (uint8_t)(any | (payload[i] & chk->reserved[i]));
    }
    return any != 0u;
}

/* ======================================================================= */
/* 3. Supervision                                                           */
/* ======================================================================= */

static void corner_fault(frac_app *app, uint32_t corner, frac_app_fault_reason reason)
{
    frac_app_corner *c = &app->corner[corner];
    if (c->state != (uint8_t)FRAC_APP_CORNER_FAULT) {
        count(&app->counters.corner_faults);
        c->state = (uint8_t)FRAC_APP_CORNER_FAULT;
        frac_output_ramp(&c->out); /* to 0 N on a ramp, not a step */
    }
    c->reason = (uint8_t)reason;
    c->good_streak = 0u;
    c->fresh = false;
    c->has_sample = false;
    c->has_used = false;
    c->still_samples = 0u;
    c->stuck_steps = 0u;
}

static void note_e2e(frac_app_corner *c, frac_app_e2e_status status)
{
    if (c->e2e_step == NO_FRAME || (uint8_t)status > c->e2e_step) {
        c->e2e_step = (uint8_t)status;
    }
}

/* One more frame refused since the ID's last E2E-valid one (saturating: only ">= timeout_periods" matters). */
static void note_refused(frac_app_rx *rx)
{
    if (rx->refused < UINT8_MAX) {
        rx->refused = (uint8_t)(rx->refused + 1u);
    }
}

/*
 * A frame on a known ID failed a check: count it (one counter per frame), and for a sensor raise
 * the leaky bucket (the corner faults with `reason` at the limit) and note its E2E status; for
 * TesterCmd hold the verdict for EcuStatus.
 */
static void reject(frac_app *app, const rx_check *chk, uint32_t *counter, frac_app_e2e_status e2e,
                   frac_app_tester_verdict verdict, frac_app_fault_reason reason)
{
    frac_app_rx *rx = &app->rx[chk->slot];
    count(counter);
    note_refused(rx);
    if (chk->kind == (uint8_t)RX_COMMAND) {
        app->tester.verdict_held = (uint8_t)verdict;
        return;
    }
    if (chk->corner == NO_CORNER || chk->bad_limit == 0u) {
        return;
    }
    if (e2e != FRAC_APP_E2E_VALID) {
        note_e2e(&app->corner[chk->corner], e2e);
    }
    app->corner[chk->corner].rejected_reason = (uint8_t)reason;
    rx->bad_level = (uint8_t)((rx->bad_level + FRAC_APP_BAD_UP >= chk->bad_limit)
                                  ? chk->bad_limit
                                  : rx->bad_level + FRAC_APP_BAD_UP);
    if (rx->bad_level >= chk->bad_limit) {
        corner_fault(app, chk->corner, reason);
    } else if (app->corner[chk->corner].state == (uint8_t)FRAC_APP_CORNER_FAULT) {
        app->corner[chk->corner].good_streak = 0u; /* recovery needs CONSECUTIVE good frames */
    }
}

/* A sensor frame passed the E2E checks: the message is alive. */
static void rx_valid(frac_app *app, const rx_check *chk, uint32_t now_us)
{
    frac_app_rx *rx = &app->rx[chk->slot];
    size_t i;
    rx->alive = true;
    rx->last_valid_us = now_us;
    if (!app->grace_started) {
        /* Start-up: a corner never heard of gets one timeout from the first sensor frame of
         * any corner, then times out (counted, FAULT). */
        app->grace_started = true;
        for (i = 0u; i < FRAC_APP_RX_MESSAGES; ++i) {
            if (k_rx_checks[i].corner != NO_CORNER && !app->rx[i].alive) {
                app->rx[i].alive = true;
                app->rx[i].last_valid_us = now_us;
            }
        }
    }
    rx->refused = 0u;
}

/* The message has been silent (or sent only rejected frames) for its timeout. */
/*
 * No E2E-valid frame on the ID for its timeout. The corner's reason says which: TIMEOUT if the ID
 * went (nearly) silent; the refusal's reason (TOO_FAST for a flood, BAD_FRAMES, ...) if at least
 * timeout_periods frames arrived since the last valid one and every one was refused - a flood that
 * starves the genuine sensor is reported as the flood, not as a dead sensor. Either way it is counted
 * as a timeout.
 */
static void message_timed_out(frac_app *app, const rx_check *chk)
{
    frac_app_rx *rx = &app->rx[chk->slot];
    rx->alive = false;
    rx->e2e.synced = false; /* the first frame after the silence resynchronises */
    count(&app->counters.timeout);
    if (chk->corner != NO_CORNER) {
        const frac_app_corner *c = &app->corner[chk->corner];
        const bool refused_not_silent = rx->refused >= chk->timeout_periods &&
                                        c->rejected_reason != (uint8_t)FRAC_APP_FAULT_NONE;
        corner_fault(app, chk->corner,
                     refused_not_silent ? (frac_app_fault_reason)c->rejected_reason : FRAC_APP_FAULT_TIMEOUT);
    }
}

/* Timeouts (silence > timeout_periods * period_us of the caller's clock). */
static void supervise_timeouts(frac_app *app, uint32_t now_us)
{
    size_t i;
    for (i = 0u; i < FRAC_APP_RX_MESSAGES; ++i) {
        const rx_check *chk = &k_rx_checks[i];
        const frac_app_rx *rx = &app->rx[chk->slot];
        if (chk->timeout_periods != 0u && rx->alive &&
            (uint32_t)(now_us - rx->last_valid_us) > timeout_us(chk)) {
            message_timed_out(app, chk);
        }
    }
}

/* ======================================================================= */
/* 4. Handlers                                                              */
/* ======================================================================= */

/*
 * Plausibility of a sample against the corner's previous accepted one, `gap` counter periods
 * earlier: the step limits (FRAC_APP_PLAUS_STEP_*) scaled by the gap, and the deflection change
 * against the mean reported deflection rate. Returns the counter to raise, NULL if plausible.
 * Rate x time in deflection LSB: rate raw 1e-4 m/s x gap x 1e-3 s / 5e-6 m = rate x gap / 50, so the
 * trapezoid (r0 + r1) / 2 x gap / 50 = (r0 + r1) x gap / 100.
 */
static uint32_t *implausible(frac_app *app, const frac_app_sample *prev, const frac_app_sample *s, uint32_t gap)
{
    const int32_t n = (int32_t)gap;
    const int32_t d_change = (int32_t)s->deflection - (int32_t)prev->deflection;
    const int32_t predicted = ((int32_t)prev->deflection_rate + (int32_t)s->deflection_rate) * n / 100;
    if (abs32(d_change) > FRAC_APP_PLAUS_STEP_DEFLECTION * n ||
        abs32((int32_t)s->deflection_rate - (int32_t)prev->deflection_rate) > FRAC_APP_PLAUS_STEP_RATE * n ||
        abs32((int32_t)s->velocity - (int32_t)prev->velocity) > FRAC_APP_PLAUS_STEP_VELOCITY * n) {
        return &app->counters.implausible_step;
    }
    if (abs32(d_change - predicted) > FRAC_APP_PLAUS_RATE_TOLERANCE + abs32(predicted) / 4) {
        return &app->counters.implausible_rate;
    }
    return NULL;
}

static bool same_sample(const frac_app_sample *a, const frac_app_sample *b)
{
    return a->deflection == b->deflection && a->deflection_rate == b->deflection_rate && a->velocity == b->velocity;
}

static bool on_sensor(frac_app *app, const rx_check *chk, const uint8_t *payload, uint32_t now_us)
{
    frac_app_corner *c = &app->corner[chk->corner];
    frac_app_rx *rx = &app->rx[chk->slot];
    const uint8_t counter = (uint8_t)(payload[1] & 0x0Fu);
    sensor_frame sf;
    bool still;

    if (!chk->decode(payload, chk->len, &sf)) {
        reject(app, chk, &app->counters.wrong_length, FRAC_APP_E2E_ERROR, FRAC_APP_TESTER_NONE,
               FRAC_APP_FAULT_BAD_FRAMES); /* unreachable: length checked before */
        return false;
    }
    if (sf.fault) {
        count(&app->counters.sensor_fault);
        corner_fault(app, chk->corner, FRAC_APP_FAULT_SENSOR);
        return false;
    }
    if (!sf.in_range) {
        count(&app->counters.out_of_range);
        corner_fault(app, chk->corner, FRAC_APP_FAULT_OUT_OF_RANGE);
        return false;
    }
    if (c->has_sample) {
        uint32_t *why = implausible(app, &c->sample, &sf.sample, frac_e2e_counter_delta(c->sample_counter, counter));
        if (why != NULL) {
            reject(app, chk, why, FRAC_APP_E2E_VALID, FRAC_APP_TESTER_NONE, FRAC_APP_FAULT_IMPLAUSIBLE);
            return false;
        }
    }
    still = c->has_sample && same_sample(&c->sample, &sf.sample);
    c->moved = c->has_sample && abs32((int32_t)sf.sample.deflection - (int32_t)c->sample.deflection) >= FRAC_APP_STUCK_MOVE;
    if (still) {
        c->still_samples = (uint16_t)((c->still_samples == UINT16_MAX) ? UINT16_MAX : c->still_samples + 1u);
    } else {
        c->still_samples = 0u;
        c->stuck_steps = 0u;
    }
    c->sample = sf.sample;
    c->sample_counter = counter;
    c->rejected_reason = (uint8_t)FRAC_APP_FAULT_NONE;
    c->sample_us = now_us;
    c->has_sample = true;
    rx->bad_level = (uint8_t)((rx->bad_level > FRAC_APP_BAD_DOWN) ? rx->bad_level - FRAC_APP_BAD_DOWN : 0u);
    if (c->state == (uint8_t)FRAC_APP_CORNER_FAULT) {
        /* a corner faulted as stuck qualifies only with samples that change */
        c->good_streak = (c->reason == (uint8_t)FRAC_APP_FAULT_STUCK && still) ? 0u : (uint8_t)(c->good_streak + 1u);
        if (c->good_streak < FRAC_APP_RECOVERY_FRAMES) {
            return true; /* good, but the corner is still qualifying */
        }
        /* Recovered: restart the corner's law from its initial state, ramp back up. */
        law_reset_corner(&app->law, chk->corner);
        app->rho_hat_raw[chk->corner] = 0u;
        app->rho_hat_d_raw[chk->corner] = 0u;
        count(&app->counters.corner_recoveries);
        c->good_streak = 0u;
        c->has_used = false;
        frac_output_ramp(&c->out);
    } else if (c->state == (uint8_t)FRAC_APP_CORNER_INIT) {
        frac_output_ramp(&c->out);
    }
    c->state = (uint8_t)FRAC_APP_CORNER_OK;
    c->fresh = true;
    return true;
}

static void ramp_all(frac_app *app)
{
    uint32_t i;
    for (i = 0u; i < FRAC_N_CORNERS; ++i) {
        frac_output_ramp(&app->corner[i].out);
    }
}

static void apply_tester_command(frac_app *app, const struct frac_can_tester_cmd_t *m)
{
    count(&app->counters.tester_commands);
    if (m->mode_request != FRAC_CAN_TESTER_CMD_MODE_REQUEST_KEEP_CHOICE) {
        /* ModeRequest 0..2 are the law's FRAC_MODE_* values (frac_law.h) */
        if ((frac_mode_t)m->mode_request != app->law.mode) {
            ramp_all(app);
        }
        law_set_mode(&app->law, (frac_mode_t)m->mode_request);
        app->tester.mode_reason = (uint8_t)FRAC_APP_MODE_TESTER;
        count(&app->counters.mode_changes);
    }
    if (m->reset_adaptation != 0u) {
        law_reset_adaptation(&app->law);
        app->tester.reset_held = true;
        ramp_all(app);
        count(&app->counters.adaptation_resets);
    }
}

/* TesterCmd passed transport, rate, CRC and reserved bits: lockout, key, then SecOC (docs/security.md 3). */
static bool on_tester(frac_app *app, const rx_check *chk, const uint8_t *payload, uint32_t now_us)
{
    frac_app_tester *t = &app->tester;
    frac_app_counters *n = &app->counters;
    struct frac_can_tester_cmd_t m;
    frac_secoc_status verdict;

    if (t->locked_out && (uint32_t)(now_us - t->lockout_start_us) >= FRAC_APP_TESTER_LOCKOUT_US) {
        t->locked_out = false;
    }
    if (t->locked_out) {
        reject(app, chk, &n->tester_locked_out, FRAC_APP_E2E_VALID, FRAC_APP_TESTER_LOCKED_OUT, FRAC_APP_FAULT_NONE);
        return false;
    }
    if (!t->key_ok) {
        reject(app, chk, &n->tester_no_key, FRAC_APP_E2E_VALID, FRAC_APP_TESTER_NO_KEY, FRAC_APP_FAULT_NONE);
        return false;
    }
    if (frac_can_tester_cmd_unpack(&m, payload, chk->len) != 0) {
        reject(app, chk, &n->wrong_length, FRAC_APP_E2E_ERROR, FRAC_APP_TESTER_BAD_FRAME,
               FRAC_APP_FAULT_NONE); /* unreachable: length checked before */
        return false;
    }
    verdict = frac_secoc_rx_verify(&t->rx, (uint32_t)chk->id, &payload[FRAC_APP_TESTER_AUTH_FIRST],
                                   FRAC_APP_TESTER_AUTH_BYTES, (uint64_t)m.freshness,
                                   &payload[FRAC_APP_TESTER_MAC_FIRST]);
    if (verdict == FRAC_SECOC_ACCEPTED) {
        t->failures = 0u;
        t->verdict_held = (uint8_t)FRAC_APP_TESTER_ACCEPTED;
        apply_tester_command(app, &m);
        return true;
    }
    switch (verdict) {
    case FRAC_SECOC_REPLAY:
        reject(app, chk, &n->tester_replay, FRAC_APP_E2E_VALID, FRAC_APP_TESTER_REPLAY, FRAC_APP_FAULT_NONE);
        break;
    case FRAC_SECOC_STALE:
        reject(app, chk, &n->tester_stale, FRAC_APP_E2E_VALID, FRAC_APP_TESTER_STALE, FRAC_APP_FAULT_NONE);
        break;
    case FRAC_SECOC_OUT_OF_WINDOW:
        reject(app, chk, &n->tester_out_of_window, FRAC_APP_E2E_VALID, FRAC_APP_TESTER_OUT_OF_WINDOW,
               FRAC_APP_FAULT_NONE);
        break;
    case FRAC_SECOC_PERSIST_FAILED:
        reject(app, chk, &n->tester_persist_failed, FRAC_APP_E2E_VALID, FRAC_APP_TESTER_PERSIST_FAILED,
               FRAC_APP_FAULT_NONE);
        break;
    case FRAC_SECOC_NO_KEY:
    case FRAC_SECOC_BAD_CONFIG:
        reject(app, chk, &n->tester_no_key, FRAC_APP_E2E_VALID, FRAC_APP_TESTER_NO_KEY, FRAC_APP_FAULT_NONE);
        break;
    default: /* FRAC_SECOC_BAD_MAC (MALFORMED cannot occur: the field holds exactly fv_bits) */
        reject(app, chk, &n->tester_bad_mac, FRAC_APP_E2E_VALID, FRAC_APP_TESTER_BAD_MAC, FRAC_APP_FAULT_NONE);
        if (++t->failures >= FRAC_APP_TESTER_LOCKOUT_FAILURES) {
            t->failures = 0u;
            t->locked_out = true;
            t->lockout_start_us = now_us;
            count(&n->tester_lockouts);
        }
        break;
    }
    return false;
}

/* ======================================================================= */
/* 5. Control step and transmission                                         */
/* ======================================================================= */

static void transmit(frac_app *app, uint32_t id, const uint8_t *payload, uint8_t len)
{
    frac_can_frame f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.flags = (uint8_t)(FRAC_CAN_FLAG_FD | FRAC_CAN_FLAG_BRS);
    f.len = len;
    memcpy(f.data, payload, len);
    if (app->port.send(app->port.ctx, &f) == 0) {
        count(&app->counters.tx_frames);
    } else {
        count(&app->counters.tx_failed);
    }
}

/*
 * A generated pack's result `packed`: if it filled the whole frame, seal it with the CRC (counter already
 * packed), advance the counter, send. A pack into a buffer of exactly the frame length cannot fail; if it ever
 * did (a changed generator), nothing is sent rather than a partly packed buffer, and the counter is kept.
 */
static void send_packed(frac_app *app, uint32_t id, int packed, uint8_t *payload, uint8_t len, uint8_t *counter)
{
    if (packed != (int)len) {
        return;
    }
    (void)frac_e2e_seal((uint16_t)id, payload, len);
    *counter = frac_e2e_counter_next(*counter);
    transmit(app, id, payload, len);
}

static void send_actuator_cmd(frac_app *app)
{
    struct frac_can_actuator_cmd_t m;
    uint8_t buf[FRAC_CAN_ACTUATOR_CMD_LENGTH];
    int packed;
    (void)frac_can_actuator_cmd_init(&m);
    m.counter = app->tx_counter[TX_ACTUATOR];
    m.force_fl = app->corner[0].out.force;
    m.force_fr = app->corner[1].out.force;
    m.force_rl = app->corner[2].out.force;
    m.force_rr = app->corner[3].out.force;
    packed = frac_can_actuator_cmd_pack(buf, &m, sizeof buf);
    send_packed(app, FRAC_CAN_ACTUATOR_CMD_FRAME_ID, packed, buf, (uint8_t)sizeof buf, &app->tx_counter[TX_ACTUATOR]);
}

static uint8_t bit_of(uint8_t bits, uint32_t i)
{
    return (uint8_t)(((uint32_t)bits >> i) & 1u);
}

/* EcuStatus: mode and why, per-corner held bits, E2E and degradation, security state (docs/can-contract.md). */
static void send_ecu_status(frac_app *app)
{
    const frac_app_corner *c = app->corner;
    struct frac_can_ecu_status_t st;
    uint8_t buf[FRAC_CAN_ECU_STATUS_LENGTH];
    int packed;

    (void)frac_can_ecu_status_init(&st);
    st.counter = app->tx_counter[TX_STATUS];
    st.mode = (uint8_t)app->law.mode;
    st.masquerade = app->masquerade_held ? (uint8_t)1u : (uint8_t)0u;
    st.development_key = app->tester.development_key ? (uint8_t)1u : (uint8_t)0u;
    st.corner_fault_fl = bit_of(app->held_fault_bits, 0u);
    st.corner_fault_fr = bit_of(app->held_fault_bits, 1u);
    st.corner_fault_rl = bit_of(app->held_fault_bits, 2u);
    st.corner_fault_rr = bit_of(app->held_fault_bits, 3u);
    st.force_sat_fl = bit_of(app->held_sat_bits, 0u);
    st.force_sat_fr = bit_of(app->held_sat_bits, 1u);
    st.force_sat_rl = bit_of(app->held_sat_bits, 2u);
    st.force_sat_rr = bit_of(app->held_sat_bits, 3u);
    st.cycle_counter = app->cycle_counter;
    st.mode_reason = app->tester.mode_reason;
    st.adaptation_reset = app->tester.reset_held ? (uint8_t)1u : (uint8_t)0u;
    st.tester_verdict = app->tester.verdict_held;
    st.e2e_status_fl = c[0].e2e_held;
    st.e2e_status_fr = c[1].e2e_held;
    st.e2e_status_rl = c[2].e2e_held;
    st.e2e_status_rr = c[3].e2e_held;
    st.degrade_fl = c[0].held_reason;
    st.degrade_fr = c[1].held_reason;
    st.degrade_rl = c[2].held_reason;
    st.degrade_rr = c[3].held_reason;
    st.ramp_fl = bit_of(app->held_ramp_bits, 0u);
    st.ramp_fr = bit_of(app->held_ramp_bits, 1u);
    st.ramp_rl = bit_of(app->held_ramp_bits, 2u);
    st.ramp_rr = bit_of(app->held_ramp_bits, 3u);
    st.freshness_latest = (uint32_t)(frac_app_tester_freshness(app) & 0xFFFFFFu);
    st.tester_lockout = app->tester.locked_out ? (uint8_t)1u : (uint8_t)0u;
    st.key_missing = app->tester.key_ok ? (uint8_t)0u : (uint8_t)1u;
    packed = frac_can_ecu_status_pack(buf, &st, sizeof buf);
    send_packed(app, FRAC_CAN_ECU_STATUS_FRAME_ID, packed, buf, (uint8_t)sizeof buf, &app->tx_counter[TX_STATUS]);
}

static void send_status_frames(frac_app *app)
{
    struct frac_can_ecu_rho_hat_t rho;
    struct frac_can_ecu_rho_hat_d_t rhod;
    uint8_t buf[FRAC_CAN_ECU_RHO_HAT_LENGTH];
    int packed;
    uint32_t i;

    send_ecu_status(app);

    (void)frac_can_ecu_rho_hat_init(&rho);
    rho.counter = app->tx_counter[TX_RHO];
    rho.rho_hat_fl = app->rho_hat_raw[0];
    rho.rho_hat_fr = app->rho_hat_raw[1];
    rho.rho_hat_rl = app->rho_hat_raw[2];
    rho.rho_hat_rr = app->rho_hat_raw[3];
    packed = frac_can_ecu_rho_hat_pack(buf, &rho, sizeof buf);
    send_packed(app, FRAC_CAN_ECU_RHO_HAT_FRAME_ID, packed, buf, (uint8_t)sizeof buf, &app->tx_counter[TX_RHO]);

    (void)frac_can_ecu_rho_hat_d_init(&rhod);
    rhod.counter = app->tx_counter[TX_RHO_D];
    rhod.rho_hat_dfl = app->rho_hat_d_raw[0];
    rhod.rho_hat_dfr = app->rho_hat_d_raw[1];
    rhod.rho_hat_drl = app->rho_hat_d_raw[2];
    rhod.rho_hat_drr = app->rho_hat_d_raw[3];
    packed = frac_can_ecu_rho_hat_d_pack(buf, &rhod, sizeof buf);
    send_packed(app, FRAC_CAN_ECU_RHO_HAT_D_FRAME_ID, packed, buf, (uint8_t)sizeof buf, &app->tx_counter[TX_RHO_D]);

    app->held_fault_bits = 0u;
    app->held_sat_bits = 0u;
    app->held_ramp_bits = 0u;
    app->masquerade_held = false;
    app->tester.verdict_held = (uint8_t)FRAC_APP_TESTER_NONE;
    app->tester.reset_held = false;
    for (i = 0u; i < FRAC_N_CORNERS; ++i) {
        app->corner[i].e2e_held = (uint8_t)FRAC_APP_E2E_VALID;
        app->corner[i].held_reason = (uint8_t)FRAC_APP_FAULT_NONE;
    }
}

/* A controlled corner whose three values stayed bit-identical while another controlled corner moved. */
static void supervise_stuck(frac_app *app)
{
    uint32_t i, j;
    for (i = 0u; i < FRAC_N_CORNERS; ++i) {
        frac_app_corner *c = &app->corner[i];
        bool others_moved = false;
        if (c->state != (uint8_t)FRAC_APP_CORNER_OK || !c->fresh || c->still_samples == 0u) {
            continue;
        }
        for (j = 0u; j < FRAC_N_CORNERS; ++j) {
            const frac_app_corner *o = &app->corner[j];
            others_moved = others_moved || (j != i && o->state == (uint8_t)FRAC_APP_CORNER_OK && o->fresh && o->moved);
        }
        if (others_moved && ++c->stuck_steps >= FRAC_APP_STUCK_STEPS) {
            count(&app->counters.stuck);
            corner_fault(app, i, FRAC_APP_FAULT_STUCK);
        }
    }
}

/* The E2E status of the step: the worst of its frames, NO_NEW_DATA without one, NOT_AVAILABLE when timed out. */
static void close_e2e_step(frac_app *app, uint32_t corner)
{
    frac_app_corner *c = &app->corner[corner];
    uint8_t status = c->e2e_step;
    if (!app->rx[corner].alive) {
        status = (uint8_t)FRAC_APP_E2E_NOT_AVAILABLE;
    } else if (status == NO_FRAME) {
        status = (uint8_t)FRAC_APP_E2E_NO_NEW_DATA;
    }
    if (status > c->e2e_held) {
        c->e2e_held = status;
    }
    c->e2e_step = NO_FRAME;
}

/* The sample of this step: the new one unless a frame came too fast (then neither is trusted). */
static const frac_app_sample *step_sample(frac_app *app, frac_app_corner *c, uint32_t corner, uint32_t now_us)
{
    if (c->fresh && !c->suspect) {
        c->used = c->sample;
        c->used_us = c->sample_us;
        c->has_used = true;
    } else if (c->fresh) {
        count(&app->counters.suspect_samples);
    } else if (c->has_used) {
        count(&app->counters.held_samples);
    }
    if (!c->has_used || (uint32_t)(now_us - c->used_us) > timeout_us(&k_rx_checks[corner])) {
        return NULL;
    }
    return &c->used;
}

/* One control step: law for every controlled corner, output stage, ActuatorCmd, status frames. */
static void control_step(frac_app *app, uint32_t now_us)
{
    uint32_t i;
    supervise_timeouts(app, now_us);
    supervise_stuck(app);
    for (i = 0u; i < FRAC_N_CORNERS; ++i) {
        frac_app_corner *c = &app->corner[i];
        const uint8_t bit = (uint8_t)(1u << i);
        const frac_app_sample *s = NULL;
        int16_t target = 0;

        close_e2e_step(app, i);
        if (c->state == (uint8_t)FRAC_APP_CORNER_OK) {
            s = step_sample(app, c, i, now_us);
            if (s == NULL) {
                /* no usable sample for a timeout: the reason is why the newer frames were refused */
                corner_fault(app, i, (c->rejected_reason != (uint8_t)FRAC_APP_FAULT_NONE)
                                         ? (frac_app_fault_reason)c->rejected_reason : FRAC_APP_FAULT_TIMEOUT);
            }
        }
        if (s != NULL) {
            law_result r;
            law_step_corner(&app->law, i, s, &r);
            target = r.force_raw;
            app->rho_hat_raw[i] = r.rho_hat_raw;
            app->rho_hat_d_raw[i] = r.rho_hat_d_raw;
            if (r.saturated) {
                app->held_sat_bits = (uint8_t)(app->held_sat_bits | bit);
            }
        } else {
            /* safe output: the passive suspension, reached on a ramp */
            app->held_fault_bits = (uint8_t)(app->held_fault_bits | bit);
            c->held_reason = (c->state == (uint8_t)FRAC_APP_CORNER_INIT) ? (uint8_t)FRAC_APP_FAULT_NOT_STARTED : c->reason;
            count(&app->counters.faulted_outputs);
        }
        (void)frac_output_step(&c->out, target);
        if (c->out.limit == FRAC_OUTPUT_RAMPING) {
            app->held_ramp_bits = (uint8_t)(app->held_ramp_bits | bit);
            count(&app->counters.ramp_steps);
        } else if (c->out.limit == FRAC_OUTPUT_SLEWED) {
            count(&app->counters.slew_limited);
        }
        c->fresh = false;
        c->suspect = false;
        c->moved = false;
    }
    ++app->cycle_counter; /* modulo 2^32 by definition */
    count(&app->counters.ticks);
    send_actuator_cmd(app);
    if (app->cycle_counter % FRAC_APP_STATUS_EVERY == 0u) {
        send_status_frames(app);
    }
}

/* ======================================================================= */
/* 6. Public API                                                            */
/* ======================================================================= */

static void init_security(frac_app *app, const frac_app_security *security)
{
    frac_app_tester *t = &app->tester;
    if (security == NULL || security->key_slot == NULL ||
        frac_secoc_key_load(&t->key, security->key_slot) != FRAC_SECOC_OK) {
        return; /* no key: every TesterCmd refused */
    }
    t->development_key = frac_secoc_key_is_development(&t->key) != 0;
    if (t->development_key && !security->allow_development_key) {
        frac_secoc_key_wipe(&t->key);
        return;
    }
    t->key_ok = frac_secoc_rx_init(&t->rx, &t->key, &k_tester_secoc, security->store,
                                   security->restored_freshness) == FRAC_SECOC_OK;
}

bool frac_app_init(frac_app *app, const frac_params *params, const frac_port *port,
                   const frac_app_security *security)
{
    uint32_t i;
    if (app == NULL) {
        return false;
    }
    memset(app, 0, sizeof *app);
    if (params == NULL || port == NULL || port->send == NULL) {
        return false;
    }
    if (!law_init(&app->law, params)) {
        return false; /* params refused by the law (frac_params_check) */
    }
    for (i = 0u; i < FRAC_N_CORNERS; ++i) {
        frac_output_init(&app->corner[i].out);
        app->corner[i].e2e_step = NO_FRAME;
    }
    init_security(app, security);
    app->port = *port; /* last: a NULL send marks an inert app */
    return true;
}

void frac_app_on_frame(frac_app *app, const frac_can_frame *frame, uint32_t now_us)
{
    const rx_check *chk;
    frac_app_rx *rx;
    frac_app_counters *n;
    uint8_t previous_counter;

    if (app == NULL || app->port.send == NULL) {
        return;
    }
    n = &app->counters;
    count(&n->rx_frames);
    supervise_timeouts(app, now_us);
    if (frame == NULL) {
        count(&n->invalid_argument);
        return;
    }
    /* --- transport checks: the same for every message ----------------- */
    if ((frame->flags & FRAC_CAN_FLAG_ERR) != 0u) {
        count(&n->error_frame);
        return;
    }
    chk = ((frame->flags & FRAC_CAN_FLAG_EXT) != 0u || frame->id > STD_ID_MASK) ? NULL : find_check(frame->id);
    if (chk == NULL) {
        count(&n->unknown_id);
        return;
    }
    if (chk->kind == (uint8_t)RX_OWN) {
        count(&n->masquerade); /* the ECU never receives its own frames: another node sends our ID */
        app->masquerade_held = true;
        return;
    }
    if ((frame->flags & FRAC_CAN_FLAG_RTR) != 0u) {
        reject(app, chk, &n->remote, FRAC_APP_E2E_ERROR, FRAC_APP_TESTER_BAD_FRAME, FRAC_APP_FAULT_BAD_FRAMES);
        return;
    }
    if ((frame->flags & FRAC_CAN_FLAG_FD) == 0u) {
        reject(app, chk, &n->not_fd, FRAC_APP_E2E_ERROR, FRAC_APP_TESTER_BAD_FRAME, FRAC_APP_FAULT_BAD_FRAMES);
        return;
    }
    if (frame->len != chk->len) {
        reject(app, chk, &n->wrong_length, FRAC_APP_E2E_ERROR, FRAC_APP_TESTER_BAD_FRAME, FRAC_APP_FAULT_BAD_FRAMES);
        return;
    }
    /* --- rate: minimum inter-arrival, measured between ANY two frames on the ID --- */
    rx = &app->rx[chk->slot];
    if (chk->min_gap_us != 0u) {
        const bool too_fast = rx->arrived && (uint32_t)(now_us - rx->last_arrival_us) < chk->min_gap_us;
        rx->arrived = true;
        rx->last_arrival_us = now_us;
        if (too_fast) {
            if (chk->corner != NO_CORNER) {
                app->corner[chk->corner].suspect = true; /* two senders or a flood: trust neither frame */
            }
            reject(app, chk, &n->too_fast, FRAC_APP_E2E_VALID, FRAC_APP_TESTER_TOO_FAST, FRAC_APP_FAULT_TOO_FAST);
            return;
        }
    }
    /* --- E2E: CRC, reserved bits, counter (parameters from the table) --- */
    if (frac_e2e_frame_crc(chk->id, frame->data, chk->len) != frame->data[0]) {
        reject(app, chk, &n->bad_crc, FRAC_APP_E2E_ERROR, FRAC_APP_TESTER_BAD_CRC, FRAC_APP_FAULT_BAD_FRAMES);
        return;
    }
    if (reserved_bits_set(chk, frame->data)) {
        reject(app, chk, &n->reserved_bits, FRAC_APP_E2E_ERROR, FRAC_APP_TESTER_RESERVED_BITS,
               FRAC_APP_FAULT_BAD_FRAMES);
        return;
    }
    if (chk->max_delta != 0u) {
        previous_counter = rx->e2e.last_counter;
        switch (frac_e2e_check_counter(&rx->e2e, frame->data[1], chk->max_delta)) {
        case FRAC_E2E_OK:
            break;
        case FRAC_E2E_OK_LOST_FRAMES:
            count_n(&n->lost_frames, (uint32_t)frac_e2e_counter_delta(previous_counter, rx->e2e.last_counter) - 1u);
            break;
        case FRAC_E2E_REPEATED:
            reject(app, chk, &n->counter_repeated, FRAC_APP_E2E_REPEATED, FRAC_APP_TESTER_NONE,
                   FRAC_APP_FAULT_BAD_FRAMES);
            return;
        default: /* FRAC_E2E_WRONG_SEQUENCE */
            reject(app, chk, &n->counter_jump, FRAC_APP_E2E_WRONG_SEQUENCE, FRAC_APP_TESTER_NONE,
                   FRAC_APP_FAULT_BAD_FRAMES);
            return;
        }
    }
    if (chk->corner != NO_CORNER) {
        rx_valid(app, chk, now_us);
        note_e2e(&app->corner[chk->corner], FRAC_APP_E2E_VALID);
    }
    /* --- content checks and effect: the message's handler -------------- */
    if (chk->handler(app, chk, frame->data, now_us)) {
        count(&n->rx_accepted);
    }
}

void frac_app_poll(frac_app *app, uint32_t now_us)
{
    if (app == NULL || app->port.send == NULL) {
        return;
    }
    supervise_timeouts(app, now_us);
}

bool frac_app_tick(frac_app *app, uint32_t now_us)
{
    if (app == NULL || app->port.send == NULL) {
        return false;
    }
    control_step(app, now_us);
    return true;
}

const frac_app_counters *frac_app_get_counters(const frac_app *app)
{
    return &app->counters;
}

frac_app_corner_state frac_app_corner_status(const frac_app *app, uint32_t corner)
{
    return (corner < FRAC_N_CORNERS) ? (frac_app_corner_state)app->corner[corner].state : FRAC_APP_CORNER_FAULT;
}

frac_app_fault_reason frac_app_corner_reason(const frac_app *app, uint32_t corner)
{
    return (corner < FRAC_N_CORNERS) ? (frac_app_fault_reason)app->corner[corner].reason : FRAC_APP_FAULT_NONE;
}

int16_t frac_app_corner_force(const frac_app *app, uint32_t corner)
{
    return (corner < FRAC_N_CORNERS) ? app->corner[corner].out.force : (int16_t)0;
}

uint32_t frac_app_cycle_counter(const frac_app *app)
{
    return app->cycle_counter;
}

frac_mode_t frac_app_mode(const frac_app *app)
{
    return app->law.mode;
}

uint64_t frac_app_tester_freshness(const frac_app *app)
{
    return app->tester.key_ok ? frac_secoc_rx_latest(&app->tester.rx) : 0u;
}

uint32_t frac_app_rx_id(uint32_t index)
{
    return (index < FRAC_APP_RX_MESSAGES) ? (uint32_t)k_rx_checks[index].id : UINT32_MAX;
}
