/*
 * app_cycle.c - the ECU application on target: one control cycle = the four sensor frames of a
 * period received (frac_app_on_frame, each stamped with the port's clock) and the control step of
 * the ECU's own periodic tick (frac_app_tick, what SysTick runs on a production Cortex-M port:
 * docs/porting.md, "The ECU's tick"), which packs, seals and sends ActuatorCmd.
 *
 * Frames: the closed-loop road rows of suites/frac_target_vectors.c, packed here as SensorFL..RR
 * (dbc/frac.dbc: Crc, Counter, SensorFault, Deflection, DeflectionRate, Velocity; little endian)
 * and sealed with frac_e2e_seal.
 *
 * Cases (V lines: host twin = Cortex-M4 = M0+, bit for bit):
 *
 *   app_ramp, app_iso8608c   V <cycle> <ActuatorCmd Force FL FR RL RR> <Counter> <Crc> <frames sent so far>
 *       and the contract checked at every cycle: the forces in the transmitted frame equal those of
 *       frac_controller_step of the law alone on the same raw values passed through the output
 *       stage (ECU = SIL), one ActuatorCmd per tick plus the three status frames every
 *       FRAC_APP_STATUS_EVERY-th, no frame rejected.
 *   app_faults               V <cycle> <forces x4> <corner states x4> <reasons x4> <rejections>
 *       a scripted attack/fault sequence on the ISO 8608 rows (dropped frames, bad CRC, a flood on
 *       one ID, implausible and stuck samples, a masquerade frame, reserved bits): the new receive
 *       checks, the corner state machine and the ramps, compared bit for bit.
 *   tester_cmd               V <n> <accepted> <replay> <bad MAC> <too fast> <mode> <freshness> <stale>
 *       authenticated TesterCmds (sender = frac_secoc_authenticate on target, development key),
 *       a replay of the last one, a recorded older one, a forgery, a frame too soon; cost of one accepted verification.
 *
 * Cost (target only): instructions per cycle (4 frames + tick), min / median / max / mean
 * ("app_cycle"; the maximum includes the status frames); per accepted TesterCmd ("tester_verify");
 * stack (S lines) of frac_app_on_frame of a sensor frame and of a TesterCmd, and of frac_app_tick.
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "frac_app.h"
#include "frac_calibration.h"
#include "frac_can.h"
#include "frac_e2e.h"
#include "frac_law.h"
#include "frac_output.h"
#include "frac_runner.h"
#include "frac_secoc.h"
#include "frac_target_vectors.h"
#include "suite_frames.h"

/* The ECU context; budgets.json "ecu_app_state" sums symbols named frac_state_app*. */
static frac_app frac_state_app;
/* The law alone on the same frames, and the output stage (reference). */
static frac_controller s_law;
static frac_output_state s_out[FRAC_N_CORNERS];

static uint16_t s_cost[FRAC_TV_MAX_CASE_STEPS];

#define PERIOD_US 1000u

static const uint16_t k_sensor_ids[FRAC_N_CORNERS] = {
    FRAC_CAN_SENSOR_FL_FRAME_ID, FRAC_CAN_SENSOR_FR_FRAME_ID, FRAC_CAN_SENSOR_RL_FRAME_ID,
    FRAC_CAN_SENSOR_RR_FRAME_ID,
};

/* ---- the port: capture what the application sends ------------------------- */

typedef struct {
    frac_can_frame actuator; /* last ActuatorCmd */
    uint32_t frames;         /* every frame sent */
    uint32_t actuator_frames;
} tx_capture;

static tx_capture s_tx;

static int capture_send(void *ctx, const frac_can_frame *frame)
{
    tx_capture *t = (tx_capture *)ctx;
    ++t->frames;
    if (frame->id == FRAC_CAN_ACTUATOR_CMD_FRAME_ID) {
        t->actuator = *frame;
        ++t->actuator_frames;
    }
    return 0;
}

static void init_app(void)
{
    frac_port port;
    frac_app_security security;
    memset(&s_tx, 0, sizeof s_tx);
    port.ctx = &s_tx;
    port.send = capture_send;
    memset(&security, 0, sizeof security);
    security.key_slot = &frac_secoc_dev_key;
    security.allow_development_key = true;
    FRAC_CHECK(frac_app_init(&frac_state_app, &frac_default_params, &port, &security));
    FRAC_CHECK_EQ(frac_app_mode(&frac_state_app), FRAC_MODE_FUZZY);
}

/* ---- frames ---------------------------------------------------------------- */

typedef struct {
    frac_app *app;
    frac_can_frame frames[FRAC_N_CORNERS];
    uint32_t now_us; /* the cycle's step time; its frames arrive 900..600 us before */
} cycle_ctx;

static void run_cycle(void *p)
{
    cycle_ctx *c = (cycle_ctx *)p;
    uint32_t i;
    for (i = 0u; i < FRAC_N_CORNERS; ++i) {
        frac_app_on_frame(c->app, &c->frames[i], c->now_us - PERIOD_US + 100u * (i + 1u));
    }
    (void)frac_app_tick(c->app, c->now_us);
}

static void run_first_frame(void *p)
{
    cycle_ctx *c = (cycle_ctx *)p;
    frac_app_on_frame(c->app, &c->frames[0], c->now_us - PERIOD_US + 100u);
}

static void run_tick(void *p)
{
    cycle_ctx *c = (cycle_ctx *)p;
    (void)frac_app_tick(c->app, c->now_us);
}

static void run_app_case(const char *case_name, uint32_t first, uint32_t rows)
{
    cycle_ctx ctx;
    uint32_t k, i;
    uint64_t total = 0u;
    uint32_t stack_rx = 0u, stack_tick = 0u;

    init_app();
    FRAC_CHECK_EQ(frac_controller_init(&s_law, &frac_default_params), FRAC_STATUS_OK);
    FRAC_CHECK_EQ(frac_controller_set_mode(&s_law, FRAC_MODE_FUZZY), FRAC_STATUS_OK);
    for (i = 0u; i < FRAC_N_CORNERS; ++i) {
        frac_output_init(&s_out[i]);
    }
    ctx.app = &frac_state_app;

    for (k = 0u; k < rows && k < FRAC_TV_MAX_CASE_STEPS; ++k) {
        const int16_t *row = frac_tv_raw[first + k];
        const uint32_t sent_before = s_tx.frames;
        const uint32_t act_before = s_tx.actuator_frames;
        frac_corner_input in[FRAC_N_CORNERS];
        frac_corner_output out[FRAC_N_CORNERS];
        int32_t v[FRAC_N_CORNERS + 3u];

        for (i = 0u; i < FRAC_N_CORNERS; ++i) {
            frac_suite_sensor_frame(&ctx.frames[i], k_sensor_ids[i], &row[3u * i], (uint8_t)(k & 0x0Fu));
            in[i] = frac_input_from_raw(row[3u * i], row[(3u * i) + 1u], row[(3u * i) + 2u]);
        }
        ctx.now_us = (k + 1u) * PERIOD_US;
        if (k % 50u == 1u) {
            /* stacks of the receive path and of the tick; the same frames reach the app as in a measured cycle */
            uint32_t bytes = frac_stack_measure(run_first_frame, &ctx);
            stack_rx = (bytes > stack_rx) ? bytes : stack_rx;
            for (i = 1u; i < FRAC_N_CORNERS; ++i) {
                frac_app_on_frame(ctx.app, &ctx.frames[i], ctx.now_us - PERIOD_US + 100u * (i + 1u));
            }
            bytes = frac_stack_measure(run_tick, &ctx);
            stack_tick = (bytes > stack_tick) ? bytes : stack_tick;
            s_cost[k] = 0u; /* not measured: left out of the statistics */
        } else {
            const frac_cost_result_t r = frac_cost_measure(run_cycle, &ctx, 1u);
            s_cost[k] = (r.total_instr > 65535u) ? (uint16_t)65535u : (uint16_t)r.total_instr;
            total += r.total_instr;
        }
        frac_controller_step(&s_law, in, out);

        for (i = 0u; i < FRAC_N_CORNERS; ++i) {
            v[i] = frac_suite_le_signal(s_tx.actuator.data, 12u + 13u * i, 13u);
            FRAC_CHECK_EQ(v[i], frac_output_step(&s_out[i], out[i].force_raw)); /* ECU = law + output stage */
        }
        v[FRAC_N_CORNERS] = s_tx.actuator.data[1] & 0x0F;
        v[FRAC_N_CORNERS + 1u] = s_tx.actuator.data[0];
        v[FRAC_N_CORNERS + 2u] = (int32_t)s_tx.frames;
        FRAC_CHECK_EQ(s_tx.actuator_frames - act_before, 1u);
        FRAC_CHECK_EQ(s_tx.frames - sent_before, ((k + 1u) % FRAC_APP_STATUS_EVERY == 0u) ? 4u : 1u);
        FRAC_CHECK_EQ(s_tx.actuator.data[0],
                      frac_e2e_frame_crc(FRAC_CAN_ACTUATOR_CMD_FRAME_ID, s_tx.actuator.data, 8u));
        FRAC_CHECK_EQ(frac_app_cycle_counter(&frac_state_app), k + 1u);
        frac_emit_i32(k, v, FRAC_N_CORNERS + 3u);
    }
    {
        const frac_app_counters *c = frac_app_get_counters(&frac_state_app);
        FRAC_CHECK_EQ(c->rx_accepted, 4u * rows);
        FRAC_CHECK_EQ(c->rx_frames, 4u * rows);
        FRAC_CHECK_EQ(c->faulted_outputs, 0u);
        FRAC_CHECK_EQ(c->tx_failed, 0u);
        for (i = 0u; i < FRAC_N_CORNERS; ++i) {
            FRAC_CHECK_EQ(frac_app_corner_status(&frac_state_app, i), FRAC_APP_CORNER_OK);
        }
    }

    if (frac_cost_available() && rows > 0u) {
        /* drop the stack-probe cycles (cost 0) before the statistics */
        uint32_t n = 0u;
        for (k = 0u; k < rows; ++k) {
            if (k % 50u != 1u) {
                s_cost[n++] = s_cost[k];
            }
        }
        frac_out_cost_stats("app_cycle", case_name, s_cost, n, total);
        frac_out_str("S app_rx.");
        frac_out_str(case_name);
        frac_out_str(" ");
        frac_out_u64(stack_rx);
        frac_out_eol();
        frac_out_str("S app_tick.");
        frac_out_str(case_name);
        frac_out_str(" ");
        frac_out_u64(stack_tick);
        frac_out_eol();
    }
}

static void case_app_ramp(void)
{
    run_app_case("ramp", FRAC_TV_REGION_RAMP_FIRST, FRAC_TV_REGION_RAMP_ROWS);
}

static void case_app_iso8608c(void)
{
    run_app_case("iso8608c", FRAC_TV_REGION_ISO8608C_FIRST, FRAC_TV_REGION_ISO8608C_ROWS);
}

/* ---- scripted faults and attacks: the new checks, bit for bit --------------------------------- */

static uint32_t rejections(const frac_app_counters *c)
{
    return c->remote + c->not_fd + c->wrong_length + c->too_fast + c->bad_crc + c->reserved_bits +
           c->counter_repeated + c->counter_jump + c->sensor_fault + c->out_of_range + c->implausible_step +
           c->implausible_rate + c->masquerade + c->unknown_id;
}

static void case_app_faults(void)
{
    const uint32_t first = FRAC_TV_REGION_ISO8608C_FIRST;
    const uint32_t rows = 600u;
    int16_t stuck_rl[3] = { 0, 0, 0 };
    uint32_t k, i;

    init_app();
    for (k = 0u; k < rows; ++k) {
        const int16_t *row = frac_tv_raw[first + k];
        const uint32_t t0 = k * PERIOD_US;
        int32_t v[FRAC_N_CORNERS * 3u + 1u];
        for (i = 0u; i < FRAC_N_CORNERS; ++i) {
            frac_can_frame f;
            int16_t raw3[3];
            raw3[0] = row[3u * i];
            raw3[1] = row[(3u * i) + 1u];
            raw3[2] = row[(3u * i) + 2u];
            if (i == FRAC_CORNER_RL && k >= 300u && k < 400u) { /* RL stuck at its value of cycle 300 */
                if (k == 300u) {
                    memcpy(stuck_rl, raw3, sizeof raw3);
                }
                memcpy(raw3, stuck_rl, sizeof raw3);
            }
            if (i == FRAC_CORNER_FR && k >= 150u && k < 160u) { /* FR: implausible +-0.16 m alternation */
                raw3[0] = (int16_t)((k % 2u) ? 32000 : -32000);
            }
            frac_suite_sensor_frame(&f, k_sensor_ids[i], raw3, (uint8_t)(k & 0x0Fu));
            if (i == FRAC_CORNER_FL && k >= 100u && k < 105u) {
                continue; /* FL dropped for 5 periods: held, timeout, recovery */
            }
            if (i == FRAC_CORNER_RR && (k == 200u || k == 201u)) {
                f.data[0] ^= 0x5Au; /* two bad CRCs: bridged */
            }
            if (i == FRAC_CORNER_RR && k == 450u) {
                f.data[1] = (uint8_t)(f.data[1] | 0x80u); /* a reserved bit */
                (void)frac_e2e_seal((uint16_t)f.id, f.data, 8u);
            }
            frac_app_on_frame(&frac_state_app, &f, t0 + 100u * (i + 1u));
            if (i == FRAC_CORNER_FL && k >= 500u && k < 504u) { /* FL flooded: 3 copies with the next counters */
                uint32_t n;
                for (n = 1u; n < 4u; ++n) {
                    frac_can_frame c = f;
                    c.data[1] = (uint8_t)((c.data[1] & 0xF0u) | ((k + n) & 0x0Fu));
                    (void)frac_e2e_seal((uint16_t)c.id, c.data, 8u);
                    frac_app_on_frame(&frac_state_app, &c, t0 + 100u * (i + 1u) + 10u * n);
                }
            }
        }
        if (k == 250u) { /* masquerade: another node sends ActuatorCmd */
            frac_can_frame m = s_tx.actuator; /* the ECU's own last ActuatorCmd, sent by someone else */
            frac_app_on_frame(&frac_state_app, &m, t0 + 500u);
        }
        (void)frac_app_tick(&frac_state_app, t0 + PERIOD_US);
        for (i = 0u; i < FRAC_N_CORNERS; ++i) {
            v[i] = frac_suite_le_signal(s_tx.actuator.data, 12u + 13u * i, 13u);
            v[FRAC_N_CORNERS + i] = (int32_t)frac_app_corner_status(&frac_state_app, i);
            v[2u * FRAC_N_CORNERS + i] = (int32_t)frac_app_corner_reason(&frac_state_app, i);
        }
        v[3u * FRAC_N_CORNERS] = (int32_t)rejections(frac_app_get_counters(&frac_state_app));
        frac_emit_i32(k, v, 3u * FRAC_N_CORNERS + 1u);
    }
    {
        const frac_app_counters *c = frac_app_get_counters(&frac_state_app);
        FRAC_CHECK_EQ(c->timeout, 1u);
        FRAC_CHECK_EQ(c->bad_crc, 2u);
        FRAC_CHECK_EQ(c->reserved_bits, 1u);
        FRAC_CHECK_EQ(c->masquerade, 1u);
        FRAC_CHECK_EQ(c->stuck, 1u);
        FRAC_CHECK(c->too_fast >= 12u);
        FRAC_CHECK(c->implausible_step >= 1u);
        FRAC_CHECK_EQ(c->tx_failed, 0u);
        FRAC_CHECK_EQ(frac_app_cycle_counter(&frac_state_app), rows);
    }
}

/* ---- TesterCmd: authenticated on target, verified by the application ---------------------------- */

typedef struct {
    frac_app *app;
    frac_can_frame frame;
    uint32_t now_us;
} tester_ctx;

static void run_tester(void *p)
{
    tester_ctx *c = (tester_ctx *)p;
    frac_app_on_frame(c->app, &c->frame, c->now_us);
}

/* Pack ModeRequest into bytes 0..7, authenticate bytes 1..7 (the sender's next freshness), seal all 16. */
static void build_tester(frac_secoc_tx *tx, frac_can_frame *f, uint8_t mode_request, uint8_t counter)
{
    frac_secoc_authenticator a;
    uint32_t i;
    memset(f, 0, sizeof *f);
    f->id = FRAC_CAN_TESTER_CMD_FRAME_ID;
    f->flags = (uint8_t)(FRAC_CAN_FLAG_FD | FRAC_CAN_FLAG_BRS);
    f->len = FRAC_CAN_TESTER_CMD_LENGTH;
    f->data[1] = (uint8_t)((counter & 0x0Fu) | ((mode_request & 3u) << 4));
    FRAC_CHECK_EQ(frac_secoc_authenticate(tx, FRAC_CAN_TESTER_CMD_FRAME_ID, &f->data[FRAC_APP_TESTER_AUTH_FIRST],
                                          FRAC_APP_TESTER_AUTH_BYTES, &a),
                  FRAC_SECOC_OK);
    for (i = 0u; i < 3u; ++i) {
        f->data[8u + i] = (uint8_t)(a.truncated_freshness >> (8u * i));
    }
    memcpy(&f->data[FRAC_APP_TESTER_MAC_FIRST], a.mac, FRAC_APP_TESTER_MAC_BITS / 8u);
    (void)frac_e2e_seal((uint16_t)f->id, f->data, f->len);
}

/* The V line of tester_cmd: accepted, REPLAY, BAD_MAC, too fast, mode, freshness, STALE. */
static void tester_snapshot(int32_t v[7])
{
    const frac_app_counters *c = frac_app_get_counters(&frac_state_app);
    v[0] = (int32_t)c->tester_commands;
    v[1] = (int32_t)c->tester_replay;
    v[2] = (int32_t)c->tester_bad_mac;
    v[3] = (int32_t)c->too_fast;
    v[4] = (int32_t)frac_app_mode(&frac_state_app);
    v[5] = (int32_t)frac_app_tester_freshness(&frac_state_app);
    v[6] = (int32_t)c->tester_stale;
}

static void case_tester_cmd(void)
{
    static frac_secoc_key key; /* the tester's copy of the key */
    static frac_secoc_tx tx;
    const frac_secoc_config cfg = { FRAC_APP_TESTER_MAC_BITS, FRAC_APP_TESTER_FV_BITS, FRAC_APP_TESTER_WINDOW,
                                    FRAC_APP_TESTER_RESERVE };
    const frac_secoc_store no_store = { NULL, NULL };
    tester_ctx ctx;
    frac_can_frame first; /* recorded: the first command (older than the receiver's latest: STALE) */
    frac_can_frame last;  /* recorded: the last accepted command (its freshness = latest: REPLAY) */
    uint16_t cost[8];
    uint64_t total = 0u;
    uint32_t n;
    int32_t v[7];

    init_app();
    memset(&first, 0, sizeof first);
    memset(&last, 0, sizeof last);
    FRAC_CHECK_EQ(frac_secoc_key_load(&key, &frac_secoc_dev_key), FRAC_SECOC_OK);
    FRAC_CHECK_EQ(frac_secoc_tx_init(&tx, &key, &cfg, no_store, 0u), FRAC_SECOC_OK);
    ctx.app = &frac_state_app;
    for (n = 0u; n < 8u; ++n) {
        build_tester(&tx, &ctx.frame, (uint8_t)(n % 3u), (uint8_t)n);
        ctx.now_us = 20000u * (n + 1u);
        if (n == 0u) {
            first = ctx.frame;
            frac_report_stack("app_rx_tester", run_tester, &ctx);
            cost[n] = 0u;
        } else {
            const frac_cost_result_t r = frac_cost_measure(run_tester, &ctx, 1u);
            cost[n] = (r.total_instr > 65535u) ? (uint16_t)65535u : (uint16_t)r.total_instr;
            total += r.total_instr;
        }
        tester_snapshot(v);
        FRAC_CHECK_EQ(v[0], n + 1u);
        FRAC_CHECK_EQ(v[4], n % 3u);
        frac_emit_i32(n, v, 7u);
        last = ctx.frame;
    }
    /* the last command again (REPLAY), the first one (STALE), a forgery (one MAC bit: BAD_MAC), a frame
     * too soon after it (TOO_FAST): rejected, counted, the mode unchanged */
    frac_app_on_frame(&frac_state_app, &last, 400000u);
    frac_app_on_frame(&frac_state_app, &first, 420000u);
    build_tester(&tx, &ctx.frame, 0u, 9u);
    ctx.frame.data[FRAC_APP_TESTER_MAC_FIRST] ^= 0x01u;
    (void)frac_e2e_seal((uint16_t)ctx.frame.id, ctx.frame.data, ctx.frame.len);
    frac_app_on_frame(&frac_state_app, &ctx.frame, 440000u);
    build_tester(&tx, &ctx.frame, 0u, 10u);
    frac_app_on_frame(&frac_state_app, &ctx.frame, 441000u);
    tester_snapshot(v);
    FRAC_CHECK_EQ(v[0], 8);
    FRAC_CHECK_EQ(v[1], 1);
    FRAC_CHECK_EQ(v[2], 1);
    FRAC_CHECK_EQ(v[3], 1);
    FRAC_CHECK_EQ(v[4], 7 % 3);
    FRAC_CHECK_EQ(v[6], 1);
    frac_emit_i32(8u, v, 7u);
    if (frac_cost_available()) {
        frac_out_cost_stats("tester_verify", "accepted", &cost[1], 7u, total);
    }
}

/* Where the cycle's instructions go: the E2E CRC of one 8-byte frame (table CRC8H2F over
 * 2 data-ID bytes + 7 payload bytes), computed 4 x on receive and 1 x on transmit per cycle. */
typedef struct {
    frac_can_frame frame;
    volatile uint8_t sink;
} crc_ctx;

static void run_crc(void *p)
{
    crc_ctx *c = (crc_ctx *)p;
    c->sink = frac_e2e_frame_crc(FRAC_CAN_SENSOR_FL_FRAME_ID, c->frame.data, 8u);
}

static void case_e2e_crc(void)
{
    crc_ctx c;
    int32_t v[2];
    frac_suite_sensor_frame(&c.frame, FRAC_CAN_SENSOR_FL_FRAME_ID, frac_tv_raw[FRAC_TV_REGION_ISO8608C_FIRST + 700u], 7u);
    c.sink = 0u;
    (void)frac_report_cost("e2e_frame_crc", run_crc, &c, 100u);
    v[0] = c.frame.data[0];
    v[1] = c.sink;
    FRAC_CHECK_EQ(v[0], v[1]); /* the sealed CRC is the CRC of the frame */
    frac_emit_i32(0u, v, 2u);
}

const char frac_suite_name[] = "app-cycle";
const frac_case_t frac_suite_cases[] = {
    { "app_ramp", case_app_ramp, 0u },
    { "app_iso8608c", case_app_iso8608c, 0u },
    { "app_faults", case_app_faults, 0u },
    { "tester_cmd", case_tester_cmd, 0u },
    { "e2e_crc", case_e2e_crc, 0u },
};
const size_t frac_suite_count = sizeof frac_suite_cases / sizeof frac_suite_cases[0];
