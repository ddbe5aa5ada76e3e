/**
 * test_xcp.c — the XCP slave (firmware/src/frac_xcp.c, frac_xcp_can.c): one test per command with
 * its positive answer and each documented negative answer (docs/xcp.md), DAQ over 1000 events on
 * two lists, the CAN FD framing.
 *
 * Mutations each group kills (style rule 10): a deleted protection column (locked DOWNLOAD is
 * answered), a dropped range check in map_find (out-of-map UPLOAD answers data), an off-by-one
 * in the MAX_CTO bounds (UPLOAD of MAX_CTO bytes), writes bypassing validate_and_commit (the
 * rejected DOWNLOAD changes memory), a wrong PID base or timestamp byte order (DAQ test).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "frac_xcp.h"
#include "frac_xcp_can.h"
#include "xcp_rig.h"

static xcp_rig g_rig; /* large (DTO log): one static rig, re-initialised by every test */

static void expect_err(const xcp_rig *r, uint8_t code)
{
    assert_int_equal(r->res_len, 2);
    assert_int_equal(r->res[0], FRAC_XCP_PID_ERR);
    assert_int_equal(r->res[1], code);
}

static void expect_ok(const xcp_rig *r, uint32_t len)
{
    assert_int_equal(r->res[0], FRAC_XCP_PID_RES);
    assert_int_equal(r->res_len, len);
}

/* A connected rig (CAN FD sizes) with `protect` locked. */
static xcp_rig *connected(uint8_t cto, uint8_t protect)
{
    xcp_rig *r = &g_rig;
    assert_true(rig_init(r, cto, protect));
    (void)RIG_CMD(r, FRAC_XCP_CMD_CONNECT, 0u);
    expect_ok(r, 8u);
    return r;
}

static void set_mta(xcp_rig *r, uint32_t addr)
{
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_MTA, 0u, 0u, 0u, RIG_A32(addr));
    expect_ok(r, 1u);
}

/* ------------------------------------------------------------------ init, session */

static void test_init_refuses_bad_configs(void **state)
{
    xcp_rig *r = &g_rig;
    (void)state;
    assert_true(rig_init(r, 64u, 0u));
    r->cfg.max_cto = 7u;
    assert_false(frac_xcp_init(&r->x, &r->cfg, &r->port));
    r->cfg.max_cto = 65u;
    assert_false(frac_xcp_init(&r->x, &r->cfg, &r->port));
    r->cfg.max_cto = 64u;
    r->cfg.checksum_max = 0u;
    assert_false(frac_xcp_init(&r->x, &r->cfg, &r->port));
    r->cfg.checksum_max = 64u;
    r->regions[2].address = RIG_CAL_ADDR + RIG_CAL_LEN - 1u; /* overlaps the calibration region */
    assert_false(frac_xcp_init(&r->x, &r->cfg, &r->port));
    r->regions[2].address = 0xFFFFFFF8u; /* 16 bytes from here wrap past 2^32 */
    assert_false(frac_xcp_init(&r->x, &r->cfg, &r->port));
    r->regions[2].address = RIG_ROM_ADDR;
    r->port.send_dto = NULL; /* DAQ memory without a way to send DTOs */
    assert_false(frac_xcp_init(&r->x, &r->cfg, &r->port));
    /* inert: nothing answered, nothing sampled */
    assert_int_equal(RIG_CMD(r, FRAC_XCP_CMD_CONNECT, 0u), 0u);
    assert_int_equal(frac_xcp_daq_event(&r->x, 0u, 0u), 0u);
    r->port.send_dto = rig_send_dto;
    assert_true(frac_xcp_init(&r->x, &r->cfg, &r->port));
}

static void test_connect_and_disconnected_silence(void **state)
{
    xcp_rig *r = &g_rig;
    (void)state;
    assert_true(rig_init(r, 64u, FRAC_XCP_RES_ALL));
    assert_int_equal(RIG_CMD(r, FRAC_XCP_CMD_GET_STATUS), 0u); /* not connected: no answer */
    assert_int_equal(RIG_CMD(r, 0x00u), 0u);
    assert_int_equal(frac_xcp_get_counters(&r->x)->ignored, 2u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_CONNECT);
    expect_err(r, FRAC_XCP_ERR_CMD_SYNTAX);
    (void)RIG_CMD(r, FRAC_XCP_CMD_CONNECT, 2u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    assert_false(frac_xcp_connected(&r->x));
    (void)RIG_CMD(r, FRAC_XCP_CMD_CONNECT, 0u, 0u, 0u, 0u, 0u, 0u, 0u); /* padded to 8 */
    expect_ok(r, 8u);
    assert_int_equal(r->res[1], FRAC_XCP_RES_CALPAG | FRAC_XCP_RES_DAQ);
    assert_int_equal(r->res[2], 0x80u); /* Intel, byte granularity, optional comm mode info */
    assert_int_equal(r->res[3], 64u);
    assert_int_equal(r->res[4] | (r->res[5] << 8), 64u);
    assert_int_equal(r->res[6], 1u);
    assert_int_equal(r->res[7], 1u);
    assert_true(frac_xcp_connected(&r->x));
    assert_int_equal(frac_xcp_locked(&r->x), FRAC_XCP_RES_ALL);
}

static void test_disconnect(void **state)
{
    xcp_rig *r = connected(64u, 0u);
    (void)state;
    (void)RIG_CMD(r, FRAC_XCP_CMD_DISCONNECT);
    expect_ok(r, 1u);
    assert_false(frac_xcp_connected(&r->x));
    assert_int_equal(RIG_CMD(r, FRAC_XCP_CMD_GET_STATUS), 0u);
}

static void test_get_status(void **state)
{
    xcp_rig *r = connected(64u, FRAC_XCP_RES_ALL);
    (void)state;
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_STATUS);
    expect_ok(r, 6u);
    assert_int_equal(r->res[1], 0u);
    assert_int_equal(r->res[2], FRAC_XCP_RES_ALL);
    assert_int_equal(rig_unlock(r, FRAC_XCP_RES_DAQ, true), FRAC_XCP_PID_RES);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_STATUS);
    assert_int_equal(r->res[2], FRAC_XCP_RES_CALPAG);
}

static void test_synch(void **state)
{
    xcp_rig *r = connected(64u, 0u);
    (void)state;
    (void)RIG_CMD(r, FRAC_XCP_CMD_SYNCH);
    expect_err(r, FRAC_XCP_ERR_CMD_SYNCH);
}

static void test_get_comm_mode_info(void **state)
{
    xcp_rig *r = connected(64u, 0u);
    (void)state;
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_COMM_MODE_INFO);
    expect_ok(r, 8u);
    assert_int_equal(r->res[2], 0u); /* no master block mode, no interleaved mode */
    assert_int_equal(r->res[4], 0u);
    assert_int_equal(r->res[7], 0x10u);
}

static void test_get_id(void **state)
{
    xcp_rig *r = connected(64u, 0u);
    (void)state;
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_ID, 0u);
    expect_ok(r, 8u);
    assert_int_equal(r->res[1], 0u); /* read by UPLOAD */
    assert_int_equal(r->res[4], sizeof k_id_text - 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UPLOAD, (uint8_t)(sizeof k_id_text - 1u));
    expect_ok(r, sizeof k_id_text);
    assert_memory_equal(&r->res[1], k_id_text, sizeof k_id_text - 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UPLOAD, 1u); /* past the text */
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_ID, 3u); /* not provided: length 0 */
    expect_ok(r, 8u);
    assert_int_equal(r->res[4] | r->res[5] | r->res[6] | r->res[7], 0u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_ID);
    expect_err(r, FRAC_XCP_ERR_CMD_SYNTAX);
}

static void test_unknown_commands(void **state)
{
    static const uint8_t k_unknown[] = { 0x00u, 0x7Fu, 0xC0u, 0xD0u, 0xD2u, 0xEFu, 0xF1u, 0xF2u };
    xcp_rig *r = connected(64u, 0u);
    uint32_t i;
    (void)state;
    for (i = 0u; i < sizeof k_unknown; ++i) {
        (void)rig_cmd_n(r, &k_unknown[i], 1u);
        expect_err(r, FRAC_XCP_ERR_CMD_UNKNOWN);
    }
    assert_int_equal(frac_xcp_get_counters(&r->x)->unknown_command, sizeof k_unknown);
}

/* ------------------------------------------------------------------ seed & key, protection */

static void test_get_seed_and_unlock(void **state)
{
    xcp_rig *r = connected(64u, FRAC_XCP_RES_CALPAG);
    (void)state;
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_SEED, 0u, FRAC_XCP_RES_DAQ); /* unprotected: length 0 */
    expect_ok(r, 2u);
    assert_int_equal(r->res[1], 0u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_SEED, 0u, 0x02u); /* not a resource of this slave */
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_SEED, 2u, FRAC_XCP_RES_CALPAG);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_SEED, 1u, 0u); /* remaining part of no seed */
    expect_err(r, FRAC_XCP_ERR_SEQUENCE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UNLOCK, 1u, 0u); /* no seed */
    expect_err(r, FRAC_XCP_ERR_SEQUENCE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_SEED, 0u, FRAC_XCP_RES_CALPAG);
    expect_ok(r, 2u + RIG_SEED_LEN);
    assert_int_equal(r->res[1], RIG_SEED_LEN);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UNLOCK, 0u); /* empty key */
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    assert_int_equal(rig_unlock(r, FRAC_XCP_RES_CALPAG, true), FRAC_XCP_PID_RES);
    assert_int_equal(r->res[1], 0u);
    assert_int_equal(frac_xcp_locked(&r->x), 0u);
    /* the seed source may refuse (rate limit) */
    r = connected(64u, FRAC_XCP_RES_CALPAG);
    r->refuse_seed = true;
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_SEED, 0u, FRAC_XCP_RES_CALPAG);
    expect_err(r, FRAC_XCP_ERR_RESOURCE_TEMPORARY_NOT_ACCESSIBLE);
}

static void test_wrong_key_disconnects(void **state)
{
    xcp_rig *r = connected(64u, FRAC_XCP_RES_ALL);
    (void)state;
    assert_int_equal(rig_unlock(r, FRAC_XCP_RES_CALPAG, false), FRAC_XCP_PID_ERR);
    assert_int_equal(r->res[1], FRAC_XCP_ERR_ACCESS_LOCKED);
    assert_false(frac_xcp_connected(&r->x));
    assert_int_equal(frac_xcp_get_counters(&r->x)->key_failures, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_CONNECT, 0u);
    assert_int_equal(frac_xcp_locked(&r->x), FRAC_XCP_RES_ALL); /* still locked, new seed needed */
}

static void test_seed_and_key_in_parts_on_classic_can(void **state)
{
    xcp_rig *r = connected(8u, FRAC_XCP_RES_ALL);
    (void)state;
    /* 8-byte seed and key need two packets each with MAX_CTO = 8 */
    assert_int_equal(rig_unlock(r, FRAC_XCP_RES_DAQ, true), FRAC_XCP_PID_RES);
    assert_int_equal(frac_xcp_locked(&r->x), FRAC_XCP_RES_CALPAG);
    /* a second UNLOCK part with the wrong remaining count is a sequence error */
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_SEED, 0u, FRAC_XCP_RES_CALPAG);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_SEED, 1u, 0u);
    expect_ok(r, 4u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UNLOCK, 8u, 1u, 2u, 3u, 4u, 5u, 6u);
    expect_ok(r, 2u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UNLOCK, 3u, 7u, 8u, 9u);
    expect_err(r, FRAC_XCP_ERR_SEQUENCE);
    assert_int_equal(frac_xcp_locked(&r->x), FRAC_XCP_RES_CALPAG);
}

static void test_locked_resources_refuse_their_commands(void **state)
{
    xcp_rig *r = connected(64u, FRAC_XCP_RES_ALL);
    (void)state;
    set_mta(r, RIG_CAL_ADDR);
    (void)RIG_CMD(r, FRAC_XCP_CMD_DOWNLOAD, 1u, 0x11u);
    expect_err(r, FRAC_XCP_ERR_ACCESS_LOCKED);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_CAL_PAGE, 0x03u, 0u, 1u);
    expect_err(r, FRAC_XCP_ERR_ACCESS_LOCKED);
    (void)RIG_CMD(r, FRAC_XCP_CMD_FREE_DAQ);
    expect_err(r, FRAC_XCP_ERR_ACCESS_LOCKED);
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_DAQ, 0u, 1u, 0u);
    expect_err(r, FRAC_XCP_ERR_ACCESS_LOCKED);
    assert_int_equal(r->commit_calls, 0u);
    assert_int_equal(frac_xcp_get_counters(&r->x)->locked, 4u);
    /* reading is not protected */
    (void)RIG_CMD(r, FRAC_XCP_CMD_UPLOAD, 4u);
    expect_ok(r, 5u);
}

/* ------------------------------------------------------------------ memory */

static void test_set_mta(void **state)
{
    xcp_rig *r = connected(64u, 0u);
    (void)state;
    set_mta(r, RIG_MEAS_ADDR + 63u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_MTA, 0u, 0u, 1u, RIG_A32(RIG_MEAS_ADDR));
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE); /* address extension */
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_MTA, 0u, 0u, 0u, RIG_A32(RIG_MEAS_ADDR + 64u));
    expect_err(r, FRAC_XCP_ERR_ACCESS_DENIED); /* between regions */
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_MTA, 0u, 0u, 0u, 0u, 0x10u, 0u);
    expect_err(r, FRAC_XCP_ERR_CMD_SYNTAX);
}

static void test_upload(void **state)
{
    xcp_rig *r = connected(64u, 0u);
    (void)state;
    set_mta(r, RIG_MEAS_ADDR);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UPLOAD, 63u);
    expect_ok(r, 64u);
    assert_memory_equal(&r->res[1], r->meas, 63u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UPLOAD, 1u); /* MTA moved by 63 */
    expect_ok(r, 2u);
    assert_int_equal(r->res[1], r->meas[63]);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UPLOAD, 1u); /* MTA at the end of the region */
    expect_err(r, FRAC_XCP_ERR_ACCESS_DENIED);
    set_mta(r, RIG_MEAS_ADDR);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UPLOAD, 64u); /* more than MAX_CTO - 1 */
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    set_mta(r, RIG_ROM_ADDR + 10u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UPLOAD, 7u); /* runs past the region */
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UPLOAD);
    expect_err(r, FRAC_XCP_ERR_CMD_SYNTAX);
    assert_int_equal(frac_xcp_get_counters(&r->x)->out_of_map, 2u);
}

static void test_short_upload(void **state)
{
    xcp_rig *r = connected(64u, 0u);
    (void)state;
    (void)RIG_CMD(r, FRAC_XCP_CMD_SHORT_UPLOAD, 4u, 0u, 0u, RIG_A32(RIG_ROM_ADDR));
    expect_ok(r, 5u);
    assert_memory_equal(&r->res[1], k_rom, 4u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UPLOAD, 2u); /* MTA after the short upload */
    assert_memory_equal(&r->res[1], &k_rom[4], 2u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SHORT_UPLOAD, 4u, 0u, 0u, RIG_A32(0x4000u));
    expect_err(r, FRAC_XCP_ERR_ACCESS_DENIED);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SHORT_UPLOAD, 4u, 0u, 3u, RIG_A32(RIG_ROM_ADDR));
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UPLOAD, 2u); /* the failed ones left the MTA alone */
    assert_memory_equal(&r->res[1], &k_rom[6], 2u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SHORT_UPLOAD, 4u, 0u, 0u, 0u);
    expect_err(r, FRAC_XCP_ERR_CMD_SYNTAX);
}

static void test_build_checksum(void **state)
{
    static const uint8_t k_check[] = "123456789";
    xcp_rig *r = connected(64u, 0u);
    uint32_t crc;
    (void)state;
    assert_int_equal(frac_xcp_crc16_ccitt(0xFFFFu, k_check, 9u), FRAC_XCP_CRC16_CHECK);
    set_mta(r, RIG_CAL_ADDR);
    (void)RIG_CMD(r, FRAC_XCP_CMD_BUILD_CHECKSUM, 0u, 0u, 0u, RIG_A32(RIG_CAL_LEN));
    expect_ok(r, 8u);
    assert_int_equal(r->res[1], FRAC_XCP_CHECKSUM_CRC_16_CITT);
    crc = (uint32_t)r->res[4] | ((uint32_t)r->res[5] << 8) | ((uint32_t)r->res[6] << 16) |
          ((uint32_t)r->res[7] << 24);
    assert_int_equal(crc, frac_xcp_crc16_ccitt(0xFFFFu, r->cal_work, RIG_CAL_LEN));
    set_mta(r, RIG_CAL_ADDR);
    (void)RIG_CMD(r, FRAC_XCP_CMD_BUILD_CHECKSUM, 0u, 0u, 0u, RIG_A32(65u)); /* above checksum_max */
    assert_int_equal(r->res_len, 8u);
    assert_int_equal(r->res[0], FRAC_XCP_PID_ERR);
    assert_int_equal(r->res[1], FRAC_XCP_ERR_OUT_OF_RANGE);
    assert_int_equal(r->res[4], 64u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_BUILD_CHECKSUM, 0u, 0u, 0u, RIG_A32(0u));
    assert_int_equal(r->res[1], FRAC_XCP_ERR_OUT_OF_RANGE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_BUILD_CHECKSUM, 0u, 0u, 0u, RIG_A32(RIG_CAL_LEN + 1u)); /* past region */
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_BUILD_CHECKSUM, 0u, 0u, 0u);
    expect_err(r, FRAC_XCP_ERR_CMD_SYNTAX);
}

static void test_download(void **state)
{
    uint8_t before[RIG_CAL_LEN];
    xcp_rig *r = connected(64u, FRAC_XCP_RES_CALPAG);
    (void)state;
    assert_int_equal(rig_unlock(r, FRAC_XCP_RES_CALPAG, true), FRAC_XCP_PID_RES);
    set_mta(r, RIG_CAL_ADDR + 4u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_DOWNLOAD, 4u, 0x11u, 0x22u, 0x33u, 0x44u);
    expect_ok(r, 1u);
    assert_int_equal(r->commits, 1u);
    assert_int_equal(r->last_region, 1u);
    assert_int_equal(r->last_offset, 4u);
    assert_int_equal(r->last_len, 4u);
    assert_int_equal(r->cal_work[4], 0x11u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_DOWNLOAD, 1u, 0x55u); /* MTA post-incremented */
    assert_int_equal(r->last_offset, 8u);
    /* a value outside the limits: refused whole, nothing changed, MTA not moved */
    memcpy(before, r->cal_work, sizeof before);
    (void)RIG_CMD(r, FRAC_XCP_CMD_DOWNLOAD, 3u, 0x01u, RIG_BAD_BYTE, 0x03u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    assert_memory_equal(before, r->cal_work, sizeof before);
    (void)RIG_CMD(r, FRAC_XCP_CMD_DOWNLOAD, 1u, 0x66u);
    assert_int_equal(r->last_offset, 9u);
    /* read-only, out of map, spanning past the region */
    set_mta(r, RIG_ROM_ADDR);
    (void)RIG_CMD(r, FRAC_XCP_CMD_DOWNLOAD, 1u, 0x00u);
    expect_err(r, FRAC_XCP_ERR_WRITE_PROTECTED);
    set_mta(r, RIG_MEAS_ADDR);
    (void)RIG_CMD(r, FRAC_XCP_CMD_DOWNLOAD, 1u, 0x00u);
    expect_err(r, FRAC_XCP_ERR_WRITE_PROTECTED); /* measurement RAM is not writable */
    set_mta(r, RIG_CAL_ADDR + 30u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_DOWNLOAD, 4u, 1u, 2u, 3u, 4u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    /* too long for one packet, truncated packet */
    set_mta(r, RIG_CAL_ADDR);
    (void)RIG_CMD(r, FRAC_XCP_CMD_DOWNLOAD, 63u, 0u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_DOWNLOAD, 4u, 1u, 2u);
    expect_err(r, FRAC_XCP_ERR_CMD_SYNTAX);
    /* the reference page is flash */
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_CAL_PAGE, 0x02u, 0u, FRAC_XCP_PAGE_REFERENCE);
    expect_ok(r, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_DOWNLOAD, 1u, 0x01u);
    expect_err(r, FRAC_XCP_ERR_WRITE_PROTECTED);
    /* the MTA of a GET_ID text is not memory */
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_ID, 0u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_DOWNLOAD, 1u, 0x01u);
    expect_err(r, FRAC_XCP_ERR_WRITE_PROTECTED);
    assert_int_equal(r->commits, 3u);
    assert_int_equal(frac_xcp_get_counters(&r->x)->writes_committed, 3u);
    assert_int_equal(frac_xcp_get_counters(&r->x)->writes_rejected, 6u);
}

static void test_short_download(void **state)
{
    xcp_rig *r = connected(64u, 0u);
    (void)state;
    (void)RIG_CMD(r, FRAC_XCP_CMD_SHORT_DOWNLOAD, 2u, 0u, 0u, RIG_A32(RIG_CAL_ADDR + 10u), 0xABu, 0xCDu);
    expect_ok(r, 1u);
    assert_int_equal(r->cal_work[10], 0xABu);
    assert_int_equal(r->cal_work[11], 0xCDu);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UPLOAD, 1u); /* MTA = address + n */
    assert_int_equal(r->res[1], r->cal_work[12]);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SHORT_DOWNLOAD, 57u, 0u, 0u, RIG_A32(RIG_CAL_ADDR)); /* > MAX_CTO - 8 */
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SHORT_DOWNLOAD, 2u, 0u, 0u, RIG_A32(RIG_CAL_ADDR), 0x01u);
    expect_err(r, FRAC_XCP_ERR_CMD_SYNTAX);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SHORT_DOWNLOAD, 1u, 0u, 0u, RIG_A32(0x9000u), 0x01u);
    expect_err(r, FRAC_XCP_ERR_ACCESS_DENIED);
}

static void test_cal_pages(void **state)
{
    xcp_rig *r = connected(64u, 0u);
    (void)state;
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_PAG_PROCESSOR_INFO);
    expect_ok(r, 3u);
    assert_int_equal(r->res[1], 1u);
    /* the controller to the reference page */
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_CAL_PAGE, 0x01u, 0u, FRAC_XCP_PAGE_REFERENCE);
    expect_ok(r, 1u);
    assert_int_equal(r->ecu_page, FRAC_XCP_PAGE_REFERENCE);
    assert_int_equal(frac_xcp_ecu_page(&r->x), FRAC_XCP_PAGE_REFERENCE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_CAL_PAGE, 0x01u, 0u);
    expect_ok(r, 4u);
    assert_int_equal(r->res[3], FRAC_XCP_PAGE_REFERENCE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_CAL_PAGE, 0x02u, 0u);
    assert_int_equal(r->res[3], FRAC_XCP_PAGE_WORKING); /* XCP access unchanged */
    /* the port may refuse the switch (working page inconsistent) */
    r->refuse_ecu_page = true;
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_CAL_PAGE, 0x03u, 0u, FRAC_XCP_PAGE_WORKING);
    expect_err(r, FRAC_XCP_ERR_PAGE_NOT_VALID);
    assert_int_equal(frac_xcp_ecu_page(&r->x), FRAC_XCP_PAGE_REFERENCE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_CAL_PAGE, 0x01u, 0u, 2u);
    expect_err(r, FRAC_XCP_ERR_PAGE_NOT_VALID);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_CAL_PAGE, 0x01u, 1u, 0u);
    expect_err(r, FRAC_XCP_ERR_SEGMENT_NOT_VALID);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_CAL_PAGE, 0x00u, 0u, 0u);
    expect_err(r, FRAC_XCP_ERR_MODE_NOT_VALID);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_CAL_PAGE, 0x03u, 0u);
    expect_err(r, FRAC_XCP_ERR_MODE_NOT_VALID);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_CAL_PAGE, 0x01u, 1u);
    expect_err(r, FRAC_XCP_ERR_SEGMENT_NOT_VALID);
    /* XCP access to the reference page reads the flash copy */
    r->cal_work[0] = 0x00u;
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_CAL_PAGE, 0x02u, 0u, FRAC_XCP_PAGE_REFERENCE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SHORT_UPLOAD, 1u, 0u, 0u, RIG_A32(RIG_CAL_ADDR));
    assert_int_equal(r->res[1], r->cal_ref[0]);
    /* revert the working page to the reference */
    (void)RIG_CMD(r, FRAC_XCP_CMD_COPY_CAL_PAGE, 0u, FRAC_XCP_PAGE_REFERENCE, 0u, FRAC_XCP_PAGE_WORKING);
    expect_ok(r, 1u);
    assert_int_equal(r->cal_work[0], r->cal_ref[0]);
    (void)RIG_CMD(r, FRAC_XCP_CMD_COPY_CAL_PAGE, 0u, FRAC_XCP_PAGE_WORKING, 0u, FRAC_XCP_PAGE_REFERENCE);
    expect_err(r, FRAC_XCP_ERR_WRITE_PROTECTED);
    (void)RIG_CMD(r, FRAC_XCP_CMD_COPY_CAL_PAGE, 1u, 1u, 0u, 0u);
    expect_err(r, FRAC_XCP_ERR_SEGMENT_NOT_VALID);
    (void)RIG_CMD(r, FRAC_XCP_CMD_COPY_CAL_PAGE, 0u, 2u, 0u, 0u);
    expect_err(r, FRAC_XCP_ERR_PAGE_NOT_VALID);
    assert_int_equal(r->copies, 1u);
}

static void test_store_calibration_request(void **state)
{
    xcp_rig *r = connected(64u, 0u);
    (void)state;
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_REQUEST, 0x01u, 0x34u, 0x12u);
    expect_ok(r, 1u);
    assert_int_equal(r->stores, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_STATUS);
    assert_int_equal(r->res[1] & 0x01u, 0x01u); /* STORE_CAL_REQ until the port is done */
    assert_int_equal(r->res[4] | (r->res[5] << 8), 0x1234u);
    frac_xcp_store_cal_done(&r->x);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_STATUS);
    assert_int_equal(r->res[1] & 0x01u, 0u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_REQUEST, 0x04u, 0u, 0u); /* STORE_DAQ_REQ: no resume */
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    r->port.store_cal = NULL;
    assert_true(frac_xcp_init(&r->x, &r->cfg, &r->port));
    (void)RIG_CMD(r, FRAC_XCP_CMD_CONNECT, 0u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_REQUEST, 0x01u, 0u, 0u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
}

/* ------------------------------------------------------------------ DAQ */

static void test_daq_information(void **state)
{
    xcp_rig *r = connected(64u, FRAC_XCP_RES_DAQ); /* information is readable while locked */
    (void)state;
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_DAQ_PROCESSOR_INFO);
    expect_ok(r, 8u);
    assert_int_equal(r->res[1], 0x13u); /* dynamic, prescaler, timestamps */
    assert_int_equal(r->res[4], 1u);    /* one event channel */
    assert_int_equal(r->res[7], 0u);    /* absolute ODT number */
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_DAQ_RESOLUTION_INFO);
    expect_ok(r, 8u);
    assert_int_equal(r->res[2], 63u);
    assert_int_equal(r->res[5], 0x34u); /* 4-byte timestamps, 1 us */
    assert_int_equal(r->res[6], 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_DAQ_EVENT_INFO, 0u, 0u, 0u);
    expect_ok(r, 7u);
    assert_int_equal(r->res[3], sizeof k_event_name - 1u);
    assert_int_equal(r->res[4], 1u);
    assert_int_equal(r->res[5], FRAC_XCP_UNIT_1MS);
    (void)RIG_CMD(r, FRAC_XCP_CMD_UPLOAD, (uint8_t)(sizeof k_event_name - 1u));
    assert_memory_equal(&r->res[1], k_event_name, sizeof k_event_name - 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_DAQ_EVENT_INFO, 0u, 1u, 0u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_DAQ_CLOCK);
    expect_ok(r, 8u);
    assert_int_equal(r->res[4] | (r->res[5] << 8), 12345u);
}

static void test_daq_allocation_rules(void **state)
{
    xcp_rig *r = connected(64u, 0u);
    (void)state;
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT, 0u, 0u, 0u, 1u);
    expect_err(r, FRAC_XCP_ERR_SEQUENCE); /* before ALLOC_DAQ */
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_DAQ, 0u, RIG_DAQ_CELLS + 1u, 0u);
    expect_err(r, FRAC_XCP_ERR_MEMORY_OVERFLOW);
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_DAQ, 0u, 2u, 0u);
    expect_ok(r, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_DAQ, 0u, 1u, 0u);
    expect_err(r, FRAC_XCP_ERR_SEQUENCE); /* without FREE_DAQ */
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT_ENTRY, 0u, 0u, 0u, 0u, 1u);
    expect_err(r, FRAC_XCP_ERR_SEQUENCE); /* before ALLOC_ODT */
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT, 0u, 2u, 0u, 1u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE); /* list 2 of 2 */
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT, 0u, 0u, 0u, RIG_DAQ_CELLS - 1u);
    expect_err(r, FRAC_XCP_ERR_MEMORY_OVERFLOW); /* 2 lists + 47 ODTs > 48 cells */
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT, 0u, 0u, 0u, 2u);
    expect_ok(r, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT, 0u, 0u, 0u, 2u);
    expect_err(r, FRAC_XCP_ERR_SEQUENCE); /* list 0 has its ODTs */
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT_ENTRY, 0u, 0u, 0u, 2u, 1u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE); /* ODT 2 of 2 */
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT_ENTRY, 0u, 0u, 0u, 0u, 100u);
    expect_err(r, FRAC_XCP_ERR_MEMORY_OVERFLOW);
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT_ENTRY, 0u, 0u, 0u, 0u, 2u);
    expect_ok(r, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT_ENTRY, 0u, 0u, 0u, 0u, 2u);
    expect_err(r, FRAC_XCP_ERR_SEQUENCE); /* ODT 0 has its entries */
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT, 0u, 1u, 0u, 1u);
    expect_err(r, FRAC_XCP_ERR_SEQUENCE); /* ODTs after entries */
    /* list 0 cannot start: ODT 1 has no entries allocated; list 1 has no ODTs */
    (void)RIG_CMD(r, FRAC_XCP_CMD_START_STOP_DAQ_LIST, 2u, 0u, 0u);
    expect_err(r, FRAC_XCP_ERR_DAQ_CONFIG);
    (void)RIG_CMD(r, FRAC_XCP_CMD_START_STOP_DAQ_LIST, 1u, 1u, 0u);
    expect_err(r, FRAC_XCP_ERR_DAQ_CONFIG);
    (void)RIG_CMD(r, FRAC_XCP_CMD_START_STOP_DAQ_LIST, 1u, 2u, 0u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_START_STOP_DAQ_LIST, 3u, 0u, 0u);
    expect_err(r, FRAC_XCP_ERR_MODE_NOT_VALID);
    (void)RIG_CMD(r, FRAC_XCP_CMD_FREE_DAQ);
    expect_ok(r, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_DAQ, 0u, 1u, 0u);
    expect_ok(r, 1u);
}

static void test_daq_write_and_mode_rules(void **state)
{
    xcp_rig *r = connected(64u, 0u);
    (void)state;
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_DAQ, 0u, 1u, 0u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT, 0u, 0u, 0u, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT_ENTRY, 0u, 0u, 0u, 0u, 3u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_WRITE_DAQ, 0xFFu, 4u, 0u, RIG_A32(RIG_MEAS_ADDR));
    expect_err(r, FRAC_XCP_ERR_SEQUENCE); /* no SET_DAQ_PTR */
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_PTR, 0u, 0u, 0u, 0u, 3u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE); /* entry 3 of 3 */
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_PTR, 0u, 0u, 0u, 1u, 0u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE); /* ODT 1 of 1 */
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_PTR, 0u, 0u, 0u, 0u, 0u);
    expect_ok(r, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_WRITE_DAQ, 0xFFu, 4u, 0u, RIG_A32(RIG_ROM_ADDR));
    expect_err(r, FRAC_XCP_ERR_ACCESS_DENIED); /* not a DAQ region */
    (void)RIG_CMD(r, FRAC_XCP_CMD_WRITE_DAQ, 0xFFu, 4u, 0u, RIG_A32(RIG_MEAS_ADDR + 62u));
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE); /* past the region */
    (void)RIG_CMD(r, FRAC_XCP_CMD_WRITE_DAQ, 0x03u, 1u, 0u, RIG_A32(RIG_MEAS_ADDR));
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE); /* bit entries */
    (void)RIG_CMD(r, FRAC_XCP_CMD_WRITE_DAQ, 0xFFu, 0u, 0u, RIG_A32(RIG_MEAS_ADDR));
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE); /* empty entry */
    (void)RIG_CMD(r, FRAC_XCP_CMD_WRITE_DAQ, 0xFFu, 64u, 0u, RIG_A32(RIG_MEAS_ADDR));
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE); /* entry > MAX_DTO - 1 */
    (void)RIG_CMD(r, FRAC_XCP_CMD_WRITE_DAQ, 0xFFu, 40u, 0u, RIG_A32(RIG_MEAS_ADDR));
    expect_ok(r, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_WRITE_DAQ, 0xFFu, 24u, 0u, RIG_A32(RIG_MEAS_ADDR + 40u));
    expect_err(r, FRAC_XCP_ERR_DAQ_CONFIG); /* 40 + 24 > 63 payload bytes */
    (void)RIG_CMD(r, FRAC_XCP_CMD_WRITE_DAQ, 0xFFu, 20u, 0u, RIG_A32(RIG_MEAS_ADDR + 40u));
    expect_ok(r, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_WRITE_DAQ, 0xFFu, 1u, 0u, RIG_A32(RIG_CAL_ADDR));
    expect_ok(r, 1u); /* 61 bytes */
    (void)RIG_CMD(r, FRAC_XCP_CMD_WRITE_DAQ, 0xFFu, 1u, 0u, RIG_A32(RIG_CAL_ADDR));
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE); /* past the ODT's last entry */
    /* mode: timestamp + 61 bytes does not fit; STIM, prescaler 0, event 1 refused */
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_LIST_MODE, 0x02u, 0u, 0u, 0u, 0u, 1u, 0u);
    expect_err(r, FRAC_XCP_ERR_MODE_NOT_VALID);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_LIST_MODE, 0x10u, 0u, 0u, 0u, 0u, 0u, 0u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_LIST_MODE, 0x10u, 0u, 0u, 1u, 0u, 1u, 0u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_LIST_MODE, 0x10u, 1u, 0u, 0u, 0u, 1u, 0u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE); /* list 1 of 1 */
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_LIST_MODE, 0x10u, 0u, 0u, 0u, 0u, 1u, 7u);
    expect_ok(r, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_START_STOP_DAQ_LIST, 1u, 0u, 0u);
    expect_err(r, FRAC_XCP_ERR_DAQ_CONFIG);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_LIST_MODE, 0x00u, 0u, 0u, 0u, 0u, 1u, 7u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_START_STOP_DAQ_LIST, 1u, 0u, 0u);
    expect_ok(r, 2u);
    assert_int_equal(r->res[1], 0u); /* FIRST_PID */
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_DAQ_LIST_MODE, 0u, 0u, 0u);
    expect_ok(r, 8u);
    assert_int_equal(r->res[1], 0x80u); /* running */
    assert_int_equal(r->res[6], 1u);
    assert_int_equal(r->res[7], 7u);
    /* a running list is not reconfigured */
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_PTR, 0u, 0u, 0u, 0u, 0u);
    expect_err(r, FRAC_XCP_ERR_DAQ_ACTIVE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_LIST_MODE, 0x00u, 0u, 0u, 0u, 0u, 2u, 0u);
    expect_err(r, FRAC_XCP_ERR_DAQ_ACTIVE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_CLEAR_DAQ_LIST, 0u, 0u, 0u);
    expect_err(r, FRAC_XCP_ERR_DAQ_ACTIVE);
    (void)RIG_CMD(r, FRAC_XCP_CMD_START_STOP_SYNCH, 0u);
    expect_ok(r, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_START_STOP_SYNCH, 3u);
    expect_err(r, FRAC_XCP_ERR_MODE_NOT_VALID);
    (void)RIG_CMD(r, FRAC_XCP_CMD_CLEAR_DAQ_LIST, 0u, 0u, 0u);
    expect_ok(r, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_CLEAR_DAQ_LIST, 0u, 1u, 0u);
    expect_err(r, FRAC_XCP_ERR_OUT_OF_RANGE);
}

/* One ODT entry of the DAQ test: where it samples. */
typedef struct {
    uint32_t addr;
    uint8_t size;
} daq_entry;

/* The DAQ test's configuration: list 0 = 3 ODTs with timestamp, prescaler 1;
 * list 1 = 2 ODTs, no timestamp, prescaler 3. */
static const daq_entry k_l0[3][3] = {
    { { RIG_MEAS_ADDR + 0u, 4u }, { RIG_MEAS_ADDR + 8u, 8u }, { RIG_CAL_ADDR + 0u, 2u } },
    { { RIG_MEAS_ADDR + 16u, 30u }, { RIG_MEAS_ADDR + 60u, 4u }, { RIG_CAL_ADDR + 31u, 1u } },
    { { RIG_MEAS_ADDR + 4u, 1u }, { RIG_MEAS_ADDR + 5u, 1u }, { RIG_MEAS_ADDR + 6u, 2u } },
};
static const daq_entry k_l1[2][2] = {
    { { RIG_MEAS_ADDR + 0u, 63u }, { 0u, 0u } },
    { { RIG_CAL_ADDR + 4u, 16u }, { RIG_MEAS_ADDR + 32u, 16u } },
};

static void write_entry(xcp_rig *r, const daq_entry *e)
{
    (void)RIG_CMD(r, FRAC_XCP_CMD_WRITE_DAQ, 0xFFu, e->size, 0u, RIG_A32(e->addr));
    expect_ok(r, 1u);
}

static const uint8_t *memory_at(const xcp_rig *r, uint32_t addr)
{
    if (addr >= RIG_CAL_ADDR) {
        return &r->cal_work[addr - RIG_CAL_ADDR];
    }
    return &r->meas[addr - RIG_MEAS_ADDR];
}

/* The expected DTO of one ODT: PID, optional timestamp, the entries' bytes now. */
static void check_dto(const xcp_rig *r, const rig_packet *p, uint8_t pid, bool ts, uint32_t timestamp,
                      const daq_entry *entries, uint32_t n)
{
    uint8_t want[FRAC_XCP_PACKET_MAX];
    uint32_t pos = 1u;
    uint32_t i;
    want[0] = pid;
    if (ts) {
        want[1] = (uint8_t)(timestamp & 0xFFu);
        want[2] = (uint8_t)((timestamp >> 8) & 0xFFu);
        want[3] = (uint8_t)((timestamp >> 16) & 0xFFu);
        want[4] = (uint8_t)(timestamp >> 24);
        pos = 5u;
    }
    for (i = 0u; i < n; ++i) {
        if (entries[i].size != 0u) {
            memcpy(&want[pos], memory_at(r, entries[i].addr), entries[i].size);
            pos += entries[i].size;
        }
    }
    assert_int_equal(p->len, pos);
    assert_memory_equal(p->bytes, want, pos);
}

static void test_daq_two_lists_1000_events(void **state)
{
    xcp_rig *r = connected(64u, FRAC_XCP_RES_DAQ);
    uint32_t k, j, i;
    uint32_t expected = 0u;
    (void)state;
    assert_int_equal(rig_unlock(r, FRAC_XCP_RES_DAQ, true), FRAC_XCP_PID_RES);
    /* pyxcp's order: FREE, ALLOC_DAQ, every ALLOC_ODT, every ALLOC_ODT_ENTRY, then the entries */
    (void)RIG_CMD(r, FRAC_XCP_CMD_FREE_DAQ);
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_DAQ, 0u, 2u, 0u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT, 0u, 1u, 0u, 2u); /* list 1 first: PIDs follow allocation */
    (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT, 0u, 0u, 0u, 3u);
    for (j = 0u; j < 3u; ++j) {
        (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT_ENTRY, 0u, 0u, 0u, (uint8_t)j, 3u);
        expect_ok(r, 1u);
    }
    for (j = 0u; j < 2u; ++j) {
        (void)RIG_CMD(r, FRAC_XCP_CMD_ALLOC_ODT_ENTRY, 0u, 1u, 0u, (uint8_t)j, 2u);
        expect_ok(r, 1u);
    }
    for (j = 0u; j < 3u; ++j) {
        (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_PTR, 0u, 0u, 0u, (uint8_t)j, 0u);
        for (i = 0u; i < 3u; ++i) {
            write_entry(r, &k_l0[j][i]);
        }
    }
    for (j = 0u; j < 2u; ++j) {
        (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_PTR, 0u, 1u, 0u, (uint8_t)j, 0u);
        for (i = 0u; i < 2u; ++i) {
            if (k_l1[j][i].size != 0u) {
                write_entry(r, &k_l1[j][i]);
            }
        }
    }
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_LIST_MODE, FRAC_XCP_DAQ_MODE_TIMESTAMP, 0u, 0u, 0u, 0u, 1u, 0u);
    expect_ok(r, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_SET_DAQ_LIST_MODE, 0u, 1u, 0u, 0u, 0u, 3u, 0u);
    expect_ok(r, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_START_STOP_DAQ_LIST, 2u, 0u, 0u);
    expect_ok(r, 2u);
    assert_int_equal(r->res[1], 2u); /* list 0's ODTs were allocated after list 1's two */
    (void)RIG_CMD(r, FRAC_XCP_CMD_START_STOP_DAQ_LIST, 2u, 1u, 0u);
    assert_int_equal(r->res[1], 0u);
    assert_int_equal(frac_xcp_daq_event(&r->x, 0u, 1u), 0u); /* selected, not started */
    (void)RIG_CMD(r, FRAC_XCP_CMD_START_STOP_SYNCH, 1u);
    expect_ok(r, 1u);
    (void)RIG_CMD(r, FRAC_XCP_CMD_GET_STATUS);
    assert_int_equal(r->res[1] & 0x40u, 0x40u); /* DAQ_RUNNING */

    for (k = 0u; k < 1000u; ++k) {
        const uint32_t ts = 1000u * k + 17u;
        const bool l1_due = (k % 3u) == 0u;
        const uint32_t n = 3u + (l1_due ? 2u : 0u);
        r->n_dtos = 0u;
        for (i = 0u; i < RIG_MEAS_LEN; ++i) { /* the "step" changes the measurements */
            r->meas[i] = (uint8_t)((k * 7u + i * 13u) & 0xFFu);
        }
        r->cal_work[k % RIG_CAL_LEN] = (uint8_t)k;
        assert_int_equal(frac_xcp_daq_event(&r->x, FRAC_XCP_EVENT_CONTROL_STEP, ts), n);
        assert_int_equal(r->n_dtos, n);
        /* list 0 (PIDs 2, 3, 4) first in list order, then list 1 (PIDs 0, 1) */
        for (j = 0u; j < 3u; ++j) {
            check_dto(r, &r->dtos[j], (uint8_t)(2u + j), j == 0u, ts, k_l0[j], 3u);
        }
        if (l1_due) {
            for (j = 0u; j < 2u; ++j) {
                check_dto(r, &r->dtos[3u + j], (uint8_t)j, false, ts, k_l1[j], 2u);
            }
        }
        expected += n;
    }
    assert_int_equal(frac_xcp_daq_event(&r->x, 1u, 0u), 0u); /* no list on another event */
    assert_int_equal(frac_xcp_get_counters(&r->x)->dto_sent, expected);
    assert_int_equal(frac_xcp_get_counters(&r->x)->dto_dropped, 0u);
    /* overload: the port refuses, the slave counts and carries on */
    r->refuse_dto = true;
    assert_int_equal(frac_xcp_daq_event(&r->x, 0u, 0u), 3u);
    assert_int_equal(frac_xcp_get_counters(&r->x)->dto_dropped, 3u);
    /* DISCONNECT stops DAQ */
    (void)RIG_CMD(r, FRAC_XCP_CMD_DISCONNECT);
    assert_int_equal(frac_xcp_daq_event(&r->x, 0u, 0u), 0u);
}

/* ------------------------------------------------------------------ CAN FD transport */

static void test_can_frame_lengths(void **state)
{
    static const uint8_t k_want[65] = {
        0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 12, 12, 12, 16, 16, 16, 16, 20, 20, 20, 20, 24, 24, 24, 24,
        32, 32, 32, 32, 32, 32, 32, 32, 48, 48, 48, 48, 48, 48, 48, 48, 48, 48, 48, 48, 48, 48, 48, 48,
        64, 64, 64, 64, 64, 64, 64, 64, 64, 64, 64, 64, 64, 64, 64, 64,
    };
    uint32_t n;
    (void)state;
    for (n = 0u; n <= 64u; ++n) {
        assert_int_equal(frac_xcp_can_frame_length(n), k_want[n]);
    }
    assert_int_equal(frac_xcp_can_frame_length(65u), 0u);
}

static void test_can_transport_round_trip(void **state)
{
    const frac_xcp_can tl = { 0x7E0u, 0x7E1u, false, true, false, 0x00u };
    frac_xcp_can classic = tl;
    frac_can_frame in;
    frac_can_frame out;
    xcp_rig *r = &g_rig;
    (void)state;
    assert_true(rig_init(r, 64u, 0u));
    memset(&in, 0, sizeof in);
    in.id = 0x7E0u;
    in.flags = FRAC_CAN_FLAG_FD | FRAC_CAN_FLAG_BRS;
    in.len = 8u; /* CONNECT padded to 8 by the master */
    in.data[0] = FRAC_XCP_CMD_CONNECT;
    assert_true(frac_xcp_can_on_frame(&r->x, &tl, &in, &out, 0u));
    assert_int_equal(out.id, 0x7E1u);
    assert_int_equal(out.len, 8u);
    assert_int_equal(out.flags, FRAC_CAN_FLAG_FD | FRAC_CAN_FLAG_BRS);
    assert_int_equal(out.data[0], FRAC_XCP_PID_RES);
    /* UPLOAD of 20 bytes: 21-byte response in a 24-byte frame, padding 0 */
    in.len = 12u;
    in.data[0] = FRAC_XCP_CMD_SHORT_UPLOAD;
    in.data[1] = 20u;
    in.data[4] = (uint8_t)(RIG_MEAS_ADDR & 0xFFu);
    in.data[5] = (uint8_t)(RIG_MEAS_ADDR >> 8);
    assert_true(frac_xcp_can_on_frame(&r->x, &tl, &in, &out, 0u));
    assert_int_equal(out.len, 24u);
    assert_memory_equal(&out.data[1], r->meas, 20u);
    assert_int_equal(out.data[21] | out.data[22] | out.data[23], 0u);
    /* not requests: other ID, extended ID, RTR, error frame, FD frame on a classic transport */
    in.id = 0x7E1u;
    assert_false(frac_xcp_can_on_frame(&r->x, &tl, &in, &out, 0u));
    in.id = 0x7E0u;
    in.flags = FRAC_CAN_FLAG_FD | FRAC_CAN_FLAG_EXT;
    assert_false(frac_xcp_can_is_request(&tl, &in));
    in.flags = FRAC_CAN_FLAG_RTR;
    assert_false(frac_xcp_can_is_request(&tl, &in));
    in.flags = FRAC_CAN_FLAG_ERR;
    assert_false(frac_xcp_can_is_request(&tl, &in));
    classic.fd = false;
    in.flags = FRAC_CAN_FLAG_FD;
    assert_false(frac_xcp_can_is_request(&classic, &in));
    in.flags = 0u;
    in.len = 8u;
    assert_true(frac_xcp_can_is_request(&classic, &in));
    /* classic CAN with MAX_DLC_REQUIRED: every frame 8 bytes; packets above 8 do not fit */
    classic.max_dlc_required = true;
    classic.padding = 0x55u;
    assert_true(frac_xcp_can_pack(&classic, (const uint8_t[]){ 0xFFu }, 1u, &out));
    assert_int_equal(out.len, 8u);
    assert_int_equal(out.data[7], 0x55u);
    assert_int_equal(out.flags, 0u);
    assert_false(frac_xcp_can_pack(&classic, r->meas, 9u, &out));
    assert_false(frac_xcp_can_pack(&tl, r->meas, 0u, &out));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_init_refuses_bad_configs),
        cmocka_unit_test(test_connect_and_disconnected_silence),
        cmocka_unit_test(test_disconnect),
        cmocka_unit_test(test_get_status),
        cmocka_unit_test(test_synch),
        cmocka_unit_test(test_get_comm_mode_info),
        cmocka_unit_test(test_get_id),
        cmocka_unit_test(test_unknown_commands),
        cmocka_unit_test(test_get_seed_and_unlock),
        cmocka_unit_test(test_wrong_key_disconnects),
        cmocka_unit_test(test_seed_and_key_in_parts_on_classic_can),
        cmocka_unit_test(test_locked_resources_refuse_their_commands),
        cmocka_unit_test(test_set_mta),
        cmocka_unit_test(test_upload),
        cmocka_unit_test(test_short_upload),
        cmocka_unit_test(test_build_checksum),
        cmocka_unit_test(test_download),
        cmocka_unit_test(test_short_download),
        cmocka_unit_test(test_cal_pages),
        cmocka_unit_test(test_store_calibration_request),
        cmocka_unit_test(test_daq_information),
        cmocka_unit_test(test_daq_allocation_rules),
        cmocka_unit_test(test_daq_write_and_mode_rules),
        cmocka_unit_test(test_daq_two_lists_1000_events),
        cmocka_unit_test(test_can_frame_lengths),
        cmocka_unit_test(test_can_transport_round_trip),
    };
    return cmocka_run_group_tests_name("xcp", tests, NULL, NULL);
}
