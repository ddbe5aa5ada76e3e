/**
 * @file frac_sil_ecu.c
 * @brief The host shared-library port, ECU part: the ECU application
 *        (frac_app.h) behind plain C entry points, for the in-process ECU of
 *        the Python HIL harness (host/frac/sil/ecu.py, docs/hil.md).
 *
 * Built into libfrac_sil.so only (FRAC_SIL_SOURCES of
 * firmware/cmake/frac_sources.cmake; an ECU image never needs it). It is a
 * port in the sense of frac_port.h, the smallest one:
 *
 *  - received frames arrive as (id, flags, length, bytes) through
 *    frac_sil_ecu_on_frame(), with the caller's clock (the harness passes its
 *    VIRTUAL clock in lockstep runs, the wall clock in real-time runs);
 *  - the control step runs from frac_sil_ecu_tick(), the port's periodic timer
 *    (the harness calls it once per control period: on each TestClock frame in
 *    lockstep, on wall-clock deadlines in real-time runs);
 *  - the port's send function appends each frame the application transmits to
 *    a bounded queue inside the frac_sil_ecu struct; the harness drains it with
 *    frac_sil_ecu_tx_pop() after every call and puts the frames on its bus.
 *    A full queue refuses the frame (send returns non-zero): the application
 *    counts it in tx_failed and this port in tx_overflow. One control step sends
 *    at most 4 frames and a received frame none, so FRAC_SIL_ECU_TX_QUEUE = 16 is
 *    never reached when the queue is drained after each tick;
 *  - TesterCmd is authenticated with the public development key
 *    (firmware/keys/frac_secoc_dev_key.c), no freshness store (a bench).
 *
 * No callback into Python, no heap, no global mutable state: the caller owns
 * the memory (frac_sil_ecu_size() bytes, suitably aligned: the binding uses a
 * ctypes buffer of 64-bit words). Counters are exported BY NAME
 * (frac_sil_ecu_counter_name/value/is_rejection), so the binding needs no copy of
 * the frac_app_counters layout and prints the same names as frac-ecu; so are the
 * application's documented limits (frac_sil_ecu_constant_name/value) and the IDs
 * of its rx table (frac_sil_ecu_rx_id).
 *
 * Frame encoding of the flags argument: the FRAC_CAN_FLAG_* bits of frac_port.h
 * (FD 0x01, BRS 0x02, ESI 0x04, EXT 0x08, RTR 0x10, ERR 0x20).
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "frac_app.h"
#include "frac_calibration.h"
#include "frac_output.h"
#include "frac_port.h"
#include "frac_secoc.h"

/** Frames the port holds between two drains (see the file comment for why 16 suffices). */
#define FRAC_SIL_ECU_TX_QUEUE 16u
/** Version of this interface; the Python binding refuses any other. */
#define FRAC_SIL_ECU_ABI_VERSION 2u

/** The in-process ECU: the application, its transmit queue and the port's own counters. */
typedef struct {
    frac_app app;
    frac_can_frame tx[FRAC_SIL_ECU_TX_QUEUE]; /* ring buffer, oldest at tx_head */
    uint32_t tx_head;
    uint32_t tx_count;
    uint32_t tx_overflow; /* frames refused because the queue was full */
    bool ready;           /* frac_app_init succeeded */
} frac_sil_ecu;

/* ------------------------------------------------------------------------ */
/* Prototypes (exported; no header: the only client is the ctypes binding)   */
/* ------------------------------------------------------------------------ */

uint32_t frac_sil_ecu_abi_version(void);
size_t frac_sil_ecu_size(void);
uint32_t frac_sil_ecu_tx_capacity(void);
bool frac_sil_ecu_init(frac_sil_ecu *ecu, const frac_params *params, uint64_t restored_freshness);
void frac_sil_ecu_on_frame(frac_sil_ecu *ecu, uint32_t id, uint32_t flags, const uint8_t *data, uint32_t len,
                           uint32_t now_us);
void frac_sil_ecu_poll(frac_sil_ecu *ecu, uint32_t now_us);
bool frac_sil_ecu_tick(frac_sil_ecu *ecu, uint32_t now_us);
uint32_t frac_sil_ecu_tx_pending(const frac_sil_ecu *ecu);
int32_t frac_sil_ecu_tx_pop(frac_sil_ecu *ecu, uint32_t *id, uint32_t *flags, uint8_t *data);
uint32_t frac_sil_ecu_tx_overflow(const frac_sil_ecu *ecu);
uint32_t frac_sil_ecu_counter_count(void);
const char *frac_sil_ecu_counter_name(uint32_t index);
uint32_t frac_sil_ecu_counter_value(const frac_sil_ecu *ecu, uint32_t index);
uint32_t frac_sil_ecu_counter_is_rejection(uint32_t index);
uint32_t frac_sil_ecu_constant_count(void);
const char *frac_sil_ecu_constant_name(uint32_t index);
int64_t frac_sil_ecu_constant_value(uint32_t index);
uint32_t frac_sil_ecu_rx_id(uint32_t index);
uint32_t frac_sil_ecu_corner_state(const frac_sil_ecu *ecu, uint32_t corner);
uint32_t frac_sil_ecu_corner_reason(const frac_sil_ecu *ecu, uint32_t corner);
int32_t frac_sil_ecu_corner_force(const frac_sil_ecu *ecu, uint32_t corner);
uint32_t frac_sil_ecu_cycle_counter(const frac_sil_ecu *ecu);
uint32_t frac_sil_ecu_mode(const frac_sil_ecu *ecu);
frac_app *frac_sil_ecu_app(frac_sil_ecu *ecu);
uint64_t frac_sil_ecu_tester_freshness(const frac_sil_ecu *ecu);

/* ------------------------------------------------------------------------ */
/* The port: a bounded transmit queue                                        */
/* ------------------------------------------------------------------------ */

static int queue_send(void *ctx, const frac_can_frame *frame)
{
    frac_sil_ecu *ecu = (frac_sil_ecu *)ctx;
    uint32_t tail;
    if (ecu->tx_count >= FRAC_SIL_ECU_TX_QUEUE) {
        if (ecu->tx_overflow != UINT32_MAX) {
            ++ecu->tx_overflow;
        }
        return 1; /* refused: the application counts tx_failed */
    }
    tail = (ecu->tx_head + ecu->tx_count) % FRAC_SIL_ECU_TX_QUEUE;
    ecu->tx[tail] = *frame;
    ++ecu->tx_count;
    return 0;
}

/* ------------------------------------------------------------------------ */
/* Counters by name: one row per frac_app_counters field                     */
/* ------------------------------------------------------------------------ */

typedef struct {
    const char *name;
    size_t offset;
    uint32_t rejection;
} counter_entry;

#define COUNTER_ROW(field, rejection, meaning) { #field, offsetof(frac_app_counters, field), (rejection) },

static const counter_entry k_counters[] = { FRAC_APP_COUNTERS(COUNTER_ROW) };

#define COUNTER_COUNT ((uint32_t)(sizeof k_counters / sizeof k_counters[0]))

/* ------------------------------------------------------------------------ */
/* The application's documented limits by name (docs/ecu.md)                */
/* ------------------------------------------------------------------------ */

typedef struct {
    const char *name;
    int64_t value;
} constant_entry;

#define CONSTANT(name) { #name, (int64_t)(name) }

static const constant_entry k_constants[] = {
    CONSTANT(FRAC_APP_SENSOR_TIMEOUT_PERIODS),
    CONSTANT(FRAC_APP_SENSOR_MAX_DELTA),
    CONSTANT(FRAC_APP_BAD_UP),
    CONSTANT(FRAC_APP_BAD_DOWN),
    CONSTANT(FRAC_APP_BAD_LIMIT),
    CONSTANT(FRAC_APP_RECOVERY_FRAMES),
    CONSTANT(FRAC_APP_MIN_GAP_NUM),
    CONSTANT(FRAC_APP_MIN_GAP_DEN),
    CONSTANT(FRAC_APP_PLAUS_STEP_DEFLECTION),
    CONSTANT(FRAC_APP_PLAUS_STEP_RATE),
    CONSTANT(FRAC_APP_PLAUS_STEP_VELOCITY),
    CONSTANT(FRAC_APP_PLAUS_RATE_TOLERANCE),
    CONSTANT(FRAC_APP_STUCK_MOVE),
    CONSTANT(FRAC_APP_STUCK_STEPS),
    CONSTANT(FRAC_APP_TESTER_LOCKOUT_FAILURES),
    CONSTANT(FRAC_APP_TESTER_LOCKOUT_US),
    CONSTANT(FRAC_APP_TESTER_MAC_BITS),
    CONSTANT(FRAC_APP_TESTER_FV_BITS),
    CONSTANT(FRAC_APP_TESTER_WINDOW),
    CONSTANT(FRAC_APP_TESTER_RESERVE),
    CONSTANT(FRAC_APP_STATUS_EVERY),
    CONSTANT(FRAC_APP_RX_MESSAGES),
    CONSTANT(FRAC_OUTPUT_SLEW_N),
    CONSTANT(FRAC_OUTPUT_RAMP_N),
    CONSTANT(FRAC_OUTPUT_RAMP_STEPS),
    CONSTANT(FRAC_FORCE_RAW_MAX),
    CONSTANT(FRAC_CAN_TESTER_CMD_MIN_GAP_MS),
};

#define CONSTANT_COUNT ((uint32_t)(sizeof k_constants / sizeof k_constants[0]))

/* ------------------------------------------------------------------------ */
/* Entry points                                                              */
/* ------------------------------------------------------------------------ */

uint32_t frac_sil_ecu_abi_version(void)
{
    return FRAC_SIL_ECU_ABI_VERSION;
}

size_t frac_sil_ecu_size(void)
{
    return sizeof(frac_sil_ecu);
}

uint32_t frac_sil_ecu_tx_capacity(void)
{
    return FRAC_SIL_ECU_TX_QUEUE;
}

/**
 * frac_sil_ecu_init — power-on of the ECU: queue emptied, application initialised
 * with `params` (NULL: the generated default calibration, as frac-ecu), the
 * development key and `restored_freshness` as the TesterCmd freshness reservation
 * restored from NVM (0: a fresh key). `params` must outlive the ECU. Returns false,
 * and leaves the ECU inert (frames ignored, nothing sent), when the application
 * refuses (NULL ecu, params the law rejects).
 */
bool frac_sil_ecu_init(frac_sil_ecu *ecu, const frac_params *params, uint64_t restored_freshness)
{
    frac_port port;
    frac_app_security security;
    if (ecu == NULL) {
        return false;
    }
    memset(ecu, 0, sizeof *ecu);
    port.ctx = ecu;
    port.send = queue_send;
    memset(&security, 0, sizeof security);
    security.key_slot = &frac_secoc_dev_key;
    security.allow_development_key = true;
    security.restored_freshness = restored_freshness;
    ecu->ready = frac_app_init(&ecu->app, (params != NULL) ? params : &frac_default_params, &port, &security);
    return ecu->ready;
}

/**
 * frac_sil_ecu_on_frame — one received frame. `len` is the payload length; bytes
 * beyond FRAC_CAN_FRAME_MAX_LEN are not read and a length above 255 is passed on
 * as 255 (the application rejects any length but the DBC's before reading a byte).
 * `data` may be NULL only with len 0.
 */
void frac_sil_ecu_on_frame(frac_sil_ecu *ecu, uint32_t id, uint32_t flags, const uint8_t *data, uint32_t len,
                           uint32_t now_us)
{
    frac_can_frame f;
    uint32_t copy;
    if (ecu == NULL || !ecu->ready || (data == NULL && len != 0u)) {
        return;
    }
    memset(&f, 0, sizeof f);
    f.id = id;
    f.flags = (uint8_t)(flags & 0xFFu);
    f.len = (uint8_t)((len > 255u) ? 255u : len);
    copy = (len > FRAC_CAN_FRAME_MAX_LEN) ? FRAC_CAN_FRAME_MAX_LEN : len;
    if (copy != 0u) {
        memcpy(f.data, data, copy);
    }
    frac_app_on_frame(&ecu->app, &f, now_us);
}

void frac_sil_ecu_poll(frac_sil_ecu *ecu, uint32_t now_us)
{
    if (ecu != NULL && ecu->ready) {
        frac_app_poll(&ecu->app, now_us);
    }
}

bool frac_sil_ecu_tick(frac_sil_ecu *ecu, uint32_t now_us)
{
    return (ecu != NULL && ecu->ready) ? frac_app_tick(&ecu->app, now_us) : false;
}

uint32_t frac_sil_ecu_tx_pending(const frac_sil_ecu *ecu)
{
    return (ecu != NULL) ? ecu->tx_count : 0u;
}

/**
 * frac_sil_ecu_tx_pop — oldest queued frame: its id and FRAC_CAN_FLAG_* flags, and
 * its payload copied to data[0 .. FRAC_CAN_FRAME_MAX_LEN-1]. Returns the payload
 * length, or -1 when the queue is empty (nothing written).
 */
int32_t frac_sil_ecu_tx_pop(frac_sil_ecu *ecu, uint32_t *id, uint32_t *flags, uint8_t *data)
{
    const frac_can_frame *f;
    if (ecu == NULL || id == NULL || flags == NULL || data == NULL || ecu->tx_count == 0u) {
        return -1;
    }
    f = &ecu->tx[ecu->tx_head];
    *id = f->id;
    *flags = f->flags;
    memcpy(data, f->data, FRAC_CAN_FRAME_MAX_LEN);
    ecu->tx_head = (ecu->tx_head + 1u) % FRAC_SIL_ECU_TX_QUEUE;
    --ecu->tx_count;
    return (int32_t)f->len;
}

uint32_t frac_sil_ecu_tx_overflow(const frac_sil_ecu *ecu)
{
    return (ecu != NULL) ? ecu->tx_overflow : 0u;
}

uint32_t frac_sil_ecu_counter_count(void)
{
    return COUNTER_COUNT;
}

/** Name of counter `index` (a frac_app_counters field), NULL past the end. */
const char *frac_sil_ecu_counter_name(uint32_t index)
{
    return (index < COUNTER_COUNT) ? k_counters[index].name : NULL;
}

/** Value of counter `index`; 0 past the end. */
uint32_t frac_sil_ecu_counter_value(const frac_sil_ecu *ecu, uint32_t index)
{
    uint32_t value = 0u;
    if (ecu != NULL && index < COUNTER_COUNT) {
        const unsigned char *base = (const unsigned char *)frac_app_get_counters(&ecu->app);
        memcpy(&value, base + k_counters[index].offset, sizeof value);
    }
    return value;
}

/** 1 when counter `index` counts rejected frames (FRAC_APP_COUNTERS), 0 otherwise or past the end. */
uint32_t frac_sil_ecu_counter_is_rejection(uint32_t index)
{
    return (index < COUNTER_COUNT) ? k_counters[index].rejection : 0u;
}

uint32_t frac_sil_ecu_constant_count(void)
{
    return CONSTANT_COUNT;
}

/** Name of documented limit `index` (FRAC_APP_*, FRAC_OUTPUT_*), NULL past the end. */
const char *frac_sil_ecu_constant_name(uint32_t index)
{
    return (index < CONSTANT_COUNT) ? k_constants[index].name : NULL;
}

int64_t frac_sil_ecu_constant_value(uint32_t index)
{
    return (index < CONSTANT_COUNT) ? k_constants[index].value : 0;
}

/** CAN ID of rx-table row `index` (frac_app_rx_id): what a port's acceptance filter passes. */
uint32_t frac_sil_ecu_rx_id(uint32_t index)
{
    return frac_app_rx_id(index);
}

/** frac_app_corner_state of corner 0..3 (0 INIT, 1 OK, 2 FAULT). */
uint32_t frac_sil_ecu_corner_state(const frac_sil_ecu *ecu, uint32_t corner)
{
    return (ecu != NULL) ? (uint32_t)frac_app_corner_status(&ecu->app, corner) : (uint32_t)FRAC_APP_CORNER_FAULT;
}

/** frac_app_fault_reason of corner 0..3 (the last fault's; DegradeXX value table). */
uint32_t frac_sil_ecu_corner_reason(const frac_sil_ecu *ecu, uint32_t corner)
{
    return (ecu != NULL) ? (uint32_t)frac_app_corner_reason(&ecu->app, corner) : 0u;
}

/** The force last commanded for corner 0..3, N. */
int32_t frac_sil_ecu_corner_force(const frac_sil_ecu *ecu, uint32_t corner)
{
    return (ecu != NULL) ? (int32_t)frac_app_corner_force(&ecu->app, corner) : 0;
}

/** Freshness of the last accepted TesterCmd. */
uint64_t frac_sil_ecu_tester_freshness(const frac_sil_ecu *ecu)
{
    return (ecu != NULL) ? frac_app_tester_freshness(&ecu->app) : 0u;
}

uint32_t frac_sil_ecu_cycle_counter(const frac_sil_ecu *ecu)
{
    return (ecu != NULL) ? frac_app_cycle_counter(&ecu->app) : 0u;
}

/** Applied control mode (0 PASSIVE, 1 FRAC_CONSTANT_GAINS, 2 FRAC_FUZZY). */
uint32_t frac_sil_ecu_mode(const frac_sil_ecu *ecu)
{
    return (ecu != NULL) ? (uint32_t)frac_app_mode(&ecu->app) : 0u;
}

/** The application inside the in-process ECU, for the XCP port (frac_sil_xcp.c); NULL if not initialised. */
frac_app *frac_sil_ecu_app(frac_sil_ecu *ecu)
{
    return (ecu != NULL && ecu->ready) ? &ecu->app : NULL;
}
