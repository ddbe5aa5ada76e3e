/**
 * @file frac_ecu_xcp.c
 * @brief The ECU's XCP binding (frac_ecu_xcp.h): address map, calibration pages, seed & key, DAQ event.
 *
 * docs/xcp.md section 11 is the specification. The write rule (validate_and_commit): a write is
 * whole elements of writable characteristics, every element inside its generated raw limits
 * (frac_xcp_chars, the A2L's LOWER/UPPER_LIMIT) and on its quantum, and a FAM curve only while
 * the law runs on the reference page; otherwise nothing changes. An accepted write is copied to
 * the working page at once: the port handles XCP between two control steps, so the next step
 * sees all of it and no step sees part of it.
 */
#include "frac_ecu_xcp.h"

#include <stddef.h>
#include <string.h>

#include "frac_can.h"
#include "frac_guard.h"

/* XCP memory is read as it lies: the map's byte order is the target's, declared little endian in
 * the A2L (BYTE_ORDER MSB_LAST). Every FRAC target (x86-64 host, Cortex-M4, Cortex-M0+) is. */

static const uint8_t k_id_text[] = "FRAC ECU";
static const uint8_t k_id_a2l[] = "frac_ecu.a2l";
static const frac_xcp_id k_ids[] = {
    { 0u, (uint8_t)(sizeof k_id_text - 1u), k_id_text },
    { 1u, (uint8_t)(sizeof k_id_a2l - 1u), k_id_a2l },
};
static const uint8_t k_event_name[] = "control_step";

/** Domain bytes of the two CMAC inputs, so a seed can never be replayed as a key or vice versa. */
#define SEED_DOMAIN 0x53u /* 'S' */
#define KEY_DOMAIN 0x4Bu  /* 'K' */

static void count(uint32_t *c)
{
    if (*c != UINT32_MAX) {
        ++*c;
    }
}

static void put_u32le(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static uint32_t get_u32le(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

/* ------------------------------------------------------------------------ */
/* Pages                                                                     */
/* ------------------------------------------------------------------------ */

/* The writable bytes of region `region` of the working page (NULL for the measurements). */
static uint8_t *working_bytes(frac_ecu_xcp *ex, uint32_t region)
{
    if (region == FRAC_XCP_REGION_CAL) {
        return (uint8_t *)&ex->cal + FRAC_XCP_MAP_CAL_FIRST;
    }
    if (region == FRAC_XCP_REGION_FAM_LAMBDA) {
        return (uint8_t *)ex->fam_lambda;
    }
    if (region == FRAC_XCP_REGION_FAM_KD) {
        return (uint8_t *)ex->fam_kd;
    }
    return NULL;
}

/* Element `e` of characteristic `c` in the bytes at p (the characteristic's first byte). */
static int64_t element(const frac_xcp_char *c, const uint8_t *p, uint32_t e)
{
    if (c->size == 8u) {
        int64_t v;
        memcpy(&v, p + 8u * e, sizeof v);
        return v;
    } else {
        int32_t v;
        memcpy(&v, p + 4u * e, sizeof v);
        return v;
    }
}

/* Element value v is allowed for c (limits, quantum, rho_hat_max >= rho_hat_initial). */
static bool element_ok(const frac_ecu_xcp *ex, const frac_xcp_char *c, int64_t v)
{
    if (v < c->min || v > c->max || (c->quantum > 1 && (v % c->quantum) != 0)) {
        return false;
    }
    return (c->flags & FRAC_XCP_CHAR_GE_RHO_HAT_0) == 0u || v >= (int64_t)ex->cal.rho_hat_initial;
}

/* Every writable element of the working page is inside its limits and on its quantum. */
static bool working_page_in_limits(const frac_ecu_xcp *ex)
{
    uint32_t i;
    for (i = 0u; i < FRAC_XCP_CHAR_COUNT; ++i) {
        const frac_xcp_char *c = &frac_xcp_chars[i];
        const uint8_t *base = ex->regions[c->region].data + c->offset;
        uint32_t e;
        if ((c->flags & FRAC_XCP_CHAR_WRITABLE) == 0u) {
            continue; /* read-only: only ever the reference's value */
        }
        for (e = 0u; e < c->count; ++e) {
            if (!element_ok(ex, c, element(c, base, e))) {
                return false;
            }
        }
    }
    return true;
}

/* The whole working page is a parameter set the ECU may run on. */
static bool working_page_ok(const frac_ecu_xcp *ex)
{
    return working_page_in_limits(ex) && frac_params_check(&ex->cal) == FRAC_STATUS_OK;
}

static frac_xcp_hook_result validate_and_commit(void *ctx, uint32_t region, uint32_t offset, const uint8_t *data,
                                                uint32_t len)
{
    frac_ecu_xcp *ex = (frac_ecu_xcp *)ctx;
    uint8_t *dst = working_bytes(ex, region);
    uint8_t saved[FRAC_XCP_PACKET_MAX];
    uint32_t covered = 0u;
    uint32_t i;
    /* live: the law runs on the working page, so a write must be whole values (one DOWNLOAD = one
     * step boundary); offline (law on the reference page): any bytes, the switch back validates all */
    const bool live = frac_xcp_ecu_page(&ex->xcp) == FRAC_XCP_PAGE_WORKING;
    if (dst == NULL || len == 0u || len > sizeof saved) {
        count(&ex->counters.writes_read_only);
        return FRAC_XCP_HOOK_PROTECTED;
    }
    for (i = 0u; i < FRAC_XCP_CHAR_COUNT; ++i) {
        const frac_xcp_char *c = &frac_xcp_chars[i];
        const uint32_t c_end = (uint32_t)c->offset + (uint32_t)c->count * c->size;
        const uint32_t lo = (offset > c->offset) ? offset : c->offset;
        const uint32_t hi = (offset + len < c_end) ? offset + len : c_end;
        uint32_t e;
        uint32_t first;
        if (c->region != region || lo >= hi) {
            continue;
        }
        if ((c->flags & FRAC_XCP_CHAR_WRITABLE) == 0u) {
            count(&ex->counters.writes_read_only);
            return FRAC_XCP_HOOK_PROTECTED;
        }
        if (live && (c->flags & FRAC_XCP_CHAR_CURVE) != 0u) {
            count(&ex->counters.writes_curve_live);
            return FRAC_XCP_HOOK_PROTECTED;
        }
        if (live && ((lo - c->offset) % c->size != 0u || (hi - c->offset) % c->size != 0u)) {
            count(&ex->counters.writes_misaligned); /* part of an element would tear a value the law uses */
            return FRAC_XCP_HOOK_REJECTED;
        }
        /* every complete element inside the write (offline: the page switch checks the rest) */
        first = (lo - c->offset + c->size - 1u) / c->size;
        for (e = first; c->offset + (e + 1u) * c->size <= hi; ++e) {
            if (!element_ok(ex, c, element(c, data + (c->offset + e * c->size - offset), 0u))) {
                count(&ex->counters.writes_out_of_limits);
                return FRAC_XCP_HOOK_REJECTED;
            }
        }
        covered += hi - lo;
    }
    if (covered != len) {
        count(&ex->counters.writes_read_only); /* bytes of no characteristic */
        return FRAC_XCP_HOOK_PROTECTED;
    }
    memcpy(saved, dst + offset, len);
    memcpy(dst + offset, data, len);
    if (live && frac_params_check(&ex->cal) != FRAC_STATUS_OK) { /* never with the generated limits: a net */
        memcpy(dst + offset, saved, len);
        count(&ex->counters.writes_out_of_limits);
        return FRAC_XCP_HOOK_REJECTED;
    }
    return FRAC_XCP_HOOK_OK;
}

/* Working page = reference page (every calibration region). */
static void working_from_reference(frac_ecu_xcp *ex)
{
    uint32_t r;
    for (r = 0u; r < FRAC_XCP_REGION_MEAS; ++r) {
        memcpy(working_bytes(ex, r), ex->regions[r].reference, ex->regions[r].length);
    }
}

static frac_xcp_hook_result copy_cal_page(void *ctx, uint8_t src_page, uint8_t dst_page)
{
    frac_ecu_xcp *ex = (frac_ecu_xcp *)ctx;
    if (dst_page != FRAC_XCP_PAGE_WORKING) {
        return FRAC_XCP_HOOK_PROTECTED;
    }
    if (src_page == FRAC_XCP_PAGE_REFERENCE) {
        working_from_reference(ex);
    }
    return FRAC_XCP_HOOK_OK; /* working -> working: nothing to do */
}

static frac_xcp_hook_result set_ecu_page(void *ctx, uint8_t page)
{
    frac_ecu_xcp *ex = (frac_ecu_xcp *)ctx;
    if (page == FRAC_XCP_PAGE_REFERENCE) {
        ex->app->law.params = ex->reference;
    } else if (working_page_ok(ex)) {
        ex->app->law.params = &ex->cal;
    } else {
        count(&ex->counters.page_switch_refused);
        return FRAC_XCP_HOOK_REJECTED;
    }
    count(&ex->counters.page_switches);
    return FRAC_XCP_HOOK_OK;
}

static frac_xcp_hook_result store_cal(void *ctx)
{
    frac_ecu_xcp *ex = (frac_ecu_xcp *)ctx;
    if (ex->no_store) {
        count(&ex->counters.stores_refused);
        return FRAC_XCP_HOOK_REJECTED;
    }
    if (ex->store_pending) {
        return FRAC_XCP_HOOK_BUSY;
    }
    ex->store_pending = true;
    count(&ex->counters.stores);
    return FRAC_XCP_HOOK_OK;
}

/* ------------------------------------------------------------------------ */
/* Seed & key: AES-128-CMAC under the calibration key                        */
/* ------------------------------------------------------------------------ */

static uint32_t get_seed(void *ctx, uint8_t resource, uint8_t *seed, uint32_t max_len)
{
    frac_ecu_xcp *ex = (frac_ecu_xcp *)ctx;
    uint8_t msg[2u + FRAC_ECU_XCP_SEED_BYTES + 8u];
    uint8_t mac[FRAC_CMAC_MAC_BYTES];
    if (ex->lockout) {
        if ((uint32_t)(ex->now_us - ex->lockout_start_us) < FRAC_ECU_XCP_LOCKOUT_US) {
            count(&ex->counters.seeds_refused);
            return 0u;
        }
        ex->lockout = false;
    }
    if (max_len < FRAC_ECU_XCP_SEED_BYTES) {
        return 0u;
    }
    /* seed = CMAC_K('S' | resource | boot nonce | seed counter | time): unpredictable without K,
     * never the same twice in one boot (counter) nor across boots (nonce). */
    msg[0] = SEED_DOMAIN;
    msg[1] = resource;
    memcpy(&msg[2], ex->nonce, FRAC_ECU_XCP_SEED_BYTES);
    put_u32le(&msg[2u + FRAC_ECU_XCP_SEED_BYTES], ex->seed_counter);
    put_u32le(&msg[6u + FRAC_ECU_XCP_SEED_BYTES], ex->now_us);
    ++ex->seed_counter;
    frac_cmac(&ex->key, msg, sizeof msg, mac);
    memcpy(seed, mac, FRAC_ECU_XCP_SEED_BYTES);
    count(&ex->counters.seeds);
    return FRAC_ECU_XCP_SEED_BYTES;
}

static uint32_t compute_key(void *ctx, uint8_t resource, const uint8_t *seed, uint32_t seed_len, uint8_t *key,
                            uint32_t max_len)
{
    frac_ecu_xcp *ex = (frac_ecu_xcp *)ctx;
    uint8_t msg[2u + FRAC_XCP_SEED_MAX];
    uint8_t mac[FRAC_CMAC_MAC_BYTES];
    if (seed_len > FRAC_XCP_SEED_MAX || max_len < FRAC_ECU_XCP_KEY_BYTES) {
        return 0u;
    }
    /* key = CMAC_K('K' | resource | seed) */
    msg[0] = KEY_DOMAIN;
    msg[1] = resource;
    memcpy(&msg[2], seed, seed_len);
    frac_cmac(&ex->key, msg, 2u + seed_len, mac);
    memcpy(key, mac, FRAC_ECU_XCP_KEY_BYTES);
    memset(mac, 0, sizeof mac);
    return FRAC_ECU_XCP_KEY_BYTES;
}

/* ------------------------------------------------------------------------ */
/* Transmit                                                                  */
/* ------------------------------------------------------------------------ */

static int send_packet(frac_ecu_xcp *ex, const uint8_t *packet, uint32_t len)
{
    frac_can_frame f;
    if (!frac_xcp_can_pack(&ex->tl, packet, len, &f) || ex->port.send(ex->port.ctx, &f) != 0) {
        count(&ex->counters.tx_failed);
        return 1;
    }
    return 0;
}

static int send_dto(void *ctx, const uint8_t *packet, uint32_t len)
{
    return send_packet((frac_ecu_xcp *)ctx, packet, len);
}

/* ------------------------------------------------------------------------ */
/* Entry points                                                              */
/* ------------------------------------------------------------------------ */

bool frac_ecu_xcp_init(frac_ecu_xcp *ex, frac_app *app, const frac_params *reference, const frac_port *port,
                       const uint8_t key[FRAC_ECU_XCP_KEY_BYTES], const uint8_t nonce[FRAC_ECU_XCP_SEED_BYTES])
{
    frac_xcp_port xp;
    uint32_t r;
    if (ex == NULL) {
        return false;
    }
    memset(ex, 0, sizeof *ex);
    if (app == NULL || reference == NULL || port == NULL || port->send == NULL || key == NULL || nonce == NULL ||
        frac_params_check(reference) != FRAC_STATUS_OK) {
        return false;
    }
    ex->app = app;
    ex->reference = reference;
    ex->port = *port;
    frac_cmac_key_init(&ex->key, key);
    memcpy(ex->nonce, nonce, sizeof ex->nonce);

    /* working page = reference page */
    ex->cal = *reference;
    memcpy(ex->fam_lambda, reference->fam_lambda, sizeof ex->fam_lambda);
    memcpy(ex->fam_kd, reference->fam_kd, sizeof ex->fam_kd);
    ex->cal.fam_lambda = ex->fam_lambda;
    ex->cal.fam_kd = ex->fam_kd;

    ex->regions[FRAC_XCP_REGION_CAL].address = FRAC_XCP_MAP_CAL_ADDRESS + FRAC_XCP_MAP_CAL_FIRST;
    ex->regions[FRAC_XCP_REGION_CAL].length = FRAC_XCP_MAP_CAL_END - FRAC_XCP_MAP_CAL_FIRST;
    ex->regions[FRAC_XCP_REGION_CAL].reference = (const uint8_t *)reference + FRAC_XCP_MAP_CAL_FIRST;
    ex->regions[FRAC_XCP_REGION_FAM_LAMBDA].address = FRAC_XCP_MAP_FAM_LAMBDA_ADDRESS;
    ex->regions[FRAC_XCP_REGION_FAM_LAMBDA].length = (uint32_t)sizeof ex->fam_lambda;
    ex->regions[FRAC_XCP_REGION_FAM_LAMBDA].reference = (const uint8_t *)reference->fam_lambda;
    ex->regions[FRAC_XCP_REGION_FAM_KD].address = FRAC_XCP_MAP_FAM_KD_ADDRESS;
    ex->regions[FRAC_XCP_REGION_FAM_KD].length = (uint32_t)sizeof ex->fam_kd;
    ex->regions[FRAC_XCP_REGION_FAM_KD].reference = (const uint8_t *)reference->fam_kd;
    for (r = 0u; r < FRAC_XCP_REGION_MEAS; ++r) {
        ex->regions[r].data = working_bytes(ex, r);
        ex->regions[r].access = FRAC_XCP_ACCESS_READ | FRAC_XCP_ACCESS_WRITE;
    }
    ex->regions[FRAC_XCP_REGION_MEAS].address = FRAC_XCP_MAP_MEAS_ADDRESS;
    ex->regions[FRAC_XCP_REGION_MEAS].length = (uint32_t)sizeof ex->meas;
    ex->regions[FRAC_XCP_REGION_MEAS].data = (const uint8_t *)&ex->meas;
    ex->regions[FRAC_XCP_REGION_MEAS].access = FRAC_XCP_ACCESS_READ | FRAC_XCP_ACCESS_DAQ;

    ex->cfg.regions = ex->regions;
    ex->cfg.region_count = FRAC_XCP_REGION_COUNT;
    ex->cfg.ids = k_ids;
    ex->cfg.id_count = (uint32_t)(sizeof k_ids / sizeof k_ids[0]);
    ex->cfg.event_name = k_event_name;
    ex->cfg.event_name_length = (uint8_t)(sizeof k_event_name - 1u);
    ex->cfg.event_cycle = (uint8_t)FRAC_CAN_ACTUATOR_CMD_CYCLE_TIME_MS;
    ex->cfg.event_unit = FRAC_XCP_UNIT_1MS;
    ex->cfg.max_cto = FRAC_XCP_PACKET_MAX;
    ex->cfg.max_dto = FRAC_XCP_PACKET_MAX;
    ex->cfg.protect = FRAC_XCP_RES_ALL;
    ex->cfg.checksum_max = FRAC_ECU_XCP_CHECKSUM_MAX;
    ex->cfg.daq_cells = ex->cells;
    ex->cfg.daq_cell_count = FRAC_ECU_XCP_DAQ_CELLS;

    ex->tl.request_id = FRAC_CAN_XCP_REQUEST_FRAME_ID;
    ex->tl.response_id = FRAC_CAN_XCP_RESPONSE_FRAME_ID;
    ex->tl.extended = false;
    ex->tl.fd = true;
    ex->tl.max_dlc_required = false;
    ex->tl.padding = 0u;

    memset(&xp, 0, sizeof xp);
    xp.ctx = ex;
    xp.send_dto = send_dto;
    xp.get_seed = get_seed;
    xp.compute_key = compute_key;
    xp.validate_and_commit = validate_and_commit;
    xp.copy_cal_page = copy_cal_page;
    xp.set_ecu_page = set_ecu_page;
    xp.store_cal = store_cal;
    if (!frac_xcp_init(&ex->xcp, &ex->cfg, &xp)) {
        frac_cmac_key_wipe(&ex->key);
        return false;
    }
    app->law.params = &ex->cal; /* the same numbers as *reference: the outputs do not change */
    ex->ready = true;
    return true;
}

bool frac_ecu_xcp_on_frame(frac_ecu_xcp *ex, const frac_can_frame *f, uint32_t now_us)
{
    frac_can_frame out;
    uint32_t failures;
    if (ex == NULL || !ex->ready || f == NULL || f->id != ex->tl.request_id ||
        (f->flags & (FRAC_CAN_FLAG_EXT | FRAC_CAN_FLAG_ERR)) != 0u) {
        return false;
    }
    count(&ex->counters.frames);
    if (!frac_xcp_can_is_request(&ex->tl, f)) {
        count(&ex->counters.bad_frames);
        return true;
    }
    ex->now_us = now_us;
    failures = frac_xcp_get_counters(&ex->xcp)->key_failures;
    if (frac_xcp_can_on_frame(&ex->xcp, &ex->tl, f, &out, now_us) && ex->port.send(ex->port.ctx, &out) != 0) {
        count(&ex->counters.tx_failed);
    }
    if (frac_xcp_get_counters(&ex->xcp)->key_failures != failures) {
        ex->lockout = true; /* a wrong key: no seed for FRAC_ECU_XCP_LOCKOUT_US */
        ex->lockout_start_us = now_us;
    }
    return true;
}

void frac_ecu_xcp_step_done(frac_ecu_xcp *ex, uint32_t timestamp_us)
{
    frac_xcp_meas *m;
    const frac_app *app;
    uint32_t i;
    if (ex == NULL || !ex->ready) {
        return;
    }
    m = &ex->meas;
    app = ex->app;
    for (i = 0u; i < FRAC_N_CORNERS; ++i) {
        const frac_corner *c = &app->law.corner[i];
        m->sigma[i] = c->sigma;
        m->lambda[i] = c->lambda;
        m->kd[i] = c->kd;
        m->rho_hat[i] = c->rho_hat;
        m->rho_d[i] = c->rho_d;
        m->s_int[i] = c->s_int;
        m->x_tilde[i] = c->x_tilde;
        m->force[i] = c->force;
        m->law_status[i] = c->status;
        m->deflection[i] = app->corner[i].sample.deflection;
        m->deflection_rate[i] = app->corner[i].sample.deflection_rate;
        m->velocity[i] = app->corner[i].sample.velocity;
        m->force_cmd[i] = app->corner[i].out.force; /* the ActuatorCmd force (after the output stage) */
        m->corner_state[i] = (uint8_t)app->corner[i].state;
    }
    m->cycle_counter = app->cycle_counter;
    m->mode = (uint8_t)app->law.mode;
    m->ecu_page = frac_xcp_ecu_page(&ex->xcp);
    count(&ex->counters.steps);
    (void)frac_xcp_daq_event(&ex->xcp, FRAC_XCP_EVENT_CONTROL_STEP, timestamp_us);
}

bool frac_ecu_xcp_store_pending(const frac_ecu_xcp *ex)
{
    return ex != NULL && ex->store_pending;
}

void frac_ecu_xcp_disable_store(frac_ecu_xcp *ex)
{
    if (ex != NULL) {
        ex->no_store = true;
    }
}

void frac_ecu_xcp_store_done(frac_ecu_xcp *ex)
{
    if (ex != NULL && ex->ready && ex->store_pending) {
        ex->store_pending = false;
        frac_xcp_store_cal_done(&ex->xcp);
    }
}

const uint8_t *frac_ecu_xcp_page_region(const frac_ecu_xcp *ex, uint32_t region, uint32_t *length)
{
    if (ex == NULL || !ex->ready || length == NULL || region >= FRAC_XCP_REGION_MEAS) {
        return NULL;
    }
    *length = ex->regions[region].length;
    return ex->regions[region].data;
}

const frac_ecu_xcp_counters *frac_ecu_xcp_counters_get(const frac_ecu_xcp *ex)
{
    return &ex->counters;
}

/* ------------------------------------------------------------------------ */
/* The calibration image in non-volatile memory                              */
/* ------------------------------------------------------------------------ */

/* Byte `offset` of region `region` belongs to a writable characteristic. */
static bool byte_writable(uint32_t region, uint32_t offset)
{
    uint32_t i;
    for (i = 0u; i < FRAC_XCP_CHAR_COUNT; ++i) {
        const frac_xcp_char *c = &frac_xcp_chars[i];
        if (c->region == region && offset >= c->offset && offset < (uint32_t)c->offset + (uint32_t)c->count * c->size) {
            return (c->flags & FRAC_XCP_CHAR_WRITABLE) != 0u;
        }
    }
    return false; /* padding between characteristics */
}

uint32_t frac_ecu_xcp_nvm_image(const frac_ecu_xcp *ex, uint8_t *out, uint32_t max_len)
{
    uint32_t r;
    uint32_t at = FRAC_ECU_XCP_NVM_HEADER_BYTES;
    if (ex == NULL || !ex->ready || out == NULL || max_len < FRAC_ECU_XCP_NVM_BYTES) {
        return 0u;
    }
    put_u32le(&out[0], FRAC_ECU_XCP_NVM_MAGIC_WORD);
    put_u32le(&out[4], FRAC_ECU_XCP_NVM_FORMAT_VERSION); /* format (u16) + reserved 0 (u16) */
    put_u32le(&out[8], ex->reference->version);
    put_u32le(&out[12], FRAC_ECU_XCP_NVM_PAYLOAD_BYTES);
    for (r = 0u; r < FRAC_XCP_REGION_MEAS; ++r) {
        memcpy(&out[at], ex->regions[r].data, ex->regions[r].length);
        at += ex->regions[r].length;
    }
    put_u32le(&out[at], frac_guard_crc32(out, at));
    return at + 4u;
}

frac_ecu_xcp_nvm_result frac_ecu_xcp_nvm_load(frac_ecu_xcp *ex, const uint8_t *image, uint32_t len)
{
    frac_ecu_xcp_nvm_result verdict = FRAC_ECU_XCP_NVM_OK;
    const uint32_t payload_end = FRAC_ECU_XCP_NVM_HEADER_BYTES + FRAC_ECU_XCP_NVM_PAYLOAD_BYTES;
    uint32_t r;
    uint32_t at = FRAC_ECU_XCP_NVM_HEADER_BYTES;
    if (ex == NULL || !ex->ready) {
        return FRAC_ECU_XCP_NVM_NOT_READY;
    }
    if (image == NULL || len != FRAC_ECU_XCP_NVM_BYTES) {
        verdict = FRAC_ECU_XCP_NVM_SIZE;
    } else if (get_u32le(&image[0]) != FRAC_ECU_XCP_NVM_MAGIC_WORD) {
        verdict = FRAC_ECU_XCP_NVM_MAGIC;
    } else if (get_u32le(&image[4]) != FRAC_ECU_XCP_NVM_FORMAT_VERSION) {
        verdict = FRAC_ECU_XCP_NVM_FORMAT;
    } else if (get_u32le(&image[8]) != ex->reference->version) {
        verdict = FRAC_ECU_XCP_NVM_PARAMS_VERSION;
    } else if (get_u32le(&image[12]) != FRAC_ECU_XCP_NVM_PAYLOAD_BYTES) {
        verdict = FRAC_ECU_XCP_NVM_SIZE;
    } else if (get_u32le(&image[payload_end]) != frac_guard_crc32(image, payload_end)) {
        verdict = FRAC_ECU_XCP_NVM_CRC;
    } else {
        /* read-only bytes (derived constants, padding) = this build's reference: same calibration */
        for (r = 0u; r < FRAC_XCP_REGION_MEAS && verdict == FRAC_ECU_XCP_NVM_OK; ++r) {
            uint32_t i;
            for (i = 0u; i < ex->regions[r].length; ++i) {
                if (image[at + i] != ex->regions[r].reference[i] && !byte_writable(r, i)) {
                    verdict = FRAC_ECU_XCP_NVM_READ_ONLY;
                    break;
                }
            }
            at += ex->regions[r].length;
        }
    }
    if (verdict == FRAC_ECU_XCP_NVM_OK) {
        at = FRAC_ECU_XCP_NVM_HEADER_BYTES;
        for (r = 0u; r < FRAC_XCP_REGION_MEAS; ++r) {
            memcpy(working_bytes(ex, r), &image[at], ex->regions[r].length);
            at += ex->regions[r].length;
        }
        if (!working_page_in_limits(ex)) {
            verdict = FRAC_ECU_XCP_NVM_LIMITS;
        } else if (frac_params_check(&ex->cal) != FRAC_STATUS_OK) {
            verdict = FRAC_ECU_XCP_NVM_PARAMS;
        } else {
            /* valid: the stored page is the working page from the next step on */
        }
        if (verdict != FRAC_ECU_XCP_NVM_OK) {
            working_from_reference(ex); /* nothing of a refused image stays */
        }
    }
    count((verdict == FRAC_ECU_XCP_NVM_OK) ? &ex->counters.nvm_loaded : &ex->counters.nvm_refused);
    return verdict;
}

const char *frac_ecu_xcp_nvm_describe(frac_ecu_xcp_nvm_result r)
{
#define FRAC_ECU_XCP_NVM_AS_TEXT(name, text) text,
    static const char *const k_text[] = { FRAC_ECU_XCP_NVM_RESULTS(FRAC_ECU_XCP_NVM_AS_TEXT) };
#undef FRAC_ECU_XCP_NVM_AS_TEXT
    return ((uint32_t)r < (uint32_t)FRAC_ECU_XCP_NVM_RESULT_COUNT) ? k_text[r] : "unknown verdict";
}
