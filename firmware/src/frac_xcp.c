/**
 * @file frac_xcp.c
 * @brief ASAM XCP 1.x slave protocol layer (frac_xcp.h; docs/xcp.md is the specification).
 *
 * One dispatch table keyed by command code gives each command its handler, its minimum packet
 * length and the resource that protects it; the checks that every command shares (connected,
 * length, protection) are written once in frac_xcp_command(). Memory is reached only through
 * map_find() (the injected address map) and written only through port.validate_and_commit().
 */
#include "frac_xcp.h"

#include <stddef.h>
#include <string.h>

/* ---- internal state values ------------------------------------------------------------------ */

#define MTA_MAP 0u  /* x->mta is an XCP address of the map */
#define MTA_TEXT 1u /* x->mta is an offset into x->mta_text (GET_ID answer, event channel name) */

#define SEED_NONE 0u
#define SEED_SENDING 1u /* GET_SEED parts still to send */
#define SEED_SENT 2u    /* UNLOCK may follow */

#define ALLOC_FREE 0u    /* after FREE_DAQ (and init): ALLOC_DAQ next */
#define ALLOC_LISTS 1u   /* after ALLOC_DAQ: ALLOC_ODT next */
#define ALLOC_ODTS 2u    /* after ALLOC_ODT: more ALLOC_ODT or ALLOC_ODT_ENTRY */
#define ALLOC_ENTRIES 3u /* after ALLOC_ODT_ENTRY: more ALLOC_ODT_ENTRY */

#define LIST_SELECTED 0x01u
#define LIST_RUNNING 0x02u
#define LIST_HAS_ODTS 0x04u

/* GET_STATUS session status bits */
#define SESSION_STORE_CAL_REQ 0x01u
#define SESSION_DAQ_RUNNING 0x40u

/* GET_DAQ_LIST_MODE bits */
#define LIST_MODE_SELECTED 0x40u
#define LIST_MODE_RUNNING 0x80u

/* CONNECT: COMM_MODE_BASIC = Intel byte order, byte granularity, no slave block mode, OPTIONAL
 * (GET_COMM_MODE_INFO answers); protocol and transport layer version 1. */
#define COMM_MODE_BASIC 0x80u
#define XCP_PROTOCOL_VERSION 0x01u
#define XCP_TRANSPORT_VERSION 0x01u
#define XCP_DRIVER_VERSION 0x10u
/* GET_DAQ_PROCESSOR_INFO: dynamic configuration, prescaler, timestamps; no resume, bit STIM,
 * PID_OFF, overload indication. DAQ_KEY_BYTE 0: absolute ODT number, free address extension. */
#define DAQ_PROPERTIES 0x13u
#define DAQ_KEY_BYTE 0x00u
/* GET_DAQ_RESOLUTION_INFO TIMESTAMP_MODE: size 4 bytes, not fixed, unit 1 us. */
#define TIMESTAMP_MODE (FRAC_XCP_TIMESTAMP_BYTES | (FRAC_XCP_UNIT_1US << 4))
/* GET_DAQ_EVENT_INFO: DAQ direction, EVENT consistency (every list of the event sampled in one call). */
#define EVENT_PROPERTIES 0x84u

/* ---- small helpers ------------------------------------------------------------------------- */

static void bump(uint32_t *c)
{
    if (*c != UINT32_MAX) {
        ++*c;
    }
}

static uint16_t get16(const uint8_t *p)
{
    return (uint16_t)((uint16_t)p[0] | (uint16_t)((uint16_t)p[1] << 8));
}

static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void put16(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
}

static void put32(uint8_t *p, uint32_t v)
{
    put16(p, v & 0xFFFFu);
    put16(&p[2], v >> 16);
}

static uint32_t min_u32(uint32_t a, uint32_t b)
{
    return (a < b) ? a : b;
}

/* An ERR packet: PID, code. */
static uint32_t err(uint8_t *res, uint8_t code)
{
    res[0] = FRAC_XCP_PID_ERR;
    res[1] = code;
    return 2u;
}

/* A positive response without parameters. */
static uint32_t ok(uint8_t *res)
{
    res[0] = FRAC_XCP_PID_RES;
    return 1u;
}

static uint8_t hook_error(frac_xcp_hook_result v)
{
    switch (v) {
    case FRAC_XCP_HOOK_REJECTED:
        return FRAC_XCP_ERR_OUT_OF_RANGE;
    case FRAC_XCP_HOOK_PROTECTED:
        return FRAC_XCP_ERR_WRITE_PROTECTED;
    case FRAC_XCP_HOOK_BUSY:
        return FRAC_XCP_ERR_CMD_BUSY;
    case FRAC_XCP_HOOK_OK:
    default:
        return FRAC_XCP_ERR_GENERIC;
    }
}

/* ---- CRC-16/CCITT-FALSE ---------------------------------------------------------------------- */

/* crc << 4 reduction of each nibble value: k_crc16_nibble[n] = CRC of n << 12 (poly 0x1021). */
static const uint16_t k_crc16_nibble[16] = {
    0x0000u, 0x1021u, 0x2042u, 0x3063u, 0x4084u, 0x50A5u, 0x60C6u, 0x70E7u,
    0x8108u, 0x9129u, 0xA14Au, 0xB16Bu, 0xC18Cu, 0xD1ADu, 0xE1CEu, 0xF1EFu,
};

uint16_t frac_xcp_crc16_ccitt(uint16_t crc, const uint8_t *data, uint32_t len)
{
    uint32_t i;
    uint32_t c = crc;
    for (i = 0u; i < len; ++i) {
        c = ((c << 4) & 0xFFFFu) ^ k_crc16_nibble[((c >> 12) ^ ((uint32_t)data[i] >> 4)) & 0x0Fu];
        c = ((c << 4) & 0xFFFFu) ^ k_crc16_nibble[((c >> 12) ^ (uint32_t)data[i]) & 0x0Fu];
    }
    return (uint16_t)c;
}

/* ---- the address map ----------------------------------------------------------------------- */

/*
 * map_find — the region holding all of [addr, addr + len), len >= 1. need: FRAC_XCP_ACCESS_* bit
 * the region must grant (0: any). Returns 0 and sets *region, *offset, or an error code:
 * no region holds addr -> ERR_ACCESS_DENIED; the range runs past its region -> ERR_OUT_OF_RANGE;
 * access not granted -> ERR_WRITE_PROTECTED (write) / ERR_ACCESS_DENIED. Overflow-free: only
 * differences inside a region are formed. O(region_count).
 */
static uint8_t map_find(frac_xcp *x, uint32_t addr, uint32_t len, uint8_t need, uint32_t *region,
                        uint32_t *offset)
{
    const frac_xcp_config *cfg = x->cfg;
    uint32_t i;
    for (i = 0u; i < cfg->region_count; ++i) {
        const frac_xcp_region *r = &cfg->regions[i];
        if (addr >= r->address && (addr - r->address) < r->length) {
            const uint32_t off = addr - r->address;
            if (len > r->length - off) {
                bump(&x->counters.out_of_map);
                return FRAC_XCP_ERR_OUT_OF_RANGE;
            }
            if (need != 0u && (r->access & need) == 0u) {
                if (need == FRAC_XCP_ACCESS_WRITE) {
                    return FRAC_XCP_ERR_WRITE_PROTECTED;
                }
                bump(&x->counters.out_of_map);
                return FRAC_XCP_ERR_ACCESS_DENIED;
            }
            *region = i;
            *offset = off;
            return 0u;
        }
    }
    bump(&x->counters.out_of_map);
    return FRAC_XCP_ERR_ACCESS_DENIED;
}

/* The bytes at the MTA, len >= 1: a pointer into the map (page chosen by the XCP page) or into
 * one of the core's texts. 0 or an error code; the MTA is not moved. */
static uint8_t mta_read(frac_xcp *x, uint32_t len, const uint8_t **p)
{
    uint32_t region = 0u;
    uint32_t offset = 0u;
    uint8_t e;
    const frac_xcp_region *r;
    if (x->mta_kind == MTA_TEXT) {
        if (x->mta > x->mta_text_length || len > x->mta_text_length - x->mta) {
            return FRAC_XCP_ERR_OUT_OF_RANGE;
        }
        *p = &x->mta_text[x->mta];
        return 0u;
    }
    e = map_find(x, x->mta, len, FRAC_XCP_ACCESS_READ, &region, &offset);
    if (e != 0u) {
        return e;
    }
    r = &x->cfg->regions[region];
    *p = ((x->xcp_page == FRAC_XCP_PAGE_REFERENCE && r->reference != NULL) ? r->reference : r->data) + offset;
    return 0u;
}

static void mta_set_text(frac_xcp *x, const uint8_t *text, uint32_t length)
{
    x->mta_kind = MTA_TEXT;
    x->mta = 0u;
    x->mta_text = text;
    x->mta_text_length = (text != NULL) ? length : 0u;
}

static void mta_set_map(frac_xcp *x, uint32_t addr)
{
    x->mta_kind = MTA_MAP;
    x->mta = addr;
    x->mta_text = NULL;
    x->mta_text_length = 0u;
}

/*
 * write_bytes — the one write path: n bytes for XCP address addr, offered whole to
 * validate_and_commit. 0 when the port applied them, else the error code (nothing changed).
 */
static uint8_t write_bytes(frac_xcp *x, uint32_t addr, const uint8_t *data, uint32_t n)
{
    uint32_t region = 0u;
    uint32_t offset = 0u;
    uint8_t e;
    frac_xcp_hook_result v;
    if (n == 0u) {
        return 0u;
    }
    e = map_find(x, addr, n, FRAC_XCP_ACCESS_WRITE, &region, &offset);
    if (e == 0u && x->cfg->regions[region].reference != NULL && x->xcp_page == FRAC_XCP_PAGE_REFERENCE) {
        e = FRAC_XCP_ERR_WRITE_PROTECTED; /* the reference page is flash */
    }
    if (e == 0u && x->port.validate_and_commit == NULL) {
        e = FRAC_XCP_ERR_WRITE_PROTECTED;
    }
    if (e != 0u) {
        bump(&x->counters.writes_rejected);
        return e;
    }
    v = x->port.validate_and_commit(x->port.ctx, region, offset, data, n);
    if (v != FRAC_XCP_HOOK_OK) {
        bump(&x->counters.writes_rejected);
        return hook_error(v);
    }
    bump(&x->counters.writes_committed);
    return 0u;
}

/* ---- session ----------------------------------------------------------------------------- */

static frac_xcp_daq_list *daq_list(const frac_xcp *x, uint32_t i)
{
    return &x->cfg->daq_cells[i].list;
}

/* ODT number k (absolute) lives right after the lists. */
static frac_xcp_odt *daq_odt(const frac_xcp *x, uint32_t k)
{
    return &x->cfg->daq_cells[(uint32_t)x->daq_lists + k].odt;
}

static void update_daq_running(frac_xcp *x)
{
    uint32_t i;
    x->session = (uint8_t)(x->session & ~SESSION_DAQ_RUNNING);
    for (i = 0u; i < x->daq_lists; ++i) {
        if ((daq_list(x, i)->state & LIST_RUNNING) != 0u) {
            x->session = (uint8_t)(x->session | SESSION_DAQ_RUNNING);
            return;
        }
    }
}

static void stop_all_daq(frac_xcp *x)
{
    uint32_t i;
    for (i = 0u; i < x->daq_lists; ++i) {
        frac_xcp_daq_list *l = daq_list(x, i);
        l->state = (uint8_t)(l->state & ~(LIST_RUNNING | LIST_SELECTED));
    }
    x->session = (uint8_t)(x->session & ~SESSION_DAQ_RUNNING);
}

static void forget_seed(frac_xcp *x)
{
    x->seed_state = SEED_NONE;
    x->seed_length = 0u;
    x->seed_sent = 0u;
    x->key_length = 0u;
    x->key_received = 0u;
    memset(x->seed, 0, sizeof x->seed);
    memset(x->key, 0, sizeof x->key);
}

static void disconnect(frac_xcp *x)
{
    x->connected = false;
    stop_all_daq(x);
    forget_seed(x);
    x->locked = x->cfg->protect;
    x->ptr_valid = 0u;
    mta_set_map(x, 0u);
}

/* ---- command handlers ---------------------------------------------------------------------
 * Each gets a packet already checked for: connected (or CONNECT), minimum length, protection.
 * Returns the response length written to res.
 */

typedef uint32_t (*handler_fn)(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us);

static uint32_t cmd_connect(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    (void)len;
    (void)now_us;
    if (req[1] > 1u) { /* 0 normal, 1 user defined: both open the same session */
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    if (!x->connected) {
        x->connected = true;
        x->locked = x->cfg->protect;
        forget_seed(x);
        mta_set_map(x, 0u);
    }
    res[0] = FRAC_XCP_PID_RES;
    res[1] = FRAC_XCP_RES_ALL;
    res[2] = COMM_MODE_BASIC;
    res[3] = x->cfg->max_cto;
    put16(&res[4], x->cfg->max_dto);
    res[6] = XCP_PROTOCOL_VERSION;
    res[7] = XCP_TRANSPORT_VERSION;
    return 8u;
}

static uint32_t cmd_disconnect(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    (void)req;
    (void)len;
    (void)now_us;
    disconnect(x);
    return ok(res);
}

static uint32_t cmd_get_status(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    (void)req;
    (void)len;
    (void)now_us;
    res[0] = FRAC_XCP_PID_RES;
    res[1] = x->session;
    res[2] = x->locked;
    res[3] = 0u;
    put16(&res[4], x->session_id);
    return 6u;
}

static uint32_t cmd_synch(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    (void)x;
    (void)req;
    (void)len;
    (void)now_us;
    return err(res, FRAC_XCP_ERR_CMD_SYNCH);
}

static uint32_t cmd_get_comm_mode_info(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res,
                                       uint32_t now_us)
{
    (void)x;
    (void)req;
    (void)len;
    (void)now_us;
    res[0] = FRAC_XCP_PID_RES;
    res[1] = 0u;
    res[2] = 0u; /* COMM_MODE_OPTIONAL: no master block mode, no interleaved mode */
    res[3] = 0u;
    res[4] = 0u; /* MAX_BS */
    res[5] = 0u; /* MIN_ST */
    res[6] = 0u; /* QUEUE_SIZE */
    res[7] = XCP_DRIVER_VERSION;
    return 8u;
}

static uint32_t cmd_get_id(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    uint32_t i;
    uint32_t length = 0u;
    (void)len;
    (void)now_us;
    for (i = 0u; i < x->cfg->id_count; ++i) {
        const frac_xcp_id *id = &x->cfg->ids[i];
        if (id->type == req[1] && id->text != NULL) {
            length = id->length;
            mta_set_text(x, id->text, length);
            break;
        }
    }
    res[0] = FRAC_XCP_PID_RES;
    res[1] = 0u; /* mode 0: the identification is read by UPLOAD from the MTA */
    res[2] = 0u;
    res[3] = 0u;
    put32(&res[4], length);
    return 8u;
}

static uint32_t cmd_set_request(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint8_t mode = req[1];
    (void)len;
    (void)now_us;
    if ((mode & (uint8_t)~SESSION_STORE_CAL_REQ) != 0u) { /* STORE_DAQ, CLEAR_DAQ: no resume mode */
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    if ((mode & SESSION_STORE_CAL_REQ) != 0u) {
        frac_xcp_hook_result v;
        if (x->port.store_cal == NULL) {
            return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
        }
        v = x->port.store_cal(x->port.ctx);
        if (v != FRAC_XCP_HOOK_OK) {
            return err(res, hook_error(v));
        }
        x->session = (uint8_t)(x->session | SESSION_STORE_CAL_REQ);
    }
    x->session_id = get16(&req[2]);
    return ok(res);
}

static uint32_t send_seed_part(frac_xcp *x, uint8_t *res)
{
    const uint32_t remaining = (uint32_t)x->seed_length - x->seed_sent;
    const uint32_t part = min_u32(remaining, (uint32_t)x->cfg->max_cto - 2u);
    res[0] = FRAC_XCP_PID_RES;
    res[1] = (uint8_t)remaining;
    memcpy(&res[2], &x->seed[x->seed_sent], part);
    x->seed_sent = (uint8_t)(x->seed_sent + part);
    if (x->seed_sent == x->seed_length) {
        x->seed_state = SEED_SENT;
    }
    return 2u + part;
}

static uint32_t cmd_get_seed(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint8_t mode = req[1];
    (void)now_us;
    if (mode == 1u) { /* remaining part of the seed */
        if (x->seed_state != SEED_SENDING) {
            return err(res, FRAC_XCP_ERR_SEQUENCE);
        }
        return send_seed_part(x, res);
    }
    if (mode != 0u || len < 3u) {
        return err(res, (mode != 0u) ? FRAC_XCP_ERR_OUT_OF_RANGE : FRAC_XCP_ERR_CMD_SYNTAX);
    }
    {
        const uint8_t resource = req[2];
        uint32_t n;
        if (resource != FRAC_XCP_RES_CALPAG && resource != FRAC_XCP_RES_DAQ) {
            return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
        }
        forget_seed(x);
        if ((x->locked & resource) == 0u) { /* not protected: seed length 0 */
            res[0] = FRAC_XCP_PID_RES;
            res[1] = 0u;
            return 2u;
        }
        n = (x->port.get_seed != NULL) ? x->port.get_seed(x->port.ctx, resource, x->seed, FRAC_XCP_SEED_MAX) : 0u;
        if (n == 0u || n > FRAC_XCP_SEED_MAX) {
            forget_seed(x);
            return err(res, FRAC_XCP_ERR_RESOURCE_TEMPORARY_NOT_ACCESSIBLE);
        }
        x->seed_resource = resource;
        x->seed_length = (uint8_t)n;
        x->seed_state = SEED_SENDING;
        return send_seed_part(x, res);
    }
}

/* Constant-time comparison of two n-byte keys. */
static bool keys_equal(const uint8_t *a, const uint8_t *b, uint32_t n)
{
    uint32_t i;
    uint8_t diff = 0u;
    for (i = 0u; i < n; ++i) {
        diff = (uint8_t)(diff | (a[i] ^ b[i]));
    }
    return diff == 0u;
}

static uint32_t cmd_unlock(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint32_t n = req[1]; /* key bytes remaining, this packet's included */
    uint32_t part;
    (void)now_us;
    if (x->seed_state != SEED_SENT) {
        return err(res, FRAC_XCP_ERR_SEQUENCE);
    }
    if (x->key_received == 0u) {
        if (n == 0u || n > FRAC_XCP_KEY_MAX) {
            forget_seed(x);
            return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
        }
        x->key_length = (uint8_t)n;
    } else if (n != (uint32_t)x->key_length - x->key_received) {
        forget_seed(x);
        return err(res, FRAC_XCP_ERR_SEQUENCE);
    }
    part = min_u32(n, (uint32_t)x->cfg->max_cto - 2u);
    if (len < 2u + part) {
        forget_seed(x);
        return err(res, FRAC_XCP_ERR_CMD_SYNTAX);
    }
    memcpy(&x->key[x->key_received], &req[2], part);
    x->key_received = (uint8_t)(x->key_received + part);
    if (x->key_received == x->key_length) {
        uint8_t expected[FRAC_XCP_KEY_MAX];
        uint32_t m = 0u;
        bool good;
        memset(expected, 0, sizeof expected);
        if (x->port.compute_key != NULL) {
            m = x->port.compute_key(x->port.ctx, x->seed_resource, x->seed, x->seed_length, expected,
                                    FRAC_XCP_KEY_MAX);
        }
        good = (m != 0u && m == x->key_length) && keys_equal(expected, x->key, m);
        memset(expected, 0, sizeof expected);
        if (!good) {
            bump(&x->counters.key_failures);
            disconnect(x); /* ASAM: a wrong key ends the session */
            return err(res, FRAC_XCP_ERR_ACCESS_LOCKED);
        }
        x->locked = (uint8_t)(x->locked & ~x->seed_resource);
        forget_seed(x);
    }
    res[0] = FRAC_XCP_PID_RES;
    res[1] = x->locked;
    return 2u;
}

static uint32_t cmd_set_mta(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint32_t addr = get32(&req[4]);
    uint32_t region = 0u;
    uint32_t offset = 0u;
    uint8_t e;
    (void)len;
    (void)now_us;
    if (req[3] != 0u) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    e = map_find(x, addr, 1u, 0u, &region, &offset);
    if (e != 0u) {
        return err(res, e);
    }
    mta_set_map(x, addr);
    return ok(res);
}

/* n bytes from the MTA into res[1..], MTA post-incremented. */
static uint32_t upload_from_mta(frac_xcp *x, uint32_t n, uint8_t *res)
{
    const uint8_t *p = NULL;
    uint8_t e;
    if (n > (uint32_t)x->cfg->max_cto - 1u) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE); /* no slave block mode */
    }
    if (n > 0u) {
        e = mta_read(x, n, &p);
        if (e != 0u) {
            return err(res, e);
        }
        memcpy(&res[1], p, n);
        x->mta += n;
    }
    res[0] = FRAC_XCP_PID_RES;
    return 1u + n;
}

static uint32_t cmd_upload(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    (void)len;
    (void)now_us;
    return upload_from_mta(x, req[1], res);
}

static uint32_t cmd_short_upload(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint8_t kind = x->mta_kind;
    const uint32_t mta = x->mta;
    const uint8_t *text = x->mta_text;
    const uint32_t text_length = x->mta_text_length;
    uint32_t n;
    (void)len;
    (void)now_us;
    if (req[3] != 0u) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    mta_set_map(x, get32(&req[4]));
    n = upload_from_mta(x, req[1], res);
    if (res[0] != FRAC_XCP_PID_RES) { /* a failed SHORT_UPLOAD leaves the MTA as it was */
        x->mta_kind = kind;
        x->mta = mta;
        x->mta_text = text;
        x->mta_text_length = text_length;
    }
    return n;
}

static uint32_t cmd_build_checksum(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint32_t size = get32(&req[4]);
    const uint8_t *p = NULL;
    uint8_t e;
    (void)len;
    (void)now_us;
    if (size == 0u || size > x->cfg->checksum_max) {
        res[0] = FRAC_XCP_PID_ERR;
        res[1] = FRAC_XCP_ERR_OUT_OF_RANGE;
        res[2] = 0u;
        res[3] = 0u;
        put32(&res[4], x->cfg->checksum_max); /* ASAM: the largest block size allowed */
        return 8u;
    }
    e = mta_read(x, size, &p);
    if (e != 0u) {
        return err(res, e);
    }
    x->mta += size;
    res[0] = FRAC_XCP_PID_RES;
    res[1] = FRAC_XCP_CHECKSUM_CRC_16_CITT;
    res[2] = 0u;
    res[3] = 0u;
    put32(&res[4], frac_xcp_crc16_ccitt(0xFFFFu, p, size));
    return 8u;
}

static uint32_t cmd_download(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint32_t n = req[1];
    uint8_t e;
    (void)now_us;
    if (n > (uint32_t)x->cfg->max_cto - 2u) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE); /* no master block mode */
    }
    if (len < 2u + n) {
        return err(res, FRAC_XCP_ERR_CMD_SYNTAX);
    }
    if (x->mta_kind != MTA_MAP) {
        bump(&x->counters.writes_rejected);
        return err(res, FRAC_XCP_ERR_WRITE_PROTECTED);
    }
    e = write_bytes(x, x->mta, &req[2], n);
    if (e != 0u) {
        return err(res, e);
    }
    x->mta += n;
    return ok(res);
}

static uint32_t cmd_short_download(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint32_t n = req[1];
    const uint32_t addr = get32(&req[4]);
    uint8_t e;
    (void)now_us;
    if (n > (uint32_t)x->cfg->max_cto - 8u || req[3] != 0u) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    if (len < 8u + n) {
        return err(res, FRAC_XCP_ERR_CMD_SYNTAX);
    }
    e = write_bytes(x, addr, &req[8], n);
    if (e != 0u) {
        return err(res, e);
    }
    mta_set_map(x, addr + n);
    return ok(res);
}

#define PAGE_MODE_ECU 0x01u
#define PAGE_MODE_XCP 0x02u
#define PAGE_MODE_ALL 0x80u

static uint32_t cmd_set_cal_page(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint8_t mode = req[1];
    const uint8_t segment = req[2];
    const uint8_t page = req[3];
    (void)len;
    (void)now_us;
    if ((mode & (PAGE_MODE_ECU | PAGE_MODE_XCP)) == 0u ||
        (mode & (uint8_t)~(PAGE_MODE_ECU | PAGE_MODE_XCP | PAGE_MODE_ALL)) != 0u) {
        return err(res, FRAC_XCP_ERR_MODE_NOT_VALID);
    }
    if (segment != 0u && (mode & PAGE_MODE_ALL) == 0u) {
        return err(res, FRAC_XCP_ERR_SEGMENT_NOT_VALID);
    }
    if (page > FRAC_XCP_PAGE_REFERENCE) {
        return err(res, FRAC_XCP_ERR_PAGE_NOT_VALID);
    }
    if ((mode & PAGE_MODE_ECU) != 0u && page != x->ecu_page) {
        frac_xcp_hook_result v;
        if (x->port.set_ecu_page == NULL) {
            return err(res, FRAC_XCP_ERR_PAGE_NOT_VALID);
        }
        v = x->port.set_ecu_page(x->port.ctx, page);
        if (v != FRAC_XCP_HOOK_OK) {
            return err(res, (v == FRAC_XCP_HOOK_REJECTED) ? FRAC_XCP_ERR_PAGE_NOT_VALID : hook_error(v));
        }
        x->ecu_page = page;
    }
    if ((mode & PAGE_MODE_XCP) != 0u) {
        x->xcp_page = page;
    }
    return ok(res);
}

static uint32_t cmd_get_cal_page(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint8_t mode = req[1];
    (void)len;
    (void)now_us;
    if (req[2] != 0u) {
        return err(res, FRAC_XCP_ERR_SEGMENT_NOT_VALID);
    }
    if (mode != PAGE_MODE_ECU && mode != PAGE_MODE_XCP) {
        return err(res, FRAC_XCP_ERR_MODE_NOT_VALID);
    }
    res[0] = FRAC_XCP_PID_RES;
    res[1] = 0u;
    res[2] = 0u;
    res[3] = (mode == PAGE_MODE_ECU) ? x->ecu_page : x->xcp_page;
    return 4u;
}

static uint32_t cmd_get_pag_processor_info(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res,
                                           uint32_t now_us)
{
    (void)x;
    (void)req;
    (void)len;
    (void)now_us;
    res[0] = FRAC_XCP_PID_RES;
    res[1] = 1u; /* MAX_SEGMENT */
    res[2] = 0u; /* PAG_PROPERTIES: no freeze mode */
    return 3u;
}

static uint32_t cmd_copy_cal_page(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    frac_xcp_hook_result v;
    (void)len;
    (void)now_us;
    if (req[1] != 0u || req[3] != 0u) {
        return err(res, FRAC_XCP_ERR_SEGMENT_NOT_VALID);
    }
    if (req[2] > FRAC_XCP_PAGE_REFERENCE || req[4] > FRAC_XCP_PAGE_REFERENCE) {
        return err(res, FRAC_XCP_ERR_PAGE_NOT_VALID);
    }
    if (req[4] == FRAC_XCP_PAGE_REFERENCE) {
        return err(res, FRAC_XCP_ERR_WRITE_PROTECTED);
    }
    if (x->port.copy_cal_page == NULL) {
        return err(res, FRAC_XCP_ERR_CMD_UNKNOWN);
    }
    v = x->port.copy_cal_page(x->port.ctx, req[2], req[4]);
    if (v != FRAC_XCP_HOOK_OK) {
        return err(res, hook_error(v));
    }
    return ok(res);
}

/* ---- DAQ configuration ------------------------------------------------------------------- */

static uint32_t cmd_free_daq(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    (void)req;
    (void)len;
    (void)now_us;
    stop_all_daq(x);
    x->daq_lists = 0u;
    x->odts = 0u;
    x->cells_used = 0u;
    x->ptr_valid = 0u;
    x->daq_alloc = ALLOC_FREE;
    return ok(res);
}

static uint32_t cmd_alloc_daq(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint32_t count = get16(&req[2]);
    uint32_t i;
    (void)len;
    (void)now_us;
    if (x->daq_alloc != ALLOC_FREE) {
        return err(res, FRAC_XCP_ERR_SEQUENCE);
    }
    if (count > x->cfg->daq_cell_count) {
        return err(res, FRAC_XCP_ERR_MEMORY_OVERFLOW);
    }
    for (i = 0u; i < count; ++i) {
        frac_xcp_daq_list *l = daq_list(x, i);
        memset(l, 0, sizeof *l);
        l->prescaler = 1u;
    }
    x->daq_lists = (uint16_t)count;
    x->cells_used = (uint16_t)count;
    x->daq_alloc = ALLOC_LISTS;
    return ok(res);
}

static uint32_t cmd_alloc_odt(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint32_t list = get16(&req[2]);
    const uint32_t count = req[4];
    frac_xcp_daq_list *l;
    uint32_t k;
    (void)len;
    (void)now_us;
    if (x->daq_alloc != ALLOC_LISTS && x->daq_alloc != ALLOC_ODTS) {
        return err(res, FRAC_XCP_ERR_SEQUENCE);
    }
    if (list >= x->daq_lists) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    l = daq_list(x, list);
    if ((l->state & LIST_HAS_ODTS) != 0u) {
        return err(res, FRAC_XCP_ERR_SEQUENCE);
    }
    if ((uint32_t)x->odts + count > FRAC_XCP_ODT_MAX ||
        count > (uint32_t)x->cfg->daq_cell_count - x->cells_used) {
        return err(res, FRAC_XCP_ERR_MEMORY_OVERFLOW);
    }
    l->first_odt = (uint8_t)x->odts;
    l->odt_count = (uint8_t)count;
    l->state = (uint8_t)(l->state | LIST_HAS_ODTS);
    for (k = 0u; k < count; ++k) {
        memset(daq_odt(x, (uint32_t)x->odts + k), 0, sizeof(frac_xcp_odt));
    }
    x->odts = (uint16_t)(x->odts + count);
    x->cells_used = (uint16_t)(x->cells_used + count);
    x->daq_alloc = ALLOC_ODTS;
    return ok(res);
}

static uint32_t cmd_alloc_odt_entry(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint32_t list = get16(&req[2]);
    const uint32_t odt = req[4];
    const uint32_t count = req[5];
    frac_xcp_odt *o;
    uint32_t i;
    (void)len;
    (void)now_us;
    if (x->daq_alloc != ALLOC_ODTS && x->daq_alloc != ALLOC_ENTRIES) {
        return err(res, FRAC_XCP_ERR_SEQUENCE);
    }
    if (list >= x->daq_lists || odt >= daq_list(x, list)->odt_count) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    o = daq_odt(x, (uint32_t)daq_list(x, list)->first_odt + odt);
    if (o->entries_allocated != 0u) {
        return err(res, FRAC_XCP_ERR_SEQUENCE);
    }
    if (count > (uint32_t)x->cfg->daq_cell_count - x->cells_used) {
        return err(res, FRAC_XCP_ERR_MEMORY_OVERFLOW);
    }
    o->first_entry = x->cells_used;
    o->entry_count = (uint8_t)count;
    o->entries_allocated = 1u;
    o->bytes = 0u;
    for (i = 0u; i < count; ++i) {
        memset(&x->cfg->daq_cells[(uint32_t)x->cells_used + i].entry, 0, sizeof(frac_xcp_odt_entry));
    }
    x->cells_used = (uint16_t)(x->cells_used + count);
    x->daq_alloc = ALLOC_ENTRIES;
    return ok(res);
}

static uint32_t cmd_set_daq_ptr(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint32_t list = get16(&req[2]);
    const uint32_t odt = req[4];
    const uint32_t entry = req[5];
    const frac_xcp_odt *o;
    (void)len;
    (void)now_us;
    x->ptr_valid = 0u;
    if (list >= x->daq_lists || odt >= daq_list(x, list)->odt_count) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    o = daq_odt(x, (uint32_t)daq_list(x, list)->first_odt + odt);
    if (entry >= o->entry_count) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    if ((daq_list(x, list)->state & LIST_RUNNING) != 0u) {
        return err(res, FRAC_XCP_ERR_DAQ_ACTIVE);
    }
    x->ptr_list = (uint16_t)list;
    x->ptr_odt = (uint8_t)odt;
    x->ptr_entry = (uint8_t)entry;
    x->ptr_valid = 1u;
    return ok(res);
}

static uint32_t cmd_write_daq(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint32_t size = req[2];
    const uint32_t addr = get32(&req[4]);
    const frac_xcp_daq_list *l;
    frac_xcp_odt *o;
    frac_xcp_odt_entry *e;
    uint32_t region = 0u;
    uint32_t offset = 0u;
    uint32_t total;
    uint8_t code;
    (void)len;
    (void)now_us;
    if (x->ptr_valid == 0u) {
        return err(res, FRAC_XCP_ERR_SEQUENCE);
    }
    l = daq_list(x, x->ptr_list);
    o = daq_odt(x, (uint32_t)l->first_odt + x->ptr_odt);
    if ((l->state & LIST_RUNNING) != 0u) {
        return err(res, FRAC_XCP_ERR_DAQ_ACTIVE);
    }
    if (x->ptr_entry >= o->entry_count) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE); /* past the ODT's last entry */
    }
    if (req[1] != 0xFFu || size == 0u || size > (uint32_t)x->cfg->max_dto - 1u || req[3] != 0u) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE); /* bit entries, empty or oversized entries, extension */
    }
    code = map_find(x, addr, size, FRAC_XCP_ACCESS_DAQ, &region, &offset);
    if (code != 0u) {
        return err(res, code);
    }
    e = &x->cfg->daq_cells[(uint32_t)o->first_entry + x->ptr_entry].entry;
    total = (uint32_t)o->bytes - e->size + size;
    if (total > (uint32_t)x->cfg->max_dto - 1u) {
        return err(res, FRAC_XCP_ERR_DAQ_CONFIG); /* the ODT would not fit one DTO */
    }
    e->offset = offset;
    e->region = (uint8_t)region;
    e->size = (uint8_t)size;
    o->bytes = (uint8_t)total;
    x->ptr_entry = (uint8_t)(x->ptr_entry + 1u);
    return ok(res);
}

static uint32_t cmd_clear_daq_list(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    const uint32_t list = get16(&req[2]);
    const frac_xcp_daq_list *l;
    uint32_t k;
    uint32_t i;
    (void)len;
    (void)now_us;
    if (list >= x->daq_lists) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    l = daq_list(x, list);
    if ((l->state & LIST_RUNNING) != 0u) {
        return err(res, FRAC_XCP_ERR_DAQ_ACTIVE);
    }
    for (k = 0u; k < l->odt_count; ++k) {
        frac_xcp_odt *o = daq_odt(x, (uint32_t)l->first_odt + k);
        for (i = 0u; i < o->entry_count; ++i) {
            x->cfg->daq_cells[(uint32_t)o->first_entry + i].entry.size = 0u;
        }
        o->bytes = 0u;
    }
    return ok(res);
}

static uint32_t cmd_set_daq_list_mode(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res,
                                      uint32_t now_us)
{
    const uint8_t mode = req[1];
    const uint32_t list = get16(&req[2]);
    const uint32_t event = get16(&req[4]);
    frac_xcp_daq_list *l;
    (void)len;
    (void)now_us;
    if (list >= x->daq_lists) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    l = daq_list(x, list);
    if ((l->state & LIST_RUNNING) != 0u) {
        return err(res, FRAC_XCP_ERR_DAQ_ACTIVE);
    }
    if ((mode & (uint8_t)~FRAC_XCP_DAQ_MODE_TIMESTAMP) != 0u) {
        return err(res, FRAC_XCP_ERR_MODE_NOT_VALID); /* alternating, STIM, PID_OFF */
    }
    if (event >= FRAC_XCP_EVENT_COUNT || req[6] == 0u) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    l->mode = mode;
    l->event = (uint8_t)event;
    l->prescaler = req[6];
    l->priority = req[7];
    return ok(res);
}

static uint32_t cmd_get_daq_list_mode(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res,
                                      uint32_t now_us)
{
    const uint32_t list = get16(&req[2]);
    const frac_xcp_daq_list *l;
    (void)len;
    (void)now_us;
    if (list >= x->daq_lists) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    l = daq_list(x, list);
    res[0] = FRAC_XCP_PID_RES;
    res[1] = (uint8_t)(l->mode | (((l->state & LIST_SELECTED) != 0u) ? LIST_MODE_SELECTED : 0u) |
                       (((l->state & LIST_RUNNING) != 0u) ? LIST_MODE_RUNNING : 0u));
    res[2] = 0u;
    res[3] = 0u;
    put16(&res[4], l->event);
    res[6] = l->prescaler;
    res[7] = l->priority;
    return 8u;
}

/* A list may be selected or started: it has ODTs, every ODT has its entries allocated, and the
 * first ODT still fits one DTO with the timestamp. O(ODTs of the list). */
static bool list_ready(const frac_xcp *x, const frac_xcp_daq_list *l)
{
    uint32_t k;
    if (l->odt_count == 0u) {
        return false;
    }
    for (k = 0u; k < l->odt_count; ++k) {
        if (daq_odt(x, (uint32_t)l->first_odt + k)->entries_allocated == 0u) {
            return false;
        }
    }
    if ((l->mode & FRAC_XCP_DAQ_MODE_TIMESTAMP) != 0u &&
        (uint32_t)daq_odt(x, l->first_odt)->bytes + FRAC_XCP_TIMESTAMP_BYTES > (uint32_t)x->cfg->max_dto - 1u) {
        return false;
    }
    return true;
}

static void start_list(frac_xcp_daq_list *l)
{
    l->state = (uint8_t)((l->state | LIST_RUNNING) & ~LIST_SELECTED);
    l->counter = (uint8_t)(l->prescaler - 1u); /* the first event after the start samples */
}

static uint32_t cmd_start_stop_daq_list(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res,
                                        uint32_t now_us)
{
    const uint8_t mode = req[1];
    const uint32_t list = get16(&req[2]);
    frac_xcp_daq_list *l;
    (void)len;
    (void)now_us;
    if (list >= x->daq_lists) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    if (mode > 2u) {
        return err(res, FRAC_XCP_ERR_MODE_NOT_VALID);
    }
    l = daq_list(x, list);
    if (mode == 0u) {
        l->state = (uint8_t)(l->state & ~(LIST_RUNNING | LIST_SELECTED));
    } else if (!list_ready(x, l)) {
        return err(res, FRAC_XCP_ERR_DAQ_CONFIG);
    } else if (mode == 1u) {
        start_list(l);
    } else {
        l->state = (uint8_t)(l->state | LIST_SELECTED);
    }
    update_daq_running(x);
    res[0] = FRAC_XCP_PID_RES;
    res[1] = l->first_odt; /* FIRST_PID */
    return 2u;
}

static uint32_t cmd_start_stop_synch(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res,
                                     uint32_t now_us)
{
    const uint8_t mode = req[1];
    uint32_t i;
    (void)len;
    (void)now_us;
    if (mode > 2u) {
        return err(res, FRAC_XCP_ERR_MODE_NOT_VALID);
    }
    if (mode == 0u) {
        stop_all_daq(x);
        return ok(res);
    }
    for (i = 0u; i < x->daq_lists; ++i) {
        frac_xcp_daq_list *l = daq_list(x, i);
        if ((l->state & LIST_SELECTED) != 0u) {
            if (mode == 1u) {
                start_list(l);
            } else {
                l->state = (uint8_t)(l->state & ~(LIST_RUNNING | LIST_SELECTED));
            }
        }
    }
    update_daq_running(x);
    return ok(res);
}

static uint32_t cmd_get_daq_clock(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res, uint32_t now_us)
{
    (void)x;
    (void)req;
    (void)len;
    res[0] = FRAC_XCP_PID_RES;
    res[1] = 0u;
    res[2] = 0u;
    res[3] = 0u;
    put32(&res[4], now_us);
    return 8u;
}

static uint32_t cmd_get_daq_processor_info(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res,
                                           uint32_t now_us)
{
    (void)req;
    (void)len;
    (void)now_us;
    res[0] = FRAC_XCP_PID_RES;
    res[1] = DAQ_PROPERTIES;
    put16(&res[2], x->daq_lists); /* MAX_DAQ = MIN_DAQ + DAQ_COUNT (dynamic) */
    put16(&res[4], FRAC_XCP_EVENT_COUNT);
    res[6] = 0u; /* MIN_DAQ: no predefined lists */
    res[7] = DAQ_KEY_BYTE;
    return 8u;
}

static uint32_t cmd_get_daq_resolution_info(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res,
                                            uint32_t now_us)
{
    (void)req;
    (void)len;
    (void)now_us;
    res[0] = FRAC_XCP_PID_RES;
    res[1] = 1u;                                   /* GRANULARITY_ODT_ENTRY_SIZE_DAQ */
    res[2] = (uint8_t)(x->cfg->max_dto - 1u);      /* MAX_ODT_ENTRY_SIZE_DAQ */
    res[3] = 1u;                                   /* GRANULARITY_ODT_ENTRY_SIZE_STIM */
    res[4] = 0u;                                   /* MAX_ODT_ENTRY_SIZE_STIM: no STIM */
    res[5] = TIMESTAMP_MODE;
    put16(&res[6], 1u);                            /* TIMESTAMP_TICKS: 1 us per tick */
    return 8u;
}

static uint32_t cmd_get_daq_event_info(frac_xcp *x, const uint8_t *req, uint32_t len, uint8_t *res,
                                       uint32_t now_us)
{
    (void)len;
    (void)now_us;
    if (get16(&req[2]) >= FRAC_XCP_EVENT_COUNT) {
        return err(res, FRAC_XCP_ERR_OUT_OF_RANGE);
    }
    mta_set_text(x, x->cfg->event_name, x->cfg->event_name_length);
    res[0] = FRAC_XCP_PID_RES;
    res[1] = EVENT_PROPERTIES;
    res[2] = 0xFFu; /* MAX_DAQ_LIST: any number of lists on this event */
    res[3] = (uint8_t)x->mta_text_length;
    res[4] = x->cfg->event_cycle;
    res[5] = x->cfg->event_unit;
    res[6] = 0xFFu; /* EVENT_CHANNEL_PRIORITY: highest */
    return 7u;
}

/* ---- dispatch ----------------------------------------------------------------------------- */

typedef struct {
    handler_fn run;
    uint8_t min_len; /* bytes of the command's fixed layout, command code included */
    uint8_t protect; /* FRAC_XCP_RES_* that must be unlocked */
} command_row;

#define ROW(code) (0xFFu - (code))
#define CAL FRAC_XCP_RES_CALPAG
#define DAQ FRAC_XCP_RES_DAQ

/* Keyed by command code; a code without a row (or below the table) is ERR_CMD_UNKNOWN. */
static const command_row k_commands[] = {
    /*  command                                     handler                       len  protection */
    [ROW(FRAC_XCP_CMD_CONNECT)]                 = { cmd_connect,                  2u,  0u },
    [ROW(FRAC_XCP_CMD_DISCONNECT)]              = { cmd_disconnect,               1u,  0u },
    [ROW(FRAC_XCP_CMD_GET_STATUS)]              = { cmd_get_status,               1u,  0u },
    [ROW(FRAC_XCP_CMD_SYNCH)]                   = { cmd_synch,                    1u,  0u },
    [ROW(FRAC_XCP_CMD_GET_COMM_MODE_INFO)]      = { cmd_get_comm_mode_info,       1u,  0u },
    [ROW(FRAC_XCP_CMD_GET_ID)]                  = { cmd_get_id,                   2u,  0u },
    [ROW(FRAC_XCP_CMD_SET_REQUEST)]             = { cmd_set_request,              4u,  CAL },
    [ROW(FRAC_XCP_CMD_GET_SEED)]                = { cmd_get_seed,                 2u,  0u },
    [ROW(FRAC_XCP_CMD_UNLOCK)]                  = { cmd_unlock,                   2u,  0u },
    [ROW(FRAC_XCP_CMD_SET_MTA)]                 = { cmd_set_mta,                  8u,  0u },
    [ROW(FRAC_XCP_CMD_UPLOAD)]                  = { cmd_upload,                   2u,  0u },
    [ROW(FRAC_XCP_CMD_SHORT_UPLOAD)]            = { cmd_short_upload,             8u,  0u },
    [ROW(FRAC_XCP_CMD_BUILD_CHECKSUM)]          = { cmd_build_checksum,           8u,  0u },
    [ROW(FRAC_XCP_CMD_DOWNLOAD)]                = { cmd_download,                 2u,  CAL },
    [ROW(FRAC_XCP_CMD_SHORT_DOWNLOAD)]          = { cmd_short_download,           8u,  CAL },
    [ROW(FRAC_XCP_CMD_SET_CAL_PAGE)]            = { cmd_set_cal_page,             4u,  CAL },
    [ROW(FRAC_XCP_CMD_GET_CAL_PAGE)]            = { cmd_get_cal_page,             3u,  0u },
    [ROW(FRAC_XCP_CMD_GET_PAG_PROCESSOR_INFO)]  = { cmd_get_pag_processor_info,   1u,  0u },
    [ROW(FRAC_XCP_CMD_COPY_CAL_PAGE)]           = { cmd_copy_cal_page,            5u,  CAL },
    [ROW(FRAC_XCP_CMD_CLEAR_DAQ_LIST)]          = { cmd_clear_daq_list,           4u,  DAQ },
    [ROW(FRAC_XCP_CMD_SET_DAQ_PTR)]             = { cmd_set_daq_ptr,              6u,  DAQ },
    [ROW(FRAC_XCP_CMD_WRITE_DAQ)]               = { cmd_write_daq,                8u,  DAQ },
    [ROW(FRAC_XCP_CMD_SET_DAQ_LIST_MODE)]       = { cmd_set_daq_list_mode,        8u,  DAQ },
    [ROW(FRAC_XCP_CMD_GET_DAQ_LIST_MODE)]       = { cmd_get_daq_list_mode,        4u,  0u },
    [ROW(FRAC_XCP_CMD_START_STOP_DAQ_LIST)]     = { cmd_start_stop_daq_list,      4u,  DAQ },
    [ROW(FRAC_XCP_CMD_START_STOP_SYNCH)]        = { cmd_start_stop_synch,         2u,  DAQ },
    [ROW(FRAC_XCP_CMD_GET_DAQ_CLOCK)]           = { cmd_get_daq_clock,            1u,  0u },
    [ROW(FRAC_XCP_CMD_GET_DAQ_PROCESSOR_INFO)]  = { cmd_get_daq_processor_info,   1u,  0u },
    [ROW(FRAC_XCP_CMD_GET_DAQ_RESOLUTION_INFO)] = { cmd_get_daq_resolution_info,  1u,  0u },
    [ROW(FRAC_XCP_CMD_GET_DAQ_EVENT_INFO)]      = { cmd_get_daq_event_info,       4u,  0u },
    [ROW(FRAC_XCP_CMD_FREE_DAQ)]                = { cmd_free_daq,                 1u,  DAQ },
    [ROW(FRAC_XCP_CMD_ALLOC_DAQ)]               = { cmd_alloc_daq,                4u,  DAQ },
    [ROW(FRAC_XCP_CMD_ALLOC_ODT)]               = { cmd_alloc_odt,                5u,  DAQ },
    [ROW(FRAC_XCP_CMD_ALLOC_ODT_ENTRY)]         = { cmd_alloc_odt_entry,          6u,  DAQ },
};

#define N_COMMAND_ROWS (sizeof k_commands / sizeof k_commands[0])

#undef CAL
#undef DAQ

uint32_t frac_xcp_command(frac_xcp *x, const uint8_t *req, uint32_t req_len, uint8_t *res, uint32_t now_us)
{
    const command_row *row;
    uint32_t n;
    uint32_t index;
    if (x == NULL || x->cfg == NULL || res == NULL) {
        return 0u;
    }
    if (req == NULL || req_len == 0u) {
        bump(&x->counters.ignored);
        return 0u;
    }
    bump(&x->counters.packets);
    if (!x->connected && req[0] != FRAC_XCP_CMD_CONNECT) {
        bump(&x->counters.ignored); /* ASAM: a disconnected slave answers CONNECT only */
        return 0u;
    }
    index = 0xFFu - (uint32_t)req[0];
    row = (index < N_COMMAND_ROWS) ? &k_commands[index] : NULL;
    if (row == NULL || row->run == NULL) {
        bump(&x->counters.unknown_command);
        n = err(res, FRAC_XCP_ERR_CMD_UNKNOWN);
    } else if (req_len < row->min_len) {
        bump(&x->counters.syntax);
        n = err(res, FRAC_XCP_ERR_CMD_SYNTAX);
    } else if ((row->protect & x->locked) != 0u) {
        bump(&x->counters.locked);
        n = err(res, FRAC_XCP_ERR_ACCESS_LOCKED);
    } else {
        n = row->run(x, req, req_len, res, now_us);
    }
    bump((res[0] == FRAC_XCP_PID_RES) ? &x->counters.positive : &x->counters.negative);
    return n;
}

/* ---- DAQ sampling --------------------------------------------------------------------------- */

/* One ODT into x->dto and out through the port. Entry sizes were bounded by WRITE_DAQ and the
 * timestamp by list_ready; the bound is checked again so no configuration can overrun x->dto. */
static void send_odt(frac_xcp *x, const frac_xcp_odt *o, uint8_t pid, bool timestamp, uint32_t ts)
{
    const frac_xcp_config *cfg = x->cfg;
    uint32_t pos = 1u;
    uint32_t i;
    x->dto[0] = pid;
    if (timestamp) {
        put32(&x->dto[1], ts);
        pos += FRAC_XCP_TIMESTAMP_BYTES;
    }
    for (i = 0u; i < o->entry_count; ++i) {
        const frac_xcp_odt_entry *e = &cfg->daq_cells[(uint32_t)o->first_entry + i].entry;
        if (e->size > (uint32_t)cfg->max_dto - pos) {
            break;
        }
        memcpy(&x->dto[pos], cfg->regions[e->region].data + e->offset, e->size);
        pos += e->size;
    }
    if (x->port.send_dto(x->port.ctx, x->dto, pos) == 0) {
        bump(&x->counters.dto_sent);
    } else {
        bump(&x->counters.dto_dropped);
    }
}

uint32_t frac_xcp_daq_event(frac_xcp *x, uint16_t event, uint32_t timestamp)
{
    uint32_t i;
    uint32_t k;
    uint32_t sent = 0u;
    if (x == NULL || x->cfg == NULL || !x->connected || (x->session & SESSION_DAQ_RUNNING) == 0u) {
        return 0u;
    }
    bump(&x->counters.daq_events);
    for (i = 0u; i < x->daq_lists; ++i) {
        frac_xcp_daq_list *l = daq_list(x, i);
        if ((l->state & LIST_RUNNING) == 0u || l->event != event) {
            continue;
        }
        l->counter = (uint8_t)(l->counter + 1u);
        if (l->counter < l->prescaler) {
            continue;
        }
        l->counter = 0u;
        for (k = 0u; k < l->odt_count; ++k) {
            const uint32_t pid = (uint32_t)l->first_odt + k;
            send_odt(x, daq_odt(x, pid), (uint8_t)pid, k == 0u && (l->mode & FRAC_XCP_DAQ_MODE_TIMESTAMP) != 0u,
                     timestamp);
            ++sent;
        }
    }
    return sent;
}

/* ---- init and accessors -------------------------------------------------------------------- */

static bool config_valid(const frac_xcp_config *cfg, const frac_xcp_port *port)
{
    uint32_t i;
    uint32_t j;
    if (cfg->max_cto < FRAC_XCP_PACKET_MIN || cfg->max_cto > FRAC_XCP_PACKET_MAX ||
        cfg->max_dto < FRAC_XCP_PACKET_MIN || cfg->max_dto > FRAC_XCP_PACKET_MAX || cfg->checksum_max == 0u ||
        cfg->region_count > 255u || (cfg->region_count > 0u && cfg->regions == NULL) ||
        (cfg->id_count > 0u && cfg->ids == NULL) || (cfg->daq_cell_count > 0u && cfg->daq_cells == NULL) ||
        (cfg->daq_cell_count > 0u && port->send_dto == NULL)) {
        return false;
    }
    for (i = 0u; i < cfg->region_count; ++i) {
        const frac_xcp_region *a = &cfg->regions[i];
        if (a->length == 0u || a->data == NULL || a->length - 1u > UINT32_MAX - a->address) {
            return false;
        }
        for (j = 0u; j < i; ++j) {
            const frac_xcp_region *b = &cfg->regions[j];
            /* [a, a + la) and [b, b + lb) overlap iff each starts before the other ends */
            if ((a->address - b->address < b->length && a->address >= b->address) ||
                (b->address - a->address < a->length && b->address >= a->address)) {
                return false;
            }
        }
    }
    return true;
}

bool frac_xcp_init(frac_xcp *x, const frac_xcp_config *cfg, const frac_xcp_port *port)
{
    if (x == NULL) {
        return false;
    }
    memset(x, 0, sizeof *x);
    if (cfg == NULL || port == NULL || !config_valid(cfg, port)) {
        return false; /* x->cfg stays NULL: inert */
    }
    x->port = *port;
    x->cfg = cfg;
    x->locked = cfg->protect;
    x->xcp_page = FRAC_XCP_PAGE_WORKING;
    x->ecu_page = FRAC_XCP_PAGE_WORKING;
    x->daq_alloc = ALLOC_FREE;
    mta_set_map(x, 0u);
    return true;
}

void frac_xcp_store_cal_done(frac_xcp *x)
{
    if (x != NULL) {
        x->session = (uint8_t)(x->session & ~SESSION_STORE_CAL_REQ);
    }
}

bool frac_xcp_connected(const frac_xcp *x)
{
    return x != NULL && x->cfg != NULL && x->connected;
}

uint8_t frac_xcp_locked(const frac_xcp *x)
{
    return (x != NULL) ? x->locked : 0u;
}

uint8_t frac_xcp_ecu_page(const frac_xcp *x)
{
    return (x != NULL) ? x->ecu_page : FRAC_XCP_PAGE_WORKING;
}

const frac_xcp_counters *frac_xcp_get_counters(const frac_xcp *x)
{
    return &x->counters;
}
