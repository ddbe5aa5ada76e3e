/*
 * ecu_xcp_vectors.c - the ECU's XCP binding (firmware/src/frac_ecu_xcp.c) on target: recorded
 * sessions through its public API only (frac_ecu_xcp_on_frame with CAN FD frames on the DBC's
 * XcpRequest ID, frac_ecu_xcp_step_done after each control step of the real frac_app,
 * frac_ecu_xcp_nvm_image / frac_ecu_xcp_nvm_load), the way a port drives it (docs/xcp.md 11).
 * Host twin = Cortex-M4 = M0+, bit for bit (tests/target/compare-host-target.sh compares the V lines).
 *
 * The tool's side: GET_SEED, then UNLOCK with key = AES-128-CMAC_K('K' | resource | seed) computed
 * here with the library's frac_cmac under the suite's fixed test key (the RFC 4493 example key),
 * exactly what the binding expects; the seeds are CMACs of the boot nonce, a counter and the time,
 * so they are the same on every platform.
 *
 * The control steps: the four SensorFL..RR frames of a period (the ISO 8608 class C road rows of
 * suites/frac_target_vectors.c, sealed), each handed to the binding first and then to the app, the
 * app's tick (frac_app_tick), then frac_ecu_xcp_step_done. XCP requests arrive 500 us after a tick,
 * between two steps.
 *
 * Cases and V lines:
 *
 *   ecu_xcp_session  V <n> <response length> <response bytes...>       one line per recorded request
 *       connect, a write while locked, GET_ID, seed & key of both resources, uploads of the working
 *       page, the FAM curve and the snapshot, DOWNLOADs accepted (F_max 1500 N, 1200 N) and refused
 *       (F_max 4001 N and off its 1 N quantum, K_D below its limit, a read-only constant, the padding,
 *       half an element, a FAM curve while the law runs on it), BUILD_CHECKSUM, the ECU page switched
 *       to the reference, offline writes (a curve point; a torn F_max that makes the page invalid),
 *       the switch back refused, COPY_CAL_PAGE, the switch back accepted, STORE_CAL_REQ, disconnect.
 *       Every response is also checked against its expected PID / error code, and the counters and
 *       the working page at the end (the refused writes changed nothing).
 *   ecu_xcp_daq      V <n> <response...> for the DAQ setup, then per step
 *                    V <n> <DTO frames> <FNV-1a of the DTO frames> <PIDs...> <ActuatorCmd forces x4>
 *       one DAQ list of 2 ODTs (timestamp) on the control-step event over 150 steps of the app;
 *       at step 60 F_max = 50 N is written: every later law force is within 50 N, and the DTOs carry
 *       the app's cycle counter of their step.
 *   ecu_xcp_nvm      V lines of the store session, then
 *                    V <n> <image length> <CRC-32> <FNV-1a of the image> <FNV-1a of the working page>
 *                    V <n> <verdict> <nvm_loaded> <nvm_refused> <F_max raw> <working page FNV-1a>
 *       STORE_CAL_REQ -> frac_ecu_xcp_nvm_image -> power-on -> frac_ecu_xcp_nvm_load (OK, the stored
 *       F_max read back over XCP), then twelve spoiled images, each refused with its verdict, the
 *       working page left = the reference.
 *   ecu_xcp_lockout  V <n> <response...>
 *       a wrong key: ERR, session closed, seeds refused for exactly FRAC_ECU_XCP_LOCKOUT_US, then unlocked.
 *
 * Cost (target only, C lines): instructions of frac_ecu_xcp_on_frame per recorded request
 * ("ecu_xcp_cmd.<label>": framing, slave, the binding's hooks - validate_and_commit of a DOWNLOAD,
 * set_ecu_page's full page check, the CMACs of GET_SEED / UNLOCK - and the port's capture of the
 * response frame); frac_ecu_xcp_step_done per step without DAQ ("ecu_xcp_step_done.idle") and with
 * the list running ("ecu_xcp_step_done.daq_2odt"), min / median / max / mean; frac_ecu_xcp_nvm_image
 * and frac_ecu_xcp_nvm_load of the valid image and of every spoiled one ("ecu_xcp_nvm_load.<verdict>").
 * S lines: stack of frac_ecu_xcp_on_frame for UNLOCK, GET_SEED, a DOWNLOAD, the page switch with its
 * full check, of frac_ecu_xcp_step_done with DAQ and of frac_ecu_xcp_nvm_load.
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "frac_app.h"
#include "frac_calibration.h"
#include "frac_can.h"
#include "frac_cmac.h"
#include "frac_e2e.h"
#include "frac_ecu_xcp.h"
#include "frac_guard.h"
#include "frac_runner.h"
#include "frac_target_vectors.h"
#include "suite_frames.h"

/* ---- the ECU: budgets.json "ecu_xcp_state" sums symbols named frac_state_ecu_xcp* -------------- */

static frac_ecu_xcp frac_state_ecu_xcp;
static frac_app frac_state_ecu_app;

/* The calibration key of the suite (RFC 4493's example AES-128 key) and the boot nonce. */
static const uint8_t k_cal_key[FRAC_ECU_XCP_KEY_BYTES] = {
    0x2B, 0x7E, 0x15, 0x16, 0x28, 0xAE, 0xD2, 0xA6, 0xAB, 0xF7, 0x15, 0x88, 0x09, 0xCF, 0x4F, 0x3C,
};
static const uint8_t k_nonce[FRAC_ECU_XCP_SEED_BYTES] = {
    0x46, 0x52, 0x41, 0x43, 0x2D, 0x62, 0x6F, 0x6F, 0x74, 0x2D, 0x6E, 0x6F, 0x6E, 0x63, 0x65, 0x01,
};

#define PERIOD_US 1000u
#define XCP_AT_US 500u /* a request arrives this long after the tick */
#define LOG_FRAMES 8u

/* ---- the port: what the app and the binding transmit -------------------------------------------- */

typedef struct {
    frac_can_frame xcp[LOG_FRAMES]; /* frames on the XcpResponse ID since the last reset (responses, DTOs) */
    uint32_t xcp_n;
    frac_can_frame actuator; /* the last ActuatorCmd */
    uint32_t frames;         /* every frame sent */
} tx_log;

typedef struct {
    tx_log tx;
    uint32_t now_us;                          /* time of the last tick */
    uint32_t step;                            /* control steps so far (row of the road) */
    uint8_t seed[FRAC_ECU_XCP_SEED_BYTES];    /* the last seed received */
    uint8_t image[FRAC_ECU_XCP_NVM_BYTES];    /* the NVM: the stored calibration image */
    uint8_t bad[FRAC_ECU_XCP_NVM_BYTES];      /* a spoiled copy */
} rig;

static rig s_rig;

static int capture_send(void *ctx, const frac_can_frame *f)
{
    tx_log *t = (tx_log *)ctx;
    ++t->frames;
    if (f->id == FRAC_CAN_XCP_RESPONSE_FRAME_ID) {
        if (t->xcp_n < LOG_FRAMES) {
            t->xcp[t->xcp_n] = *f;
        }
        ++t->xcp_n;
    } else if (f->id == FRAC_CAN_ACTUATOR_CMD_FRAME_ID) {
        t->actuator = *f;
    }
    return 0;
}

static uint32_t fnv(uint32_t h, const uint8_t *p, uint32_t n)
{
    uint32_t i;
    for (i = 0u; i < n; ++i) {
        h = (h ^ p[i]) * 16777619u;
    }
    return h;
}

/* FNV-1a over the logged XCP frames: length and payload bytes of each (bytes past len are don't-care). */
static uint32_t frames_hash(const tx_log *t)
{
    uint32_t h = 2166136261u;
    uint32_t i;
    for (i = 0u; i < t->xcp_n && i < LOG_FRAMES; ++i) {
        const uint8_t len = t->xcp[i].len;
        h = fnv(h, &len, 1u);
        h = fnv(h, t->xcp[i].data, len);
    }
    return h;
}

/* FNV-1a over the three calibration regions of the working page (what an image stores). */
static uint32_t working_hash(void)
{
    uint32_t h = 2166136261u;
    uint32_t r;
    for (r = 0u; r < FRAC_XCP_REGION_MEAS; ++r) {
        uint32_t len = 0u;
        const uint8_t *p = frac_ecu_xcp_page_region(&frac_state_ecu_xcp, r, &len);
        FRAC_CHECK(p != NULL);
        if (p != NULL) {
            h = fnv(h, p, len);
        }
    }
    return h;
}

/* The same over the reference page (flash). */
static uint32_t reference_hash(void)
{
    uint32_t h = fnv(2166136261u, (const uint8_t *)&frac_default_params + FRAC_XCP_MAP_CAL_FIRST,
                     FRAC_XCP_MAP_CAL_END - FRAC_XCP_MAP_CAL_FIRST);
    h = fnv(h, (const uint8_t *)frac_default_params.fam_lambda, 4u * FRAC_FAM_POINTS);
    return fnv(h, (const uint8_t *)frac_default_params.fam_kd, 4u * FRAC_FAM_POINTS);
}

/* Power-on: the app on the flash params, the binding over it (working page = reference, all locked). */
static void power_on(void)
{
    frac_port port;
    memset(&s_rig.tx, 0, sizeof s_rig.tx);
    s_rig.now_us = 0u;
    s_rig.step = 0u;
    port.ctx = &s_rig.tx;
    port.send = capture_send;
    FRAC_CHECK(frac_app_init(&frac_state_ecu_app, &frac_default_params, &port, NULL)); /* no TesterCmd key */
    FRAC_CHECK(frac_ecu_xcp_init(&frac_state_ecu_xcp, &frac_state_ecu_app, &frac_default_params, &port, k_cal_key,
                                 k_nonce));
    FRAC_CHECK(frac_state_ecu_app.law.params == &frac_state_ecu_xcp.cal); /* the law runs on the working page */
}

/* ---- control steps -------------------------------------------------------------------------------- */

static const uint16_t k_sensor_ids[FRAC_N_CORNERS] = {
    FRAC_CAN_SENSOR_FL_FRAME_ID, FRAC_CAN_SENSOR_FR_FRAME_ID, FRAC_CAN_SENSOR_RL_FRAME_ID,
    FRAC_CAN_SENSOR_RR_FRAME_ID,
};

/* The port's receive path: XCP first (an XCP frame never reaches the app's rx checks), then the app. */
static void port_receive(const frac_can_frame *f, uint32_t now_us)
{
    if (!frac_ecu_xcp_on_frame(&frac_state_ecu_xcp, f, now_us)) {
        frac_app_on_frame(&frac_state_ecu_app, f, now_us);
    }
}

/* The sensor frames of one period and the app's tick (the step runs on the working page). */
static void app_step(void)
{
    const int16_t *row = frac_tv_raw[FRAC_TV_REGION_ISO8608C_FIRST + s_rig.step];
    uint32_t i;
    for (i = 0u; i < FRAC_N_CORNERS; ++i) {
        frac_can_frame f;
        frac_suite_sensor_frame(&f, k_sensor_ids[i], &row[3u * i], (uint8_t)(s_rig.step & 0x0Fu));
        port_receive(&f, s_rig.now_us + 100u * (i + 1u));
    }
    s_rig.now_us += PERIOD_US;
    ++s_rig.step;
    FRAC_CHECK(frac_app_tick(&frac_state_ecu_app, s_rig.now_us));
}

static void run_step_done(void *p)
{
    (void)p;
    frac_ecu_xcp_step_done(&frac_state_ecu_xcp, s_rig.now_us);
}

/* ---- the recorded requests ------------------------------------------------------------------------ */

/* Placeholders (codes no command uses): UNLOCK with the key of the last seed, computed at run time. */
#define KEY_CAL 0x01u   /* resource CAL/PAG */
#define KEY_DAQ 0x02u   /* resource DAQ */
#define KEY_WRONG 0x03u /* CAL/PAG, one bit of the key flipped */

/* Expected answer: the PID and, for ERR, the error code; NONE: no response at all. */
#define RES 0xFF00u
#define ERR(code) (0xFE00u | (code))
#define NONE 0u

/* How a request is measured: instructions (C line) or stack (S line), never both (it runs once). */
#define COST 0u
#define STACK 1u

typedef struct {
    const char *label;
    uint8_t len;
    uint8_t bytes[20];
    uint16_t expect;
    uint8_t measure;
} request;

#define A32(a) (uint8_t)((a) & 0xFFu), (uint8_t)(((a) >> 8) & 0xFFu), (uint8_t)(((a) >> 16) & 0xFFu), \
               (uint8_t)(((a) >> 24) & 0xFFu)
#define CAL(field) (FRAC_XCP_MAP_CAL_ADDRESS + (uint32_t)offsetof(frac_params, field))
#define MEAS(field) (FRAC_XCP_MAP_MEAS_ADDRESS + (uint32_t)offsetof(frac_xcp_meas, field))
#define KD_POINT(i) (FRAC_XCP_MAP_FAM_KD_ADDRESS + 4u * (uint32_t)(i))
#define NEWTON(n) ((uint32_t)(n) * 65536u) /* F_max raw, Q16.16 */
#define KD_128 10698752u                   /* a K_D curve point: 653 N s/m, Q18.14 (the reference: 326.5) */

static const request k_session[] = {
    { "connect", 2u, { 0xFF, 0x00 }, RES, COST },
    { "get_status", 1u, { 0xFD }, RES, COST },
    { "download_locked", 12u, { 0xED, 4u, 0, 0, A32(CAL(force_limit)), A32(NEWTON(1500)) },
      ERR(FRAC_XCP_ERR_ACCESS_LOCKED), COST },
    { "get_id", 2u, { 0xFA, 0x00 }, RES, COST },
    { "upload_id", 2u, { 0xF5, 8u }, RES, COST },
    { "get_id_a2l", 2u, { 0xFA, 0x01 }, RES, COST },
    { "upload_id_a2l", 2u, { 0xF5, 12u }, RES, COST },
    { "get_seed_cal", 3u, { 0xF8, 0x00, FRAC_XCP_RES_CALPAG }, RES, COST },
    { "unlock_cal", 18u, { KEY_CAL }, RES, COST },
    { "get_seed_daq", 3u, { 0xF8, 0x00, FRAC_XCP_RES_DAQ }, RES, COST },
    { "unlock_daq", 18u, { KEY_DAQ }, RES, COST },
    { "short_upload_fmax", 8u, { 0xF4, 4u, 0, 0, A32(CAL(force_limit)) }, RES, COST },
    { "set_mta_kd", 8u, { 0xF6, 0, 0, 0, A32(KD_POINT(120)) }, RES, COST },
    { "upload_kd_15", 2u, { 0xF5, 60u }, RES, COST },
    { "short_upload_cycle", 8u, { 0xF4, 4u, 0, 0, A32(MEAS(cycle_counter)) }, RES, COST },
    /* writes while the law runs on the working page: whole values inside the A2L limits */
    { "download_fmax_1500", 12u, { 0xED, 4u, 0, 0, A32(CAL(force_limit)), A32(NEWTON(1500)) }, RES, COST },
    { "download_fmax_4001", 12u, { 0xED, 4u, 0, 0, A32(CAL(force_limit)), A32(NEWTON(4001)) },
      ERR(FRAC_XCP_ERR_OUT_OF_RANGE), COST },
    { "download_fmax_quantum", 12u, { 0xED, 4u, 0, 0, A32(CAL(force_limit)), A32(NEWTON(1500) + 1u) },
      ERR(FRAC_XCP_ERR_OUT_OF_RANGE), COST },
    { "download_kd_below", 12u, { 0xED, 4u, 0, 0, A32(CAL(constant_kd)), A32(16383u) },
      ERR(FRAC_XCP_ERR_OUT_OF_RANGE), COST },
    { "download_beta_ro", 12u, { 0xED, 4u, 0, 0, A32(CAL(beta)), A32(1u) }, ERR(FRAC_XCP_ERR_WRITE_PROTECTED), COST },
    { "download_padding", 12u, { 0xED, 4u, 0, 0, A32(CAL(reserved)), A32(0u) }, ERR(FRAC_XCP_ERR_WRITE_PROTECTED),
      COST },
    { "download_half_fmax", 10u, { 0xED, 2u, 0, 0, A32(CAL(force_limit)), 0x00, 0x00 },
      ERR(FRAC_XCP_ERR_OUT_OF_RANGE), COST },
    { "download_curve_live", 12u, { 0xED, 4u, 0, 0, A32(KD_POINT(128)), A32(KD_128) },
      ERR(FRAC_XCP_ERR_WRITE_PROTECTED), COST },
    { "short_upload_fmax_1500", 8u, { 0xF4, 4u, 0, 0, A32(CAL(force_limit)) }, RES, COST },
    { "set_mta_fmax", 8u, { 0xF6, 0, 0, 0, A32(CAL(force_limit)) }, RES, COST },
    { "download_fmax_1200", 6u, { 0xF0, 4u, A32(NEWTON(1200)) }, RES, COST },
    { "short_upload_fmax_1200", 8u, { 0xF4, 4u, 0, 0, A32(CAL(force_limit)) }, RES, COST },
    { "set_mta_cal", 8u, { 0xF6, 0, 0, 0, A32(CAL(beta)) }, RES, COST },
    { "checksum_cal_156", 8u, { 0xF3, 0, 0, 0, A32(FRAC_XCP_MAP_CAL_END - FRAC_XCP_MAP_CAL_FIRST) }, RES, COST },
    { "get_cal_page", 3u, { 0xEA, 0x01, 0 }, RES, COST },
    /* the law on the reference page: the working page may be edited offline (curves, any bytes) */
    { "set_page_reference", 4u, { 0xEB, 0x01, 0, FRAC_XCP_PAGE_REFERENCE }, RES, COST },
    { "get_cal_page_ref", 3u, { 0xEA, 0x01, 0 }, RES, COST },
    { "download_curve_offline", 12u, { 0xED, 4u, 0, 0, A32(KD_POINT(128)), A32(KD_128) }, RES, COST },
    { "download_torn_fmax", 10u, { 0xED, 2u, 0, 0, A32(CAL(force_limit) + 2u), 0xFF, 0x7F }, RES, COST },
    { "set_page_working_bad", 4u, { 0xEB, 0x01, 0, FRAC_XCP_PAGE_WORKING }, ERR(FRAC_XCP_ERR_PAGE_NOT_VALID), COST },
    { "copy_ref_to_working", 5u, { 0xE4, 0, FRAC_XCP_PAGE_REFERENCE, 0, FRAC_XCP_PAGE_WORKING }, RES, COST },
    { "short_upload_fmax_ref", 8u, { 0xF4, 4u, 0, 0, A32(CAL(force_limit)) }, RES, COST },
    { "download_fmax_1500_offline", 12u, { 0xED, 4u, 0, 0, A32(CAL(force_limit)), A32(NEWTON(1500)) }, RES, COST },
    { "download_curve_offline2", 12u, { 0xED, 4u, 0, 0, A32(KD_POINT(128)), A32(KD_128) }, RES, COST },
    { "set_page_working", 4u, { 0xEB, 0x01, 0, FRAC_XCP_PAGE_WORKING }, RES, COST },
    { "short_upload_kd_128", 8u, { 0xF4, 4u, 0, 0, A32(KD_POINT(128)) }, RES, COST },
    { "store_cal_req", 4u, { 0xF9, 0x01, 0, 0 }, RES, COST },
    { "get_status_storing", 1u, { 0xFD }, RES, COST },
    { "disconnect", 1u, { 0xFE }, RES, COST },
    { "upload_disconnected", 2u, { 0xF5, 4u }, NONE, COST },
};

/* Tool side: key = CMAC_K('K' | resource | seed) with the suite's calibration key. */
static void tool_key(uint8_t resource, const uint8_t *seed, uint8_t *key)
{
    frac_cmac_key k;
    uint8_t msg[2u + FRAC_ECU_XCP_SEED_BYTES];
    uint8_t mac[FRAC_CMAC_MAC_BYTES];
    msg[0] = 0x4Bu; /* 'K' */
    msg[1] = resource;
    memcpy(&msg[2], seed, FRAC_ECU_XCP_SEED_BYTES);
    frac_cmac_key_init(&k, k_cal_key);
    frac_cmac(&k, msg, sizeof msg, mac);
    frac_cmac_key_wipe(&k);
    memcpy(key, mac, FRAC_ECU_XCP_KEY_BYTES);
}

typedef struct {
    frac_can_frame frame;
    uint32_t now_us;
} frame_ctx;

static frame_ctx s_req;

static void run_frame(void *p)
{
    frame_ctx *c = (frame_ctx *)p;
    port_receive(&c->frame, c->now_us);
}

/* The response of the last request as PID << 8 | error code (RES: 0xFF00), NONE without one. */
static uint16_t answer(void)
{
    const frac_can_frame *r = &s_rig.tx.xcp[0];
    if (s_rig.tx.xcp_n == 0u) {
        return NONE;
    }
    if (r->data[0] == 0xFEu && r->len >= 2u) {
        return (uint16_t)(0xFE00u | r->data[1]);
    }
    return (uint16_t)((uint16_t)r->data[0] << 8);
}

/* One request at `now_us`: V line of its response (index *n), its C or S line, the expected answer checked. */
static void request_one(const request *t, uint32_t now_us, uint32_t *n)
{
    int32_t v[2u + FRAC_CAN_FRAME_MAX_LEN];
    uint32_t k;
    memset(&s_req.frame, 0, sizeof s_req.frame);
    s_req.frame.id = FRAC_CAN_XCP_REQUEST_FRAME_ID;
    s_req.frame.flags = (uint8_t)(FRAC_CAN_FLAG_FD | FRAC_CAN_FLAG_BRS);
    s_req.frame.len = t->len;
    memcpy(s_req.frame.data, t->bytes, sizeof t->bytes);
    if (t->bytes[0] == KEY_CAL || t->bytes[0] == KEY_DAQ || t->bytes[0] == KEY_WRONG) {
        s_req.frame.data[0] = FRAC_XCP_CMD_UNLOCK;
        s_req.frame.data[1] = FRAC_ECU_XCP_KEY_BYTES;
        tool_key((t->bytes[0] == KEY_DAQ) ? FRAC_XCP_RES_DAQ : FRAC_XCP_RES_CALPAG, s_rig.seed, &s_req.frame.data[2]);
        if (t->bytes[0] == KEY_WRONG) {
            s_req.frame.data[9] ^= 0x01u;
        }
    }
    s_req.now_us = now_us;
    s_rig.tx.xcp_n = 0u;
    if (t->measure == STACK) {
        const uint32_t bytes = frac_stack_measure(run_frame, &s_req);
        if (frac_cost_available()) {
            frac_out_str("S ecu_xcp_on_frame.");
            frac_out_str(t->label);
            frac_out_str(" ");
            frac_out_u64(bytes);
            frac_out_eol();
        }
    } else {
        const frac_cost_result_t cost = frac_cost_measure(run_frame, &s_req, 1u);
        if (frac_cost_available()) {
            frac_out_cost_line("ecu_xcp_cmd", t->label, "max", cost.total_instr, cost.total_instr, 1u);
        }
    }
    FRAC_CHECK(s_rig.tx.xcp_n <= 1u); /* one response per request, no DTO between two steps */
    v[0] = 0;
    if (s_rig.tx.xcp_n == 1u) {
        const frac_can_frame *r = &s_rig.tx.xcp[0];
        v[0] = r->len;
        for (k = 0u; k < r->len; ++k) {
            v[1u + k] = r->data[k];
        }
        if (s_req.frame.data[0] == FRAC_XCP_CMD_GET_SEED && r->len >= 2u + FRAC_ECU_XCP_SEED_BYTES &&
            r->data[0] == FRAC_XCP_PID_RES) {
            memcpy(s_rig.seed, &r->data[2], FRAC_ECU_XCP_SEED_BYTES);
        }
    }
    frac_emit_i32(*n, v, 1u + (uint32_t)v[0]);
    ++*n;
    if (answer() != t->expect) {
        frac_out_str("# unexpected answer to ");
        frac_out_str(t->label);
        frac_out_eol();
        FRAC_CHECK_EQ(answer(), t->expect);
    }
}

/* A table of requests, one step of the app after each (a write takes effect at that step). */
static void replay(const request *t, uint32_t count, uint32_t *n, int with_steps)
{
    uint32_t i;
    for (i = 0u; i < count; ++i) {
        request_one(&t[i], s_rig.now_us + XCP_AT_US, n);
        if (with_steps) {
            app_step();
            frac_ecu_xcp_step_done(&frac_state_ecu_xcp, s_rig.now_us);
        }
    }
}

static int32_t get_i32(const uint8_t *p)
{
    return (int32_t)((uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24));
}

/* ---- cases ---------------------------------------------------------------------------------------- */

static void case_session(void)
{
    uint32_t n = 0u;
    uint32_t k;
    const frac_ecu_xcp_counters *c = frac_ecu_xcp_counters_get(&frac_state_ecu_xcp);
    power_on();
    for (k = 0u; k < 20u; ++k) { /* the law running before the tool connects */
        app_step();
        frac_ecu_xcp_step_done(&frac_state_ecu_xcp, s_rig.now_us);
    }
    replay(k_session, (uint32_t)(sizeof k_session / sizeof k_session[0]), &n, 1);
    /* the refused writes were refused and counted, the accepted ones are the working page */
    FRAC_CHECK_EQ(c->writes_out_of_limits, 3u);
    FRAC_CHECK_EQ(c->writes_read_only, 2u);
    FRAC_CHECK_EQ(c->writes_misaligned, 1u);
    FRAC_CHECK_EQ(c->writes_curve_live, 1u);
    FRAC_CHECK_EQ(c->page_switches, 2u);
    FRAC_CHECK_EQ(c->page_switch_refused, 1u);
    FRAC_CHECK_EQ(c->seeds, 2u);
    FRAC_CHECK_EQ(c->stores, 1u);
    FRAC_CHECK_EQ(c->tx_failed, 0u);
    FRAC_CHECK_EQ(frac_xcp_get_counters(&frac_state_ecu_xcp.xcp)->key_failures, 0u);
    FRAC_CHECK_EQ(frac_xcp_get_counters(&frac_state_ecu_xcp.xcp)->writes_committed, 6u);
    FRAC_CHECK_EQ(frac_state_ecu_xcp.cal.force_limit, (int32_t)NEWTON(1500));
    FRAC_CHECK_EQ(frac_state_ecu_xcp.cal.constant_kd, frac_default_params.constant_kd);
    FRAC_CHECK_EQ(frac_state_ecu_xcp.cal.beta, frac_default_params.beta);
    FRAC_CHECK_EQ(frac_state_ecu_xcp.fam_kd[128], (int32_t)KD_128);
    FRAC_CHECK(frac_state_ecu_app.law.params == &frac_state_ecu_xcp.cal);
    FRAC_CHECK(frac_ecu_xcp_store_pending(&frac_state_ecu_xcp));
    FRAC_CHECK_EQ(frac_app_get_counters(&frac_state_ecu_app)->rx_frames, 4u * s_rig.step); /* no XCP frame reached the app */
    FRAC_CHECK_EQ(frac_app_get_counters(&frac_state_ecu_app)->rx_accepted, 4u * s_rig.step);
    {
        int32_t v[4];
        v[0] = (int32_t)s_rig.step;
        v[1] = (int32_t)working_hash();
        v[2] = (int32_t)frac_app_get_counters(&frac_state_ecu_app)->tx_failed;
        v[3] = (int32_t)c->frames;
        frac_emit_i32(n, v, 4u);
    }
}

static const request k_daq_setup[] = {
    { "connect", 2u, { 0xFF, 0x00 }, RES, COST },
    { "get_seed_daq", 3u, { 0xF8, 0x00, FRAC_XCP_RES_DAQ }, RES, COST },
    { "unlock_daq", 18u, { KEY_DAQ }, RES, COST },
    { "get_seed_cal", 3u, { 0xF8, 0x00, FRAC_XCP_RES_CALPAG }, RES, COST },
    { "unlock_cal", 18u, { KEY_CAL }, RES, COST },
    { "free_daq", 1u, { 0xD6 }, RES, COST },
    { "alloc_daq", 4u, { 0xD5, 0, 1, 0 }, RES, COST },
    { "alloc_odt", 5u, { 0xD4, 0, 0, 0, 2 }, RES, COST },
    { "alloc_entry0", 6u, { 0xD3, 0, 0, 0, 0, 3 }, RES, COST },
    { "alloc_entry1", 6u, { 0xD3, 0, 0, 0, 1, 3 }, RES, COST },
    { "daq_ptr00", 6u, { 0xE2, 0, 0, 0, 0, 0 }, RES, COST },
    { "write_daq_cycle", 8u, { 0xE1, 0xFF, 4, 0, A32(MEAS(cycle_counter)) }, RES, COST },
    { "write_daq_force", 8u, { 0xE1, 0xFF, 16, 0, A32(MEAS(force)) }, RES, COST },
    { "write_daq_force_cmd", 8u, { 0xE1, 0xFF, 8, 0, A32(MEAS(force_cmd)) }, RES, COST },
    { "daq_ptr01", 6u, { 0xE2, 0, 0, 0, 1, 0 }, RES, COST },
    { "write_daq_cal", 8u, { 0xE1, 0xFF, 4, 0, A32(CAL(force_limit)) }, ERR(FRAC_XCP_ERR_ACCESS_DENIED), COST },
    { "write_daq_sigma", 8u, { 0xE1, 0xFF, 16, 0, A32(MEAS(sigma)) }, RES, COST },
    { "write_daq_rho_hat", 8u, { 0xE1, 0xFF, 16, 0, A32(MEAS(rho_hat)) }, RES, COST },
    { "write_daq_mode_page", 8u, { 0xE1, 0xFF, 2, 0, A32(MEAS(mode)) }, RES, COST },
    { "list_mode", 8u, { 0xE0, 0x10, 0, 0, 0, 0, 1, 0 }, RES, COST },
    { "select", 4u, { 0xDE, 2, 0, 0 }, RES, COST },
    { "start_synch", 2u, { 0xDD, 1 }, RES, COST },
};

static const request k_fmax_50 = {
    "download_fmax_50_daq", 12u, { 0xED, 4u, 0, 0, A32(CAL(force_limit)), A32(NEWTON(50)) }, RES, COST
};

#define IDLE_STEPS 20u
#define DAQ_STEPS 150u
#define FMAX_STEP 60u
static uint16_t s_cost[DAQ_STEPS];

static void case_daq(void)
{
    uint32_t n = 0u;
    uint32_t k, i;
    uint64_t total = 0u;
    int32_t peak_before = 0;
    power_on();
    for (k = 0u; k < IDLE_STEPS; ++k) { /* no DAQ running: the snapshot only */
        frac_cost_result_t r;
        app_step();
        s_rig.tx.xcp_n = 0u;
        r = frac_cost_measure(run_step_done, NULL, 1u);
        s_cost[k] = (r.total_instr > 65535u) ? (uint16_t)65535u : (uint16_t)r.total_instr;
        total += r.total_instr;
        FRAC_CHECK_EQ(s_rig.tx.xcp_n, 0u);
    }
    if (frac_cost_available()) {
        frac_out_cost_stats("ecu_xcp_step_done", "idle", s_cost, IDLE_STEPS, total);
    }
    replay(k_daq_setup, (uint32_t)(sizeof k_daq_setup / sizeof k_daq_setup[0]), &n, 0);
    total = 0u;
    for (k = 0u; k < DAQ_STEPS; ++k) {
        int32_t v[2u + LOG_FRAMES + FRAC_N_CORNERS];
        uint32_t m = 0u;
        frac_cost_result_t r;
        if (k == FMAX_STEP) {
            request_one(&k_fmax_50, s_rig.now_us + XCP_AT_US, &n);
        }
        app_step();
        s_rig.tx.xcp_n = 0u;
        if (k == 1u) {
            const uint32_t bytes = frac_stack_measure(run_step_done, NULL);
            if (frac_cost_available()) {
                frac_out_str("S ecu_xcp_step_done.daq_2odt ");
                frac_out_u64(bytes);
                frac_out_eol();
            }
            s_cost[k] = 0u;
        } else {
            r = frac_cost_measure(run_step_done, NULL, 1u);
            s_cost[k] = (r.total_instr > 65535u) ? (uint16_t)65535u : (uint16_t)r.total_instr;
            total += r.total_instr;
        }
        FRAC_CHECK_EQ(s_rig.tx.xcp_n, 2u);
        v[m++] = (int32_t)s_rig.tx.xcp_n;
        v[m++] = (int32_t)frames_hash(&s_rig.tx);
        for (i = 0u; i < s_rig.tx.xcp_n && i < LOG_FRAMES; ++i) {
            v[m++] = s_rig.tx.xcp[i].data[0]; /* PID = absolute ODT number */
        }
        for (i = 0u; i < FRAC_N_CORNERS; ++i) {
            v[m++] = frac_suite_le_signal(s_rig.tx.actuator.data, 12u + 13u * i, 13u);
        }
        frac_emit_i32(n++, v, m);
        /* ODT 0: PID, timestamp (the step's time), then the cycle counter of this step */
        FRAC_CHECK_EQ(s_rig.tx.xcp[0].data[0], 0u);
        FRAC_CHECK_EQ(s_rig.tx.xcp[1].data[0], 1u);
        FRAC_CHECK_EQ((uint32_t)get_i32(&s_rig.tx.xcp[0].data[1]), s_rig.now_us);
        FRAC_CHECK_EQ((uint32_t)get_i32(&s_rig.tx.xcp[0].data[5]), frac_app_cycle_counter(&frac_state_ecu_app));
        for (i = 0u; i < FRAC_N_CORNERS; ++i) {
            const int32_t f = frac_state_ecu_app.law.corner[i].force;
            const int32_t mag = (f < 0) ? -f : f;
            FRAC_CHECK_EQ(get_i32(&s_rig.tx.xcp[0].data[9u + 4u * i]), f); /* the DTO carries this step's force */
            if (k < FMAX_STEP) {
                peak_before = (mag > peak_before) ? mag : peak_before;
            } else {
                FRAC_CHECK(mag <= (int32_t)NEWTON(50)); /* the write took effect whole at the next step */
            }
        }
    }
    FRAC_CHECK(peak_before > (int32_t)NEWTON(50)); /* the 50 N limit really bit */
    FRAC_CHECK_EQ(frac_xcp_get_counters(&frac_state_ecu_xcp.xcp)->dto_dropped, 0u);
    FRAC_CHECK_EQ(frac_ecu_xcp_counters_get(&frac_state_ecu_xcp)->tx_failed, 0u);
    FRAC_CHECK_EQ(frac_app_get_counters(&frac_state_ecu_app)->rx_accepted, 4u * s_rig.step);
    if (frac_cost_available()) {
        /* drop the stack-probe step (cost 0) before the statistics */
        for (k = 2u; k < DAQ_STEPS; ++k) {
            s_cost[k - 1u] = s_cost[k];
        }
        frac_out_cost_stats("ecu_xcp_step_done", "daq_2odt", s_cost, DAQ_STEPS - 1u, total);
    }
}

/* ---- the stored calibration page -------------------------------------------------------------------- */

static const request k_store[] = {
    { "connect", 2u, { 0xFF, 0x00 }, RES, COST },
    { "get_seed_cal", 3u, { 0xF8, 0x00, FRAC_XCP_RES_CALPAG }, RES, COST },
    { "unlock_cal", 18u, { KEY_CAL }, RES, COST },
    { "download_fmax_1500", 12u, { 0xED, 4u, 0, 0, A32(CAL(force_limit)), A32(NEWTON(1500)) }, RES, COST },
    { "set_page_reference", 4u, { 0xEB, 0x01, 0, FRAC_XCP_PAGE_REFERENCE }, RES, COST },
    { "download_curve_offline", 12u, { 0xED, 4u, 0, 0, A32(KD_POINT(128)), A32(KD_128) }, RES, COST },
    { "set_page_working", 4u, { 0xEB, 0x01, 0, FRAC_XCP_PAGE_WORKING }, RES, COST },
    { "store_cal_req", 4u, { 0xF9, 0x01, 0, 0 }, RES, COST },
    { "store_cal_req_busy", 4u, { 0xF9, 0x01, 0, 0 }, ERR(FRAC_XCP_ERR_CMD_BUSY), COST },
};

static const request k_after_load[] = {
    { "connect", 2u, { 0xFF, 0x00 }, RES, COST },
    { "short_upload_fmax", 8u, { 0xF4, 4u, 0, 0, A32(CAL(force_limit)) }, RES, COST },
    { "short_upload_kd_128", 8u, { 0xF4, 4u, 0, 0, A32(KD_POINT(128)) }, RES, COST },
    { "get_cal_page", 3u, { 0xEA, 0x01, 0 }, RES, COST },
};

/* Offsets in an image (header, then the CAL region from byte FRAC_XCP_MAP_CAL_FIRST of frac_params). */
#define IMG_CAL(field) (FRAC_ECU_XCP_NVM_HEADER_BYTES + (uint32_t)offsetof(frac_params, field) - FRAC_XCP_MAP_CAL_FIRST)
#define IMG_FAM_KD (FRAC_ECU_XCP_NVM_HEADER_BYTES + FRAC_XCP_MAP_CAL_END - FRAC_XCP_MAP_CAL_FIRST + 4u * FRAC_FAM_POINTS)
#define IMG_PAYLOAD_END (FRAC_ECU_XCP_NVM_HEADER_BYTES + FRAC_ECU_XCP_NVM_PAYLOAD_BYTES)

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static void reseal(uint8_t *image)
{
    put_u32(&image[IMG_PAYLOAD_END], frac_guard_crc32(image, IMG_PAYLOAD_END));
}

typedef struct {
    const char *label;
    frac_ecu_xcp_nvm_result expect;
} spoiled;

static const spoiled k_spoiled[] = {
    { "truncated", FRAC_ECU_XCP_NVM_SIZE },
    { "magic", FRAC_ECU_XCP_NVM_MAGIC },
    { "format", FRAC_ECU_XCP_NVM_FORMAT },
    { "params_version", FRAC_ECU_XCP_NVM_PARAMS_VERSION },
    { "payload_length", FRAC_ECU_XCP_NVM_SIZE },
    { "bit_flip", FRAC_ECU_XCP_NVM_CRC },
    { "read_only", FRAC_ECU_XCP_NVM_READ_ONLY },
    { "padding", FRAC_ECU_XCP_NVM_READ_ONLY },
    { "fmax_4001", FRAC_ECU_XCP_NVM_LIMITS },
    { "fmax_quantum", FRAC_ECU_XCP_NVM_LIMITS },
    { "kd_negative", FRAC_ECU_XCP_NVM_LIMITS },
    { "kd_below", FRAC_ECU_XCP_NVM_LIMITS },
};

/* Spoil a copy of the stored image in way `which`; returns its length. Resealed: the later checks are reached. */
static uint32_t spoil(uint32_t which, uint8_t *image)
{
    switch (which) {
    case 0u: return FRAC_ECU_XCP_NVM_BYTES - 1u;
    case 1u: image[0] ^= 0x01u; break;
    case 2u: image[4] = 2u; break;
    case 3u: image[8] ^= 0x01u; break;
    case 4u: image[12] ^= 0x01u; reseal(image); break;
    case 5u: image[IMG_FAM_KD + 40u] ^= 0x10u; break;
    case 6u: image[IMG_CAL(beta)] ^= 0x01u; reseal(image); break;
    case 7u: image[IMG_CAL(reserved)] = 1u; reseal(image); break;
    case 8u: put_u32(&image[IMG_CAL(force_limit)], NEWTON(4001)); reseal(image); break;
    case 9u: put_u32(&image[IMG_CAL(force_limit)], NEWTON(50) + 1u); reseal(image); break;
    case 10u: put_u32(&image[IMG_FAM_KD + 4u * 128u], 0xFFFFFFFFu); reseal(image); break;
    default: put_u32(&image[IMG_CAL(constant_kd)], 16383u); reseal(image); break;
    }
    return FRAC_ECU_XCP_NVM_BYTES;
}

typedef struct {
    const uint8_t *image;
    uint32_t len;
    uint32_t out; /* verdict or length */
} nvm_ctx;

static void run_nvm_load(void *p)
{
    nvm_ctx *c = (nvm_ctx *)p;
    c->out = (uint32_t)frac_ecu_xcp_nvm_load(&frac_state_ecu_xcp, c->image, c->len);
}

static void run_nvm_image(void *p)
{
    nvm_ctx *c = (nvm_ctx *)p;
    c->out = frac_ecu_xcp_nvm_image(&frac_state_ecu_xcp, s_rig.image, (uint32_t)sizeof s_rig.image);
}

/* V <n> <verdict> <nvm_loaded> <nvm_refused> <F_max raw> <working page FNV-1a> */
static void emit_load(uint32_t n, uint32_t verdict)
{
    const frac_ecu_xcp_counters *c = frac_ecu_xcp_counters_get(&frac_state_ecu_xcp);
    int32_t v[5];
    v[0] = (int32_t)verdict;
    v[1] = (int32_t)c->nvm_loaded;
    v[2] = (int32_t)c->nvm_refused;
    v[3] = frac_state_ecu_xcp.cal.force_limit;
    v[4] = (int32_t)working_hash();
    frac_emit_i32(n, v, 5u);
}

static void case_nvm(void)
{
    uint32_t n = 0u;
    uint32_t stored_hash;
    uint32_t which;
    nvm_ctx c;
    power_on();
    replay(k_store, (uint32_t)(sizeof k_store / sizeof k_store[0]), &n, 1);
    /* the port: STORE_CAL_REQ pending -> the image into its NVM -> done */
    FRAC_CHECK(frac_ecu_xcp_store_pending(&frac_state_ecu_xcp));
    (void)frac_report_cost("ecu_xcp_nvm_image", run_nvm_image, &c, 1u);
    FRAC_CHECK_EQ(c.out, FRAC_ECU_XCP_NVM_BYTES);
    frac_ecu_xcp_store_done(&frac_state_ecu_xcp);
    FRAC_CHECK(!frac_ecu_xcp_store_pending(&frac_state_ecu_xcp));
    stored_hash = working_hash();
    FRAC_CHECK(stored_hash != reference_hash());
    {
        int32_t v[4];
        v[0] = (int32_t)c.out;
        v[1] = get_i32(&s_rig.image[IMG_PAYLOAD_END]);
        v[2] = (int32_t)fnv(2166136261u, s_rig.image, FRAC_ECU_XCP_NVM_BYTES);
        v[3] = (int32_t)stored_hash;
        frac_emit_i32(n++, v, 4u);
    }
    /* the next power-on: the stored page becomes the working page, before the first step */
    power_on();
    FRAC_CHECK_EQ(working_hash(), reference_hash());
    c.image = s_rig.image;
    c.len = FRAC_ECU_XCP_NVM_BYTES;
    (void)frac_report_cost("ecu_xcp_nvm_load.ok", run_nvm_load, &c, 1u);
    FRAC_CHECK_EQ(c.out, FRAC_ECU_XCP_NVM_OK);
    FRAC_CHECK_EQ(working_hash(), stored_hash);
    FRAC_CHECK_EQ(frac_state_ecu_xcp.cal.force_limit, (int32_t)NEWTON(1500));
    FRAC_CHECK(frac_state_ecu_app.law.params == &frac_state_ecu_xcp.cal);
    emit_load(n++, c.out);
    replay(k_after_load, (uint32_t)(sizeof k_after_load / sizeof k_after_load[0]), &n, 1);
    /* stack of the load (another power-on, the same image) */
    power_on();
    c.out = 0xFFu;
    (void)frac_report_stack("ecu_xcp_nvm_load", run_nvm_load, &c);
    FRAC_CHECK_EQ(c.out, FRAC_ECU_XCP_NVM_OK);
    /* spoiled images: refused, each with its verdict, the working page left = the reference */
    for (which = 0u; which < (uint32_t)(sizeof k_spoiled / sizeof k_spoiled[0]); ++which) {
        memcpy(s_rig.bad, s_rig.image, sizeof s_rig.bad);
        c.image = s_rig.bad;
        c.len = spoil(which, s_rig.bad);
        power_on();
        {
            const frac_cost_result_t r = frac_cost_measure(run_nvm_load, &c, 1u);
            if (frac_cost_available()) {
                frac_out_cost_line("ecu_xcp_nvm_load", k_spoiled[which].label, "max", r.total_instr, r.total_instr, 1u);
            }
        }
        if (c.out != (uint32_t)k_spoiled[which].expect) {
            frac_out_str("# unexpected verdict for ");
            frac_out_str(k_spoiled[which].label);
            frac_out_eol();
        }
        FRAC_CHECK_EQ(c.out, k_spoiled[which].expect);
        FRAC_CHECK_EQ(frac_ecu_xcp_counters_get(&frac_state_ecu_xcp)->nvm_refused, 1u);
        FRAC_CHECK_EQ(working_hash(), reference_hash());
        FRAC_CHECK_EQ(frac_state_ecu_xcp.cal.force_limit, frac_default_params.force_limit);
        emit_load(n++, c.out);
    }
}

/* ---- seed & key: a wrong key, the lockout, and the stack of the deepest command paths ---------------- */

static const request k_lockout[] = {
    { "connect", 2u, { 0xFF, 0x00 }, RES, COST },
    { "get_seed_cal", 3u, { 0xF8, 0x00, FRAC_XCP_RES_CALPAG }, RES, STACK },
    { "unlock_wrong", 18u, { KEY_WRONG }, ERR(FRAC_XCP_ERR_ACCESS_LOCKED), COST },
    { "get_status_closed", 1u, { 0xFD }, NONE, COST },
    { "connect_again", 2u, { 0xFF, 0x00 }, RES, COST },
};
static const request k_locked_out = { "get_seed_locked_out", 3u, { 0xF8, 0x00, FRAC_XCP_RES_CALPAG },
                                      ERR(FRAC_XCP_ERR_RESOURCE_TEMPORARY_NOT_ACCESSIBLE), COST };
static const request k_unlock_after[] = {
    { "get_seed_after_lockout", 3u, { 0xF8, 0x00, FRAC_XCP_RES_CALPAG }, RES, COST },
    { "unlock_cal", 18u, { KEY_CAL }, RES, STACK },
    { "download_fmax_1500", 12u, { 0xED, 4u, 0, 0, A32(CAL(force_limit)), A32(NEWTON(1500)) }, RES, STACK },
    { "download_fmax_4001", 12u, { 0xED, 4u, 0, 0, A32(CAL(force_limit)), A32(NEWTON(4001)) },
      ERR(FRAC_XCP_ERR_OUT_OF_RANGE), STACK },
    { "set_page_reference", 4u, { 0xEB, 0x01, 0, FRAC_XCP_PAGE_REFERENCE }, RES, COST },
    { "set_page_working", 4u, { 0xEB, 0x01, 0, FRAC_XCP_PAGE_WORKING }, RES, STACK },
    { "set_mta_kd0", 8u, { 0xF6, 0, 0, 0, A32(KD_POINT(0)) }, RES, COST },
    { "checksum_kd_1028", 8u, { 0xF3, 0, 0, 0, A32(FRAC_ECU_XCP_CHECKSUM_MAX) }, RES, COST },
    { "checksum_too_big", 8u, { 0xF3, 0, 0, 0, A32(FRAC_ECU_XCP_CHECKSUM_MAX + 4u) }, ERR(FRAC_XCP_ERR_OUT_OF_RANGE), COST },
};

static void case_lockout(void)
{
    uint32_t n = 0u;
    uint32_t t0;
    const frac_ecu_xcp_counters *c = frac_ecu_xcp_counters_get(&frac_state_ecu_xcp);
    power_on();
    replay(k_lockout, (uint32_t)(sizeof k_lockout / sizeof k_lockout[0]), &n, 0);
    t0 = s_rig.now_us + XCP_AT_US; /* the wrong key's time: no seed before t0 + FRAC_ECU_XCP_LOCKOUT_US */
    request_one(&k_locked_out, t0 + FRAC_ECU_XCP_LOCKOUT_US - 1u, &n);
    s_rig.now_us = t0 + FRAC_ECU_XCP_LOCKOUT_US - XCP_AT_US;
    replay(k_unlock_after, (uint32_t)(sizeof k_unlock_after / sizeof k_unlock_after[0]), &n, 0);
    FRAC_CHECK_EQ(c->seeds, 2u);
    FRAC_CHECK_EQ(c->seeds_refused, 1u);
    FRAC_CHECK_EQ(frac_xcp_get_counters(&frac_state_ecu_xcp.xcp)->key_failures, 1u);
    FRAC_CHECK_EQ(frac_xcp_locked(&frac_state_ecu_xcp.xcp), FRAC_XCP_RES_DAQ);
    FRAC_CHECK_EQ(frac_state_ecu_xcp.cal.force_limit, (int32_t)NEWTON(1500));
}

const char frac_suite_name[] = "ecu-xcp-vectors";
const frac_case_t frac_suite_cases[] = {
    { "ecu_xcp_session", case_session, 0u },
    { "ecu_xcp_daq", case_daq, 0u },
    { "ecu_xcp_nvm", case_nvm, 0u },
    { "ecu_xcp_lockout", case_lockout, 0u },
};
const size_t frac_suite_count = sizeof frac_suite_cases / sizeof frac_suite_cases[0];
