/**
 * test_xcp_fuzz.c — 10^5 random command packets (LCG, fixed seed: the same packets every run)
 * into the XCP slave, with DAQ events in between, in three phases: CAN FD sizes unprotected,
 * classic CAN sizes unprotected, CAN FD with every resource locked.
 *
 * Packets (gen_packet): a quarter raw (mostly handled codes, random bytes and length), three
 * quarters structured (DAQ and memory commands with small numbers, addresses drawn near the map's
 * regions so ranges hit both sides of every edge), and every 256th packet a complete random DAQ
 * setup (scripted_daq). What must hold after every packet and every event:
 *   - the response is 0 bytes (ignored) or 1..MAX_CTO bytes starting with RES or ERR;
 *   - no read leaves the map: UPLOAD/SHORT_UPLOAD data and DTO payloads never contain the guard
 *     byte that surrounds every region (and which no region holds);
 *   - no write lands without validate_and_commit: memory changes only with an accepted commit,
 *     only inside that commit's range; measurement RAM, ROM and the guards never change;
 *   - every DTO is 1..MAX_DTO bytes with a PID below 0xFC.
 * A failed invariant prints the packet number and aborts the test.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "frac_xcp.h"
#include "xcp_rig.h"

#define FUZZ_PACKETS 100000u

static xcp_rig g_rig;

/* What must not change behind validate_and_commit's back: the memory from guard0 to guard4. */
typedef struct {
    uint8_t memory[offsetof(xcp_rig, guard4) + RIG_GUARD - offsetof(xcp_rig, guard0)];
    uint32_t commits;
    uint32_t copies;
} snapshot;

static void take(snapshot *s, const xcp_rig *r)
{
    memcpy(s->memory, r->guard0, sizeof s->memory);
    s->commits = r->commits;
    s->copies = r->copies;
}

typedef struct {
    uint32_t s;
} lcg;

static uint32_t lcg_next(lcg *g)
{
    g->s = g->s * 1664525u + 1013904223u;
    return g->s >> 8; /* 24 good bits */
}

static const uint8_t k_codes[] = {
    FRAC_XCP_CMD_CONNECT, FRAC_XCP_CMD_DISCONNECT, FRAC_XCP_CMD_GET_STATUS, FRAC_XCP_CMD_SYNCH,
    FRAC_XCP_CMD_GET_COMM_MODE_INFO, FRAC_XCP_CMD_GET_ID, FRAC_XCP_CMD_SET_REQUEST, FRAC_XCP_CMD_GET_SEED,
    FRAC_XCP_CMD_UNLOCK, FRAC_XCP_CMD_SET_MTA, FRAC_XCP_CMD_UPLOAD, FRAC_XCP_CMD_SHORT_UPLOAD,
    FRAC_XCP_CMD_BUILD_CHECKSUM, FRAC_XCP_CMD_DOWNLOAD, FRAC_XCP_CMD_SHORT_DOWNLOAD, FRAC_XCP_CMD_SET_CAL_PAGE,
    FRAC_XCP_CMD_GET_CAL_PAGE, FRAC_XCP_CMD_GET_PAG_PROCESSOR_INFO, FRAC_XCP_CMD_COPY_CAL_PAGE,
    FRAC_XCP_CMD_CLEAR_DAQ_LIST, FRAC_XCP_CMD_SET_DAQ_PTR, FRAC_XCP_CMD_WRITE_DAQ, FRAC_XCP_CMD_SET_DAQ_LIST_MODE,
    FRAC_XCP_CMD_GET_DAQ_LIST_MODE, FRAC_XCP_CMD_START_STOP_DAQ_LIST, FRAC_XCP_CMD_START_STOP_SYNCH,
    FRAC_XCP_CMD_GET_DAQ_CLOCK, FRAC_XCP_CMD_GET_DAQ_PROCESSOR_INFO, FRAC_XCP_CMD_GET_DAQ_RESOLUTION_INFO,
    FRAC_XCP_CMD_GET_DAQ_EVENT_INFO, FRAC_XCP_CMD_FREE_DAQ, FRAC_XCP_CMD_ALLOC_DAQ, FRAC_XCP_CMD_ALLOC_ODT,
    FRAC_XCP_CMD_ALLOC_ODT_ENTRY,
};

static const uint32_t k_bases[] = { RIG_MEAS_ADDR, RIG_CAL_ADDR, RIG_ROM_ADDR };

static uint32_t fuzz_address(lcg *g)
{
    const uint32_t base = k_bases[lcg_next(g) % 3u];
    return base + (lcg_next(g) % 96u) - 16u; /* 16 before the region .. past its end */
}

static bool has_guard(const uint8_t *p, uint32_t n)
{
    uint32_t i;
    for (i = 0u; i < n; ++i) {
        if (p[i] == RIG_BAD_BYTE) {
            return true;
        }
    }
    return false;
}

static void fuzz_fail(uint32_t packet, const char *what)
{
    print_error("packet %u: %s\n", (unsigned)packet, what);
    fail_msg("XCP fuzz invariant broken");
}

/* Memory changed only inside the last accepted commit's range of cal_work (or by a page copy). */
static void check_writes(const xcp_rig *r, const snapshot *b, uint32_t packet)
{
    snapshot now;
    const size_t cal = offsetof(xcp_rig, cal_work) - offsetof(xcp_rig, guard0);
    size_t i;
    take(&now, r);
    for (i = 0u; i < sizeof now.memory; ++i) {
        if (now.memory[i] == b->memory[i]) {
            continue;
        }
        if (i < cal || i >= cal + RIG_CAL_LEN) {
            fuzz_fail(packet, "memory outside the calibration working page changed");
        }
        if (now.copies == b->copies + 1u) {
            continue; /* COPY_CAL_PAGE through the port */
        }
        if (now.commits != b->commits + 1u) {
            fuzz_fail(packet, "calibration changed without an accepted validate_and_commit");
        }
        if (i - cal < r->last_offset || i - cal >= (size_t)r->last_offset + r->last_len) {
            fuzz_fail(packet, "calibration changed outside the committed range");
        }
    }
}

static void check_response(const xcp_rig *r, const uint8_t *req, uint32_t packet)
{
    const uint32_t max_cto = r->cfg.max_cto;
    if (r->res_len == 0u) {
        return;
    }
    if (r->res_len > max_cto || (r->res[0] != FRAC_XCP_PID_RES && r->res[0] != FRAC_XCP_PID_ERR)) {
        fuzz_fail(packet, "response longer than MAX_CTO or not RES/ERR");
    }
    /* the texts (GET_ID, event name) hold no guard byte either */
    if (r->res[0] == FRAC_XCP_PID_RES && (req[0] == FRAC_XCP_CMD_UPLOAD || req[0] == FRAC_XCP_CMD_SHORT_UPLOAD) &&
        has_guard(&r->res[1], r->res_len - 1u)) {
        fuzz_fail(packet, "an upload read outside the map");
    }
}

static void check_dtos(const xcp_rig *r, uint32_t packet)
{
    uint32_t i;
    for (i = 0u; i < r->n_dtos; ++i) {
        const rig_packet *p = &r->dtos[i];
        if (p->len == 0u || p->len > r->cfg.max_dto || p->bytes[0] >= 0xFCu) {
            fuzz_fail(packet, "DTO of a bad length or PID");
        }
        /* timestamps are < 2^24 here and never contain the guard byte; sampled data must not */
        if (has_guard(&p->bytes[1], p->len - 1u)) {
            fuzz_fail(packet, "a DTO sampled outside the map");
        }
    }
}

static void put_addr(uint8_t *req, uint32_t a)
{
    req[4] = (uint8_t)(a & 0xFFu);
    req[5] = (uint8_t)((a >> 8) & 0xFFu);
    req[6] = (uint8_t)((a >> 16) & 0xFFu);
    req[7] = (uint8_t)(a >> 24);
}

/* Commands of the structured packets: the DAQ and memory commands with plausible small fields. */
static const uint8_t k_structured[] = {
    FRAC_XCP_CMD_FREE_DAQ, FRAC_XCP_CMD_ALLOC_DAQ, FRAC_XCP_CMD_ALLOC_ODT, FRAC_XCP_CMD_ALLOC_ODT,
    FRAC_XCP_CMD_ALLOC_ODT_ENTRY, FRAC_XCP_CMD_ALLOC_ODT_ENTRY, FRAC_XCP_CMD_SET_DAQ_PTR, FRAC_XCP_CMD_WRITE_DAQ,
    FRAC_XCP_CMD_WRITE_DAQ, FRAC_XCP_CMD_WRITE_DAQ, FRAC_XCP_CMD_SET_DAQ_LIST_MODE,
    FRAC_XCP_CMD_START_STOP_DAQ_LIST, FRAC_XCP_CMD_START_STOP_SYNCH, FRAC_XCP_CMD_SET_MTA, FRAC_XCP_CMD_UPLOAD,
    FRAC_XCP_CMD_DOWNLOAD, FRAC_XCP_CMD_DOWNLOAD, FRAC_XCP_CMD_SHORT_DOWNLOAD, FRAC_XCP_CMD_SHORT_UPLOAD,
    FRAC_XCP_CMD_BUILD_CHECKSUM, FRAC_XCP_CMD_SET_CAL_PAGE, FRAC_XCP_CMD_COPY_CAL_PAGE,
};

/*
 * One packet into req; returns its length. A quarter are raw (85 % a handled code, random bytes
 * and length, sometimes a near-map address), three quarters structured: a command of
 * k_structured with small list / ODT / entry numbers and counts, sizes 1..8, addresses near the
 * map, so that allocation sequences complete, DAQ lists start and writes reach the port.
 */
static uint32_t gen_packet(lcg *g, uint8_t *req)
{
    const uint32_t pick = lcg_next(g);
    uint32_t len = 1u + lcg_next(g) % FRAC_XCP_PACKET_MAX;
    uint32_t i;
    for (i = 0u; i < FRAC_XCP_PACKET_MAX; ++i) {
        req[i] = (uint8_t)lcg_next(g);
    }
    if (pick % 4u == 0u) {
        req[0] = (pick % 100u < 85u) ? k_codes[(pick >> 8) % sizeof k_codes] : (uint8_t)(pick >> 16);
        if (len >= 8u && (lcg_next(g) & 1u) != 0u) {
            req[3] = (lcg_next(g) % 16u == 0u) ? 1u : 0u; /* mostly extension 0 */
            put_addr(req, fuzz_address(g));
        }
        return len;
    }
    req[0] = k_structured[(pick >> 8) % sizeof k_structured];
    req[1] = (uint8_t)(lcg_next(g) % 4u);
    req[2] = (uint8_t)(lcg_next(g) % 3u);
    req[3] = 0u;
    req[4] = (uint8_t)(lcg_next(g) % 4u);
    req[5] = (uint8_t)(lcg_next(g) % 5u);
    len = 8u + lcg_next(g) % 9u;
    switch (req[0]) {
    case FRAC_XCP_CMD_ALLOC_DAQ:
        req[2] = (uint8_t)(1u + lcg_next(g) % 3u);
        break;
    case FRAC_XCP_CMD_ALLOC_ODT:
    case FRAC_XCP_CMD_ALLOC_ODT_ENTRY:
        req[4] = (uint8_t)(req[0] == FRAC_XCP_CMD_ALLOC_ODT ? 1u + lcg_next(g) % 4u : lcg_next(g) % 4u);
        break;
    case FRAC_XCP_CMD_WRITE_DAQ:
        req[1] = 0xFFu;
        req[2] = (uint8_t)(1u + lcg_next(g) % 8u);
        put_addr(req, fuzz_address(g));
        break;
    case FRAC_XCP_CMD_SET_DAQ_LIST_MODE:
        req[1] = (lcg_next(g) & 1u) != 0u ? FRAC_XCP_DAQ_MODE_TIMESTAMP : 0u;
        req[4] = 0u;
        req[6] = (uint8_t)(1u + lcg_next(g) % 3u);
        break;
    case FRAC_XCP_CMD_START_STOP_DAQ_LIST:
    case FRAC_XCP_CMD_START_STOP_SYNCH:
        req[1] = (uint8_t)(lcg_next(g) % 3u);
        break;
    case FRAC_XCP_CMD_DOWNLOAD:
    case FRAC_XCP_CMD_UPLOAD:
        req[1] = (uint8_t)(1u + lcg_next(g) % 8u);
        break;
    case FRAC_XCP_CMD_SET_MTA:
    case FRAC_XCP_CMD_SHORT_UPLOAD:
    case FRAC_XCP_CMD_SHORT_DOWNLOAD:
        req[1] = (uint8_t)(1u + lcg_next(g) % 8u);
        put_addr(req, fuzz_address(g));
        break;
    case FRAC_XCP_CMD_BUILD_CHECKSUM:
        put_addr(req, lcg_next(g) % 40u);
        break;
    default:
        break;
    }
    return len;
}

/* One packet through the slave with every check; returns 1 if it was answered. */
static uint32_t fuzz_send(xcp_rig *r, const uint8_t *req, uint32_t len, uint32_t k)
{
    snapshot before;
    take(&before, r);
    (void)rig_cmd_n(r, req, len);
    check_response(r, req, k);
    check_writes(r, &before, k);
    return (r->res_len != 0u) ? 1u : 0u;
}

/* A complete DAQ setup with random sizes and near-map addresses, so that lists run often enough
 * for the sampling checks to see many DTOs (single random packets rarely finish a setup). */
static void scripted_daq(xcp_rig *r, lcg *g, uint32_t k)
{
    uint8_t req[FRAC_XCP_PACKET_MAX];
    const uint32_t odts = 1u + lcg_next(g) % 3u;
    uint32_t j, e;
    memset(req, 0, sizeof req);
    req[0] = FRAC_XCP_CMD_FREE_DAQ;
    (void)fuzz_send(r, req, 1u, k);
    req[0] = FRAC_XCP_CMD_ALLOC_DAQ;
    req[2] = 1u;
    (void)fuzz_send(r, req, 4u, k);
    req[0] = FRAC_XCP_CMD_ALLOC_ODT;
    req[2] = 0u;
    req[4] = (uint8_t)odts;
    (void)fuzz_send(r, req, 5u, k);
    for (j = 0u; j < odts; ++j) {
        req[0] = FRAC_XCP_CMD_ALLOC_ODT_ENTRY;
        req[4] = (uint8_t)j;
        req[5] = 3u;
        (void)fuzz_send(r, req, 6u, k);
    }
    for (j = 0u; j < odts; ++j) {
        req[0] = FRAC_XCP_CMD_SET_DAQ_PTR;
        req[4] = (uint8_t)j;
        req[5] = 0u;
        (void)fuzz_send(r, req, 6u, k);
        for (e = 0u; e < 3u; ++e) {
            req[0] = FRAC_XCP_CMD_WRITE_DAQ;
            req[1] = 0xFFu;
            req[2] = (uint8_t)(1u + lcg_next(g) % 16u);
            req[3] = 0u;
            put_addr(req, fuzz_address(g));
            (void)fuzz_send(r, req, 8u, k);
        }
    }
    memset(req, 0, sizeof req);
    req[0] = FRAC_XCP_CMD_SET_DAQ_LIST_MODE;
    req[1] = (lcg_next(g) & 1u) != 0u ? FRAC_XCP_DAQ_MODE_TIMESTAMP : 0u;
    req[6] = (uint8_t)(1u + lcg_next(g) % 2u);
    (void)fuzz_send(r, req, 8u, k);
    memset(req, 0, sizeof req);
    req[0] = FRAC_XCP_CMD_START_STOP_DAQ_LIST;
    req[1] = 1u;
    (void)fuzz_send(r, req, 4u, k);
}

static void fuzz_phase(uint8_t cto, uint8_t protect, uint32_t packets, uint32_t seed)
{
    xcp_rig *r = &g_rig;
    uint8_t req[FRAC_XCP_PACKET_MAX];
    lcg g = { seed };
    uint32_t k;
    uint32_t answered = 0u;
    assert_true(rig_init(r, cto, protect));
    for (k = 0u; k < packets; ++k) {
        const uint32_t len = gen_packet(&g, req);
        answered += fuzz_send(r, req, len, k);
        if (!frac_xcp_connected(&r->x)) {
            (void)RIG_CMD(r, FRAC_XCP_CMD_CONNECT, 0u);
        }
        if (k % 256u == 0u) {
            scripted_daq(r, &g, k);
        }
        if (k % 4u == 0u) {
            r->n_dtos = 0u;
            (void)frac_xcp_daq_event(&r->x, (uint16_t)(lcg_next(&g) % 2u), k & 0x7FFFu);
            check_dtos(r, k);
        }
    }
    print_message("xcp fuzz: MAX_CTO %u, locked 0x%02X: %u packets, %u answered, %u commits, %u DTOs sent\n",
                  (unsigned)cto, (unsigned)protect, (unsigned)packets, (unsigned)answered, (unsigned)r->commits,
                  (unsigned)frac_xcp_get_counters(&r->x)->dto_sent);
    assert_true(answered > packets / 2u); /* the fuzz reached the handlers, not just the gate */
}

static void test_fuzz_canfd_unprotected(void **state)
{
    (void)state;
    fuzz_phase(64u, 0u, FUZZ_PACKETS / 3u, 0x1234567u);
    assert_true(g_rig.commits > 0u); /* some writes passed every check */
    assert_true(frac_xcp_get_counters(&g_rig.x)->dto_sent > 0u);
}

static void test_fuzz_classic_unprotected(void **state)
{
    (void)state;
    fuzz_phase(8u, 0u, FUZZ_PACKETS / 3u, 0xBADC0DEu);
}

static void test_fuzz_canfd_locked(void **state)
{
    (void)state;
    fuzz_phase(64u, FRAC_XCP_RES_ALL, FUZZ_PACKETS - 2u * (FUZZ_PACKETS / 3u), 0x5EED5u);
    assert_int_equal(g_rig.commits, 0u); /* a random key never matches */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fuzz_canfd_unprotected),
        cmocka_unit_test(test_fuzz_classic_unprotected),
        cmocka_unit_test(test_fuzz_canfd_locked),
    };
    return cmocka_run_group_tests_name("xcp_fuzz", tests, NULL, NULL);
}
