/*
 * xcp_vectors.c - the XCP slave (firmware/src/frac_xcp.c) on target: a recorded sequence of
 * command packets replayed through frac_xcp_command, the responses printed, then a DAQ setup
 * and 100 control-step events with their DTOs. Host twin = Cortex-M4 = M0+, bit for bit
 * (tests/target/compare-host-target.sh compares the V lines).
 *
 *   V <n> <response length> <response bytes...>             one line per recorded request
 *   V <event> <DTOs> <FNV-1a of the DTO bytes> <PID of each DTO...>  one line per DAQ event
 *
 * (the hash is taken after the cost measurement: the port's send_dto only copies, like a driver)
 *
 * The port: a deterministic seed (counter), a key function (stand-in for the CMAC of phase 2),
 * validate_and_commit that refuses a byte 0xEE and otherwise copies into the working page, a
 * page copy, DTO capture. The measured "control step" between events moves every measurement.
 *
 * Cost (target only, C lines): instructions of each recorded command ("xcp_cmd.<label>"), of
 * BUILD_CHECKSUM over the largest allowed block (checksum_max bytes), and of frac_xcp_daq_event
 * per event, min / median / max / mean ("xcp_daq_event.two_lists"), plus one event on a DAQ
 * memory filled to its last cell with full 64-byte DTOs ("xcp_daq_event.full"). S lines: stack
 * of frac_xcp_command (its deepest recorded command) and of frac_xcp_daq_event.
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "frac_runner.h"
#include "frac_xcp.h"

/* ---- the slave's state: budgets.json "xcp_state" sums symbols named frac_state_xcp* ----------- */

#define DAQ_CELLS 64u
static frac_xcp frac_state_xcp;
static frac_xcp_daq_cell frac_state_xcp_daq[DAQ_CELLS];

/* ---- the memory behind the map ---------------------------------------------------------------- */

#define MEAS_ADDR 0x20000000u
#define CAL_ADDR 0x20001000u
#define ID_ADDR 0x00080000u
#define MEAS_WORDS 32u
#define CAL_BYTES 64u
#define CHECKSUM_MAX 256u

static int32_t s_meas[MEAS_WORDS];     /* "signals": 128 bytes, rewritten by every step */
static uint8_t s_cal_work[CAL_BYTES];  /* working page (RAM) */
static const uint8_t k_cal_ref[CAL_BYTES] = {
    0x10, 0x00, 0x00, 0x00, 0x20, 0x00, 0x00, 0x00, 0x30, 0x00, 0x00, 0x00, 0x40, 0x00, 0x00, 0x00,
    0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x09, 0x0A, 0x0B, 0x0C, 0x0D, 0x0E, 0x0F, 0x10,
    0x11, 0x12, 0x13, 0x14, 0x15, 0x16, 0x17, 0x18, 0x19, 0x1A, 0x1B, 0x1C, 0x1D, 0x1E, 0x1F, 0x20,
    0x7F, 0x80, 0x81, 0xFE, 0xFF, 0x00, 0x55, 0xAA, 0x5A, 0xA5, 0xC3, 0x3C, 0x96, 0x69, 0x42, 0x24,
};
static const uint8_t k_rom[16] = { 'F', 'R', 'A', 'C', '-', 'X', 'C', 'P', 1, 2, 3, 4, 5, 6, 7, 8 };
static const uint8_t k_id[] = "FRAC ECU xcp-vectors";
static const uint8_t k_event[] = "control_step";

static const frac_xcp_region k_regions[3] = {
    { MEAS_ADDR, sizeof s_meas, (const uint8_t *)s_meas, NULL, FRAC_XCP_ACCESS_READ | FRAC_XCP_ACCESS_DAQ },
    { CAL_ADDR, CAL_BYTES, s_cal_work, k_cal_ref,
      FRAC_XCP_ACCESS_READ | FRAC_XCP_ACCESS_WRITE | FRAC_XCP_ACCESS_DAQ },
    { ID_ADDR, sizeof k_rom, k_rom, NULL, FRAC_XCP_ACCESS_READ },
};
static const frac_xcp_id k_ids[1] = { { 0u, sizeof k_id - 1u, k_id } };

static const frac_xcp_config k_cfg = {
    k_regions, 3u, k_ids, 1u, k_event, sizeof k_event - 1u, 1u, FRAC_XCP_UNIT_1MS,
    64u, 64u, FRAC_XCP_RES_ALL, CHECKSUM_MAX, frac_state_xcp_daq, DAQ_CELLS,
};

/* ---- the port ---------------------------------------------------------------------------------- */

#define DTO_KEEP 16u

typedef struct {
    uint32_t seeds;
    uint32_t dtos;
    uint8_t kept[DTO_KEEP][FRAC_XCP_PACKET_MAX]; /* the DTOs of one event, as a CAN driver's mailboxes */
    uint8_t kept_len[DTO_KEEP];
} port_state;

static port_state s_port;

static uint32_t fnv(uint32_t h, const uint8_t *p, uint32_t n)
{
    uint32_t i;
    for (i = 0u; i < n; ++i) {
        h = (h ^ p[i]) * 16777619u;
    }
    return h;
}

/* Transmit stand-in: copy into a mailbox (what a CAN driver does); hashed after the measurement. */
static int send_dto(void *ctx, const uint8_t *packet, uint32_t len)
{
    port_state *s = (port_state *)ctx;
    if (s->dtos < DTO_KEEP) {
        memcpy(s->kept[s->dtos], packet, len);
        s->kept_len[s->dtos] = (uint8_t)len;
    }
    ++s->dtos;
    return 0;
}

/* FNV-1a over the event's DTOs (bytes of each, in order). */
static uint32_t dto_hash(const port_state *s)
{
    uint32_t h = 2166136261u;
    uint32_t i;
    for (i = 0u; i < s->dtos && i < DTO_KEEP; ++i) {
        h = fnv(h, s->kept[i], s->kept_len[i]);
    }
    return h;
}

static uint32_t get_seed(void *ctx, uint8_t resource, uint8_t *seed, uint32_t max_len)
{
    port_state *s = (port_state *)ctx;
    uint32_t i;
    (void)max_len;
    ++s->seeds;
    for (i = 0u; i < 16u; ++i) {
        seed[i] = (uint8_t)((s->seeds * 0x9Du) ^ (i * 0x3Bu) ^ resource);
    }
    return 16u;
}

/* Stand-in key: key[i] = seed[i] ^ seed[15 - i] ^ 0x5A ^ i (phase 2 binds AES-128-CMAC). */
static uint8_t key_byte(const uint8_t *seed, uint32_t i)
{
    return (uint8_t)(seed[i] ^ seed[15u - i] ^ 0x5Au ^ i);
}

static uint32_t compute_key(void *ctx, uint8_t resource, const uint8_t *seed, uint32_t seed_len, uint8_t *key,
                            uint32_t max_len)
{
    uint32_t i;
    (void)ctx;
    (void)resource;
    (void)max_len;
    if (seed_len != 16u) {
        return 0u;
    }
    for (i = 0u; i < 16u; ++i) {
        key[i] = key_byte(seed, i);
    }
    return 16u;
}

static frac_xcp_hook_result validate_and_commit(void *ctx, uint32_t region, uint32_t offset, const uint8_t *data,
                                                uint32_t len)
{
    uint32_t i;
    (void)ctx;
    if (region != 1u) {
        return FRAC_XCP_HOOK_PROTECTED;
    }
    for (i = 0u; i < len; ++i) {
        if (data[i] == 0xEEu) {
            return FRAC_XCP_HOOK_REJECTED;
        }
    }
    memcpy(&s_cal_work[offset], data, len);
    return FRAC_XCP_HOOK_OK;
}

static frac_xcp_hook_result copy_cal_page(void *ctx, uint8_t src, uint8_t dst)
{
    (void)ctx;
    if (src == FRAC_XCP_PAGE_REFERENCE && dst == FRAC_XCP_PAGE_WORKING) {
        memcpy(s_cal_work, k_cal_ref, CAL_BYTES);
    }
    return FRAC_XCP_HOOK_OK;
}

static void init_slave(void)
{
    frac_xcp_port port;
    memset(&port, 0, sizeof port);
    memset(&s_port, 0, sizeof s_port);
    port.ctx = &s_port;
    port.send_dto = send_dto;
    port.get_seed = get_seed;
    port.compute_key = compute_key;
    port.validate_and_commit = validate_and_commit;
    port.copy_cal_page = copy_cal_page;
    memcpy(s_cal_work, k_cal_ref, CAL_BYTES);
    FRAC_CHECK(frac_xcp_init(&frac_state_xcp, &k_cfg, &port));
}

/* ---- the recorded requests -------------------------------------------------------------------- */

/* Placeholders (codes no command uses): UNLOCK with the key of the last seed, built at run time. */
#define KEY_CAL 0x01u
#define KEY_DAQ 0x02u

typedef struct {
    const char *label;
    uint8_t len;
    uint8_t bytes[20];
} request;

#define A32(a) (uint8_t)((a) & 0xFFu), (uint8_t)(((a) >> 8) & 0xFFu), (uint8_t)(((a) >> 16) & 0xFFu), \
               (uint8_t)((a) >> 24)

static const request k_session[] = {
    { "status_disconnected", 1u, { 0xFD } },
    { "connect", 8u, { 0xFF, 0x00, 0, 0, 0, 0, 0, 0 } },
    { "get_status", 1u, { 0xFD } },
    { "comm_mode_info", 1u, { 0xFB } },
    { "get_id", 2u, { 0xFA, 0x00 } },
    { "upload_id", 2u, { 0xF5, 20u } },
    { "download_locked", 3u, { 0xF0, 1u, 0x11 } },
    { "unlock_no_seed", 3u, { 0xF7, 16u, 0x00 } },
    { "get_seed_cal", 3u, { 0xF8, 0x00, 0x01 } },
    { "unlock_cal", 18u, { KEY_CAL } },
    { "get_seed_daq", 3u, { 0xF8, 0x00, 0x04 } },
    { "unlock_daq", 18u, { KEY_DAQ } },
    { "get_seed_unlocked", 3u, { 0xF8, 0x00, 0x01 } },
    { "set_mta_meas", 8u, { 0xF6, 0, 0, 0, A32(MEAS_ADDR) } },
    { "upload_meas", 2u, { 0xF5, 63u } },
    { "upload_too_long", 2u, { 0xF5, 64u } },
    { "short_upload_rom", 8u, { 0xF4, 16u, 0, 0, A32(ID_ADDR) } },
    { "short_upload_outside", 8u, { 0xF4, 4u, 0, 0, A32(ID_ADDR + 14u) } },
    { "set_mta_unmapped", 8u, { 0xF6, 0, 0, 0, A32(0x40000000u) } },
    { "set_mta_cal", 8u, { 0xF6, 0, 0, 0, A32(CAL_ADDR + 8u) } },
    { "download", 10u, { 0xF0, 8u, 1, 2, 3, 4, 5, 6, 7, 8 } },
    { "download_rejected", 6u, { 0xF0, 4u, 9, 0xEE, 9, 9 } },
    { "short_download", 12u, { 0xED, 4u, 0, 0, A32(CAL_ADDR), 0x44, 0x33, 0x22, 0x11 } },
    { "download_rom", 11u, { 0xED, 2u, 0, 0, A32(ID_ADDR), 1, 2 } },
    { "set_mta_cal0", 8u, { 0xF6, 0, 0, 0, A32(CAL_ADDR) } },
    { "checksum_cal", 8u, { 0xF3, 0, 0, 0, A32(CAL_BYTES) } },
    { "checksum_too_big", 8u, { 0xF3, 0, 0, 0, A32(CHECKSUM_MAX + 1u) } },
    { "xcp_page_reference", 4u, { 0xEB, 0x02, 0, 1 } },
    { "short_upload_ref", 8u, { 0xF4, 8u, 0, 0, A32(CAL_ADDR + 8u) } },
    { "download_reference", 3u, { 0xF0, 1u, 0x01 } },
    { "xcp_page_working", 4u, { 0xEB, 0x02, 0, 0 } },
    { "copy_ref_to_work", 5u, { 0xE4, 0, 1, 0, 0 } },
    { "short_upload_work", 8u, { 0xF4, 8u, 0, 0, A32(CAL_ADDR + 8u) } },
    { "get_cal_page", 3u, { 0xEA, 0x02, 0 } },
    { "ecu_page_no_hook", 4u, { 0xEB, 0x01, 0, 1 } },
    { "synch", 1u, { 0xFC } },
    { "unknown", 1u, { 0xC0 } },
    { "daq_processor_info", 1u, { 0xDA } },
    { "daq_resolution_info", 1u, { 0xD9 } },
    { "daq_event_info", 4u, { 0xD7, 0, 0, 0 } },
    { "daq_clock", 1u, { 0xDC } },
    { "disconnect", 1u, { 0xFE } },
    { "upload_disconnected", 2u, { 0xF5, 1u } },
};

/* DAQ setup (after connect + unlock): list 0 = 3 ODTs with timestamp, prescaler 1, list 1 = 2 ODTs,
 * prescaler 4; entries on the measurements and the working page. */
static const request k_daq_setup[] = {
    { "free_daq", 1u, { 0xD6 } },
    { "alloc_daq", 4u, { 0xD5, 0, 2, 0 } },
    { "alloc_odt0", 5u, { 0xD4, 0, 0, 0, 3 } },
    { "alloc_odt1", 5u, { 0xD4, 0, 1, 0, 2 } },
    { "alloc_entry00", 6u, { 0xD3, 0, 0, 0, 0, 3 } },
    { "alloc_entry01", 6u, { 0xD3, 0, 0, 0, 1, 2 } },
    { "alloc_entry02", 6u, { 0xD3, 0, 0, 0, 2, 1 } },
    { "alloc_entry10", 6u, { 0xD3, 0, 1, 0, 0, 4 } },
    { "alloc_entry11", 6u, { 0xD3, 0, 1, 0, 1, 1 } },
    { "daq_ptr00", 6u, { 0xE2, 0, 0, 0, 0, 0 } },
    { "write_daq", 8u, { 0xE1, 0xFF, 4, 0, A32(MEAS_ADDR) } },
    { "write_daq", 8u, { 0xE1, 0xFF, 16, 0, A32(MEAS_ADDR + 16u) } },
    { "write_daq", 8u, { 0xE1, 0xFF, 8, 0, A32(CAL_ADDR) } },
    { "daq_ptr01", 6u, { 0xE2, 0, 0, 0, 1, 0 } },
    { "write_daq", 8u, { 0xE1, 0xFF, 32, 0, A32(MEAS_ADDR + 32u) } },
    { "write_daq", 8u, { 0xE1, 0xFF, 31, 0, A32(MEAS_ADDR + 64u) } },
    { "daq_ptr02", 6u, { 0xE2, 0, 0, 0, 2, 0 } },
    { "write_daq", 8u, { 0xE1, 0xFF, 2, 0, A32(MEAS_ADDR + 126u) } },
    { "write_daq_too_big", 8u, { 0xE1, 0xFF, 64, 0, A32(MEAS_ADDR) } },
    { "daq_ptr10", 6u, { 0xE2, 0, 1, 0, 0, 0 } },
    { "write_daq", 8u, { 0xE1, 0xFF, 4, 0, A32(MEAS_ADDR + 4u) } },
    { "write_daq", 8u, { 0xE1, 0xFF, 4, 0, A32(MEAS_ADDR + 8u) } },
    { "write_daq", 8u, { 0xE1, 0xFF, 4, 0, A32(MEAS_ADDR + 12u) } },
    { "write_daq_rom", 8u, { 0xE1, 0xFF, 4, 0, A32(ID_ADDR) } },
    { "daq_ptr11", 6u, { 0xE2, 0, 1, 0, 1, 0 } },
    { "write_daq", 8u, { 0xE1, 0xFF, 63, 0, A32(MEAS_ADDR + 1u) } },
    { "list_mode0", 8u, { 0xE0, 0x10, 0, 0, 0, 0, 1, 0 } },
    { "list_mode1", 8u, { 0xE0, 0x00, 1, 0, 0, 0, 4, 0 } },
    { "select0", 4u, { 0xDE, 2, 0, 0 } },
    { "select1", 4u, { 0xDE, 2, 1, 0 } },
    { "start_synch", 2u, { 0xDD, 1 } },
    { "get_list_mode", 4u, { 0xDF, 0, 0, 0 } },
    { "write_daq_running", 8u, { 0xE1, 0xFF, 4, 0, A32(MEAS_ADDR) } },
    { "alloc_daq_again", 4u, { 0xD5, 0, 1, 0 } },
    { "get_status", 1u, { 0xFD } },
};

typedef struct {
    uint8_t req[FRAC_XCP_PACKET_MAX];
    uint32_t len;
    uint8_t res[FRAC_XCP_PACKET_MAX];
    uint32_t res_len;
    uint8_t last_seed[FRAC_XCP_SEED_MAX];
} cmd_ctx;

static cmd_ctx s_cmd;

static void run_command(void *p)
{
    cmd_ctx *c = (cmd_ctx *)p;
    c->res_len = frac_xcp_command(&frac_state_xcp, c->req, c->len, c->res, 0x12345678u);
}

/* Replay the table, one V line per response (index continues from *n), one C line per command. */
static void replay(const request *t, uint32_t count, uint32_t *n)
{
    uint32_t i, k;
    for (i = 0u; i < count; ++i) {
        int32_t v[2u + FRAC_XCP_PACKET_MAX];
        frac_cost_result_t cost;
        memset(s_cmd.req, 0, sizeof s_cmd.req);
        memcpy(s_cmd.req, t[i].bytes, sizeof t[i].bytes);
        s_cmd.len = t[i].len;
        if (t[i].bytes[0] == KEY_CAL || t[i].bytes[0] == KEY_DAQ) { /* UNLOCK with the key of the last seed */
            s_cmd.req[0] = FRAC_XCP_CMD_UNLOCK;
            s_cmd.req[1] = 16u;
            for (k = 0u; k < 16u; ++k) {
                s_cmd.req[2u + k] = key_byte(s_cmd.last_seed, k);
            }
        }
        cost = frac_cost_measure(run_command, &s_cmd, 1u);
        if (s_cmd.req[0] == FRAC_XCP_CMD_GET_SEED && s_cmd.res_len == 18u) {
            memcpy(s_cmd.last_seed, &s_cmd.res[2], 16u);
        }
        v[0] = (int32_t)s_cmd.res_len;
        for (k = 0u; k < s_cmd.res_len; ++k) {
            v[1u + k] = s_cmd.res[k];
        }
        frac_emit_i32(*n, v, 1u + s_cmd.res_len);
        ++*n;
        if (frac_cost_available()) {
            frac_out_cost_line("xcp_cmd", t[i].label, "max", cost.total_instr, cost.total_instr, 1u);
        }
    }
}

static void expect_last(uint8_t pid)
{
    FRAC_CHECK_EQ(s_cmd.res[0], pid);
}

/* ---- cases ----------------------------------------------------------------------------------- */

/* The step: every measurement moves, deterministically. */
static void step_signals(uint32_t k)
{
    uint32_t i;
    for (i = 0u; i < MEAS_WORDS; ++i) {
        s_meas[i] = (int32_t)((k * 2654435761u) ^ (i * 40503u)) - (int32_t)(i << 20);
    }
}

static void case_session(void)
{
    uint32_t n = 0u;
    init_slave();
    step_signals(1u);
    replay(k_session, sizeof k_session / sizeof k_session[0], &n);
    FRAC_CHECK_EQ(s_cmd.res_len, 0u); /* the last request came after DISCONNECT */
    FRAC_CHECK_EQ(frac_xcp_get_counters(&frac_state_xcp)->key_failures, 0u);
    FRAC_CHECK_EQ(frac_xcp_get_counters(&frac_state_xcp)->writes_committed, 2u);
    FRAC_CHECK_EQ(s_cal_work[8], k_cal_ref[8]); /* COPY_CAL_PAGE reverted the download */
    FRAC_CHECK_EQ(s_cal_work[0], k_cal_ref[0]);
    FRAC_CHECK_EQ(frac_xcp_locked(&frac_state_xcp), FRAC_XCP_RES_ALL);
}

typedef struct {
    uint32_t ts;
    uint32_t sent;
} event_ctx;

static void run_event(void *p)
{
    event_ctx *e = (event_ctx *)p;
    e->sent = frac_xcp_daq_event(&frac_state_xcp, FRAC_XCP_EVENT_CONTROL_STEP, e->ts);
}

#define DAQ_EVENTS 100u
static uint16_t s_event_cost[DAQ_EVENTS];

static void connect_and_unlock(uint32_t *n)
{
    static const request k_open[] = {
        { "connect", 2u, { 0xFF, 0x00 } },
        { "get_seed_daq", 3u, { 0xF8, 0x00, 0x04 } },
        { "unlock_daq", 18u, { KEY_DAQ } },
    };
    replay(k_open, 3u, n);
    expect_last(FRAC_XCP_PID_RES);
}

static void case_daq(void)
{
    uint32_t n = 0u;
    uint32_t k;
    uint64_t total = 0u;
    event_ctx e;
    init_slave();
    connect_and_unlock(&n);
    replay(k_daq_setup, sizeof k_daq_setup / sizeof k_daq_setup[0], &n);
    expect_last(FRAC_XCP_PID_RES);
    for (k = 0u; k < DAQ_EVENTS; ++k) {
        int32_t v[2u + 16u];
        uint32_t i;
        frac_cost_result_t c;
        step_signals(k);
        s_port.dtos = 0u;
        e.ts = 1000u * k + 250u;
        c = frac_cost_measure(run_event, &e, 1u);
        s_event_cost[k] = (c.total_instr > 65535u) ? (uint16_t)65535u : (uint16_t)c.total_instr;
        total += c.total_instr;
        FRAC_CHECK_EQ(e.sent, s_port.dtos);
        FRAC_CHECK_EQ(s_port.dtos, (k % 4u == 0u) ? 5u : 3u); /* list 1 every 4th event */
        v[0] = (int32_t)s_port.dtos;
        v[1] = (int32_t)dto_hash(&s_port);
        for (i = 0u; i < s_port.dtos && i < DTO_KEEP; ++i) {
            v[2u + i] = s_port.kept[i][0]; /* PID */
        }
        frac_emit_i32(n + k, v, 2u + s_port.dtos);
    }
    FRAC_CHECK_EQ(frac_xcp_get_counters(&frac_state_xcp)->dto_dropped, 0u);
    if (frac_cost_available()) {
        frac_out_cost_stats("xcp_daq_event", "two_lists", s_event_cost, DAQ_EVENTS, total);
        (void)frac_report_stack("xcp_daq_event", run_event, &e);
    }
}

/* Worst cases: BUILD_CHECKSUM over checksum_max bytes; one event with every DAQ cell in use and
 * every DTO 64 bytes (1 list, 9 ODTs x 6 entries = 64 cells; 63 payload bytes per ODT); the stack
 * of the command path. */
static void case_worst(void)
{
    static const uint8_t k_sizes[6] = { 16u, 16u, 16u, 8u, 4u, 3u }; /* 63 bytes */
    uint32_t n = 0u;
    uint32_t j, i;
    event_ctx e;
    init_slave();
    connect_and_unlock(&n);
    memset(s_cmd.req, 0, sizeof s_cmd.req);
    s_cmd.req[0] = FRAC_XCP_CMD_SET_MTA;
    s_cmd.req[4] = (uint8_t)(MEAS_ADDR & 0xFFu);
    s_cmd.req[7] = (uint8_t)(MEAS_ADDR >> 24);
    s_cmd.len = 8u;
    run_command(&s_cmd);
    expect_last(FRAC_XCP_PID_RES);
    s_cmd.req[0] = FRAC_XCP_CMD_BUILD_CHECKSUM;
    s_cmd.req[4] = (uint8_t)(sizeof s_meas);
    s_cmd.req[7] = 0u;
    (void)frac_report_cost("xcp_cmd.checksum_128B", run_command, &s_cmd, 1u);
    expect_last(FRAC_XCP_PID_RES);
    {
        int32_t v[3] = { (int32_t)s_cmd.res_len, s_cmd.res[4], s_cmd.res[5] };
        frac_emit_i32(n++, v, 3u);
    }
    /* 1 list + 9 ODTs + 54 entries = 64 cells */
    {
        uint8_t *q = s_cmd.req;
        memset(q, 0, sizeof s_cmd.req);
        q[0] = FRAC_XCP_CMD_FREE_DAQ;
        s_cmd.len = 1u;
        run_command(&s_cmd);
        q[0] = FRAC_XCP_CMD_ALLOC_DAQ;
        q[2] = 1u;
        s_cmd.len = 4u;
        run_command(&s_cmd);
        q[0] = FRAC_XCP_CMD_ALLOC_ODT;
        q[2] = 0u;
        q[4] = 9u;
        s_cmd.len = 5u;
        run_command(&s_cmd);
        for (j = 0u; j < 9u; ++j) {
            q[0] = FRAC_XCP_CMD_ALLOC_ODT_ENTRY;
            q[4] = (uint8_t)j;
            q[5] = 6u;
            s_cmd.len = 6u;
            run_command(&s_cmd);
            expect_last(FRAC_XCP_PID_RES);
        }
        q[0] = FRAC_XCP_CMD_ALLOC_DAQ; /* nothing left: the ASAM error, no crash */
        run_command(&s_cmd);
        for (j = 0u; j < 9u; ++j) {
            uint32_t addr = MEAS_ADDR + 8u * j;
            q[0] = FRAC_XCP_CMD_SET_DAQ_PTR;
            q[2] = 0u;
            q[4] = (uint8_t)j;
            q[5] = 0u;
            s_cmd.len = 6u;
            run_command(&s_cmd);
            for (i = 0u; i < 6u; ++i) {
                q[0] = FRAC_XCP_CMD_WRITE_DAQ;
                q[1] = 0xFFu;
                q[2] = k_sizes[i];
                q[3] = 0u;
                q[4] = (uint8_t)(addr & 0xFFu);
                q[5] = (uint8_t)((addr >> 8) & 0xFFu);
                q[6] = (uint8_t)((addr >> 16) & 0xFFu);
                q[7] = (uint8_t)(addr >> 24);
                s_cmd.len = 8u;
                run_command(&s_cmd);
                expect_last(FRAC_XCP_PID_RES);
                addr += k_sizes[i];
            }
        }
        q[0] = FRAC_XCP_CMD_START_STOP_DAQ_LIST;
        q[1] = 1u;
        q[2] = 0u;
        s_cmd.len = 4u;
        run_command(&s_cmd);
        expect_last(FRAC_XCP_PID_RES);
    }
    step_signals(7u);
    s_port.dtos = 0u;
    e.ts = 99u;
    (void)frac_report_cost("xcp_daq_event.full_9x64B", run_event, &e, 1u);
    FRAC_CHECK_EQ(s_port.dtos, 9u);
    {
        int32_t v[2] = { (int32_t)s_port.dtos, (int32_t)dto_hash(&s_port) };
        frac_emit_i32(n++, v, 2u);
    }
    /* stack of the command path: the deepest handler, UNLOCK with the key compare */
    memset(s_cmd.req, 0, sizeof s_cmd.req);
    s_cmd.req[0] = FRAC_XCP_CMD_GET_SEED;
    s_cmd.req[2] = FRAC_XCP_RES_CALPAG;
    s_cmd.len = 3u;
    run_command(&s_cmd);
    memcpy(s_cmd.last_seed, &s_cmd.res[2], 16u);
    s_cmd.req[0] = FRAC_XCP_CMD_UNLOCK;
    s_cmd.req[1] = 16u;
    for (i = 0u; i < 16u; ++i) {
        s_cmd.req[2u + i] = key_byte(s_cmd.last_seed, i);
    }
    s_cmd.len = 18u;
    (void)frac_report_stack("xcp_command_unlock", run_command, &s_cmd);
    expect_last(FRAC_XCP_PID_RES);
    FRAC_CHECK_EQ(frac_xcp_locked(&frac_state_xcp), 0u);
}

const char frac_suite_name[] = "xcp-vectors";
const frac_case_t frac_suite_cases[] = {
    { "xcp_session", case_session, 0u },
    { "xcp_daq", case_daq, 0u },
    { "xcp_worst", case_worst, 0u },
};
const size_t frac_suite_count = sizeof frac_suite_cases / sizeof frac_suite_cases[0];
