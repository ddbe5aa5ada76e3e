/**
 * xcp_rig.h — test rig of the XCP slave (firmware/src/frac_xcp.c): an address map over test
 * memory, a fake port that records every hook call, and request helpers. Shared by test_xcp.c
 * and test_xcp_fuzz.c.
 *
 * Map (address extension 0):
 *   0x1000  64 B  meas[]       READ | DAQ          measurement RAM (changes between events)
 *   0x2000  32 B  cal_work[]   READ | WRITE | DAQ  calibration, paged: reference page cal_ref[]
 *   0x3000  16 B  rom[]        READ                read-only constants (no DAQ), a copy of k_rom
 * Each array is flanked by 16 guard bytes of RIG_BAD_BYTE (test_xcp_fuzz.c: no read returns one).
 * Fake port: seed = 8 bytes from a counter; key = seed[i] ^ 0xA5 rotated by i; validate_and_commit
 * rejects any write containing 0xEE ("outside the A2L limits") and otherwise copies into
 * cal_work; copy_cal_page copies cal_ref into cal_work.
 */
#ifndef XCP_RIG_H
#define XCP_RIG_H

#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "frac_xcp.h"

#define RIG_MEAS_ADDR 0x1000u
#define RIG_CAL_ADDR 0x2000u
#define RIG_ROM_ADDR 0x3000u
#define RIG_MEAS_LEN 64u
#define RIG_CAL_LEN 32u
#define RIG_ROM_LEN 16u
#define RIG_SEED_LEN 8u
#define RIG_DAQ_CELLS 48u
#define RIG_MAX_DTOS 4096u
#define RIG_BAD_BYTE 0xEEu /* outside the rig's limits: validate_and_commit refuses it; also the guard value */
#define RIG_GUARD 16u

typedef struct {
    uint8_t bytes[FRAC_XCP_PACKET_MAX];
    uint32_t len;
} rig_packet;

typedef struct {
    frac_xcp x;
    frac_xcp_config cfg;
    frac_xcp_port port;
    frac_xcp_region regions[3];
    frac_xcp_id ids[2];
    frac_xcp_daq_cell cells[RIG_DAQ_CELLS];
    /* the memory, each array flanked by guard bytes RIG_BAD_BYTE that no read may return */
    uint8_t guard0[RIG_GUARD];
    uint8_t meas[RIG_MEAS_LEN];
    uint8_t guard1[RIG_GUARD];
    uint8_t cal_work[RIG_CAL_LEN];
    uint8_t guard2[RIG_GUARD];
    uint8_t cal_ref[RIG_CAL_LEN];
    uint8_t guard3[RIG_GUARD];
    uint8_t rom[RIG_ROM_LEN];
    uint8_t guard4[RIG_GUARD];
    /* what the port saw */
    uint32_t seeds_given;
    bool refuse_seed;
    uint32_t commits;          /* validate_and_commit calls that applied */
    uint32_t commit_calls;     /* all validate_and_commit calls */
    uint32_t last_region, last_offset, last_len;
    uint32_t copies;
    uint32_t ecu_page_calls;
    uint8_t ecu_page;
    bool refuse_ecu_page;
    uint32_t stores;
    bool refuse_dto;
    rig_packet dtos[RIG_MAX_DTOS];
    uint32_t n_dtos;
    /* last response */
    uint8_t res[FRAC_XCP_PACKET_MAX];
    uint32_t res_len;
} xcp_rig;

static const uint8_t k_rom[RIG_ROM_LEN] = { 'F', 'R', 'A', 'C', 0x10, 0x20, 0x30, 0x40,
                                            0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08 };
static const uint8_t k_id_text[] = "FRAC test ECU";
static const uint8_t k_id_a2l[] = "frac";
static const uint8_t k_event_name[] = "control_step";

static int rig_send_dto(void *ctx, const uint8_t *packet, uint32_t len)
{
    xcp_rig *r = (xcp_rig *)ctx;
    if (r->refuse_dto || r->n_dtos >= RIG_MAX_DTOS || len > FRAC_XCP_PACKET_MAX) {
        return -1;
    }
    memcpy(r->dtos[r->n_dtos].bytes, packet, len);
    r->dtos[r->n_dtos].len = len;
    ++r->n_dtos;
    return 0;
}

static uint32_t rig_get_seed(void *ctx, uint8_t resource, uint8_t *seed, uint32_t max_len)
{
    xcp_rig *r = (xcp_rig *)ctx;
    uint32_t i;
    if (r->refuse_seed || max_len < RIG_SEED_LEN) {
        return 0u;
    }
    ++r->seeds_given;
    for (i = 0u; i < RIG_SEED_LEN; ++i) {
        seed[i] = (uint8_t)(0x31u * (i + 1u) + 7u * r->seeds_given + resource);
    }
    return RIG_SEED_LEN;
}

static uint8_t rig_key_byte(const uint8_t *seed, uint32_t i)
{
    const uint32_t v = (uint32_t)(seed[i] ^ 0xA5u);
    const uint32_t s = i % 8u;
    return (uint8_t)(((v << s) | (v >> ((8u - s) % 8u))) & 0xFFu);
}

static uint32_t rig_compute_key(void *ctx, uint8_t resource, const uint8_t *seed, uint32_t seed_len, uint8_t *key,
                                uint32_t max_len)
{
    uint32_t i;
    (void)ctx;
    (void)resource;
    if (seed_len > max_len) {
        return 0u;
    }
    for (i = 0u; i < seed_len; ++i) {
        key[i] = rig_key_byte(seed, i);
    }
    return seed_len;
}

static frac_xcp_hook_result rig_commit(void *ctx, uint32_t region, uint32_t offset, const uint8_t *data,
                                       uint32_t len)
{
    xcp_rig *r = (xcp_rig *)ctx;
    uint32_t i;
    ++r->commit_calls;
    r->last_region = region;
    r->last_offset = offset;
    r->last_len = len;
    if (region != 1u || offset + len > RIG_CAL_LEN) {
        return FRAC_XCP_HOOK_PROTECTED; /* the rig only calibrates cal_work */
    }
    for (i = 0u; i < len; ++i) {
        if (data[i] == RIG_BAD_BYTE) {
            return FRAC_XCP_HOOK_REJECTED; /* all or nothing: nothing copied */
        }
    }
    memcpy(&r->cal_work[offset], data, len);
    ++r->commits;
    return FRAC_XCP_HOOK_OK;
}

static frac_xcp_hook_result rig_copy_page(void *ctx, uint8_t src, uint8_t dst)
{
    xcp_rig *r = (xcp_rig *)ctx;
    ++r->copies;
    if (src == FRAC_XCP_PAGE_REFERENCE && dst == FRAC_XCP_PAGE_WORKING) {
        memcpy(r->cal_work, r->cal_ref, RIG_CAL_LEN);
    }
    return FRAC_XCP_HOOK_OK;
}

static frac_xcp_hook_result rig_set_ecu_page(void *ctx, uint8_t page)
{
    xcp_rig *r = (xcp_rig *)ctx;
    ++r->ecu_page_calls;
    if (r->refuse_ecu_page) {
        return FRAC_XCP_HOOK_REJECTED;
    }
    r->ecu_page = page;
    return FRAC_XCP_HOOK_OK;
}

static frac_xcp_hook_result rig_store(void *ctx)
{
    xcp_rig *r = (xcp_rig *)ctx;
    ++r->stores;
    return FRAC_XCP_HOOK_OK;
}

/* A fresh rig: memory patterned, slave initialised (max_cto = max_dto = cto), resources `protect` locked. */
static bool rig_init(xcp_rig *r, uint8_t cto, uint8_t protect)
{
    uint32_t i;
    memset(r, 0, sizeof *r);
    memset(r->guard0, RIG_BAD_BYTE, RIG_GUARD);
    memset(r->guard1, RIG_BAD_BYTE, RIG_GUARD);
    memset(r->guard2, RIG_BAD_BYTE, RIG_GUARD);
    memset(r->guard3, RIG_BAD_BYTE, RIG_GUARD);
    memset(r->guard4, RIG_BAD_BYTE, RIG_GUARD);
    memcpy(r->rom, k_rom, RIG_ROM_LEN);
    for (i = 0u; i < RIG_MEAS_LEN; ++i) {
        r->meas[i] = (uint8_t)(i * 3u + 1u);
    }
    for (i = 0u; i < RIG_CAL_LEN; ++i) {
        r->cal_ref[i] = (uint8_t)(0x80u + i);
        r->cal_work[i] = r->cal_ref[i];
    }
    r->regions[0] = (frac_xcp_region){ RIG_MEAS_ADDR, RIG_MEAS_LEN, r->meas, NULL,
                                       FRAC_XCP_ACCESS_READ | FRAC_XCP_ACCESS_DAQ };
    r->regions[1] = (frac_xcp_region){ RIG_CAL_ADDR, RIG_CAL_LEN, r->cal_work, r->cal_ref,
                                       FRAC_XCP_ACCESS_READ | FRAC_XCP_ACCESS_WRITE | FRAC_XCP_ACCESS_DAQ };
    r->regions[2] = (frac_xcp_region){ RIG_ROM_ADDR, RIG_ROM_LEN, r->rom, NULL, FRAC_XCP_ACCESS_READ };
    r->ids[0] = (frac_xcp_id){ 0u, (uint8_t)(sizeof k_id_text - 1u), k_id_text };
    r->ids[1] = (frac_xcp_id){ 1u, (uint8_t)(sizeof k_id_a2l - 1u), k_id_a2l };
    r->cfg.regions = r->regions;
    r->cfg.region_count = 3u;
    r->cfg.ids = r->ids;
    r->cfg.id_count = 2u;
    r->cfg.event_name = k_event_name;
    r->cfg.event_name_length = (uint8_t)(sizeof k_event_name - 1u);
    r->cfg.event_cycle = 1u;
    r->cfg.event_unit = FRAC_XCP_UNIT_1MS;
    r->cfg.max_cto = cto;
    r->cfg.max_dto = cto;
    r->cfg.protect = protect;
    r->cfg.checksum_max = 64u;
    r->cfg.daq_cells = r->cells;
    r->cfg.daq_cell_count = RIG_DAQ_CELLS;
    r->port.ctx = r;
    r->port.send_dto = rig_send_dto;
    r->port.get_seed = rig_get_seed;
    r->port.compute_key = rig_compute_key;
    r->port.validate_and_commit = rig_commit;
    r->port.copy_cal_page = rig_copy_page;
    r->port.set_ecu_page = rig_set_ecu_page;
    r->port.store_cal = rig_store;
    return frac_xcp_init(&r->x, &r->cfg, &r->port);
}

/* One request; the response is in r->res[0..r->res_len). */
static uint32_t rig_cmd_n(xcp_rig *r, const uint8_t *req, uint32_t len)
{
    memset(r->res, 0xCC, sizeof r->res);
    r->res_len = frac_xcp_command(&r->x, req, len, r->res, 12345u);
    return r->res_len;
}

#define RIG_CMD(r, ...) \
    rig_cmd_n((r), (const uint8_t[]){ __VA_ARGS__ }, (uint32_t)sizeof((const uint8_t[]){ __VA_ARGS__ }))

/* The four address bytes of a little-endian address. */
#define RIG_A32(a) (uint8_t)((a) & 0xFFu), (uint8_t)(((a) >> 8) & 0xFFu), (uint8_t)(((a) >> 16) & 0xFFu), \
                   (uint8_t)(((a) >> 24) & 0xFFu)

/* GET_SEED (in as many parts as MAX_CTO needs) + UNLOCK (likewise) of one resource with the right
 * key or one with a flipped bit. Returns the PID of the last response. */
static inline uint8_t rig_unlock(xcp_rig *r, uint8_t resource, bool right_key)
{
    uint8_t seed[FRAC_XCP_SEED_MAX];
    uint8_t req[FRAC_XCP_PACKET_MAX];
    uint32_t total, got = 0u, sent = 0u, i;
    const uint32_t room = (uint32_t)r->cfg.max_cto - 2u;
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_SEED, 0u, resource);
    if (r->res[0] != FRAC_XCP_PID_RES || r->res[1] == 0u) {
        return r->res[0];
    }
    total = r->res[1];
    while (got < total) {
        const uint32_t part = (total - got < room) ? total - got : room;
        memcpy(&seed[got], &r->res[2], part);
        got += part;
        if (got < total) {
            (void)RIG_CMD(r, FRAC_XCP_CMD_GET_SEED, 1u, resource);
            if (r->res[0] != FRAC_XCP_PID_RES || r->res[1] != total - got) {
                return FRAC_XCP_PID_ERR;
            }
        }
    }
    while (sent < total) {
        const uint32_t part = (total - sent < room) ? total - sent : room;
        req[0] = FRAC_XCP_CMD_UNLOCK;
        req[1] = (uint8_t)(total - sent);
        for (i = 0u; i < part; ++i) {
            const uint32_t k = sent + i;
            req[2u + i] = (uint8_t)(rig_key_byte(seed, k) ^ ((right_key || k != 3u) ? 0u : 1u));
        }
        (void)rig_cmd_n(r, req, 2u + part);
        sent += part;
        if (r->res[0] != FRAC_XCP_PID_RES) {
            break;
        }
    }
    return r->res[0];
}

#endif /* XCP_RIG_H */
