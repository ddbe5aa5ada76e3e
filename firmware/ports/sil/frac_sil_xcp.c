/**
 * @file frac_sil_xcp.c
 * @brief The host shared-library port, XCP part: the ECU's XCP binding (frac_ecu_xcp.h) next to an
 *        in-process ECU of frac_sil_ecu.c, for host/frac/sil/xcp.py (docs/xcp.md section 11).
 *
 * Kept apart from frac_sil_ecu.c so the in-process ECU's ABI does not change: a frac_sil_xcp is
 * created for an existing frac_sil_ecu (frac_sil_ecu_app gives its application) and then takes
 * the ECU's frames (frac_sil_xcp_on_frame = the port's receive path: XCP request ID to the
 * binding, everything else to frac_sil_ecu_on_frame, then a DAQ event per control step seen).
 * XCP frames (responses and DTOs) go to this port's own bounded queue, drained by the binding
 * after the ECU's queue. No callback into Python, no heap, no global mutable state.
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "frac_calibration.h"
#include "frac_ecu_xcp.h"

/** XCP frames between two drains: one response, or the DTOs of two steps (<= 2 x 9 ODTs of 64 cells). */
#define FRAC_SIL_XCP_TX_QUEUE 32u
#define FRAC_SIL_XCP_ABI_VERSION 2u

typedef struct {
    frac_ecu_xcp ex;
    void *ecu; /* the frac_sil_ecu (opaque here) */
    uint32_t last_cycle;
    frac_can_frame tx[FRAC_SIL_XCP_TX_QUEUE];
    uint32_t tx_head;
    uint32_t tx_count;
    uint32_t tx_overflow;
    bool ready;
} frac_sil_xcp;

/* the in-process ECU's entry points (frac_sil_ecu.c) */
frac_app *frac_sil_ecu_app(void *ecu);
void frac_sil_ecu_on_frame(void *ecu, uint32_t id, uint32_t flags, const uint8_t *data, uint32_t len,
                           uint32_t now_us);
bool frac_sil_ecu_tick(void *ecu, uint32_t now_us);

uint32_t frac_sil_xcp_abi_version(void);
size_t frac_sil_xcp_size(void);
bool frac_sil_xcp_init(frac_sil_xcp *s, void *ecu, const frac_params *reference, const uint8_t *key,
                       const uint8_t *nonce);
void frac_sil_xcp_on_frame(frac_sil_xcp *s, uint32_t id, uint32_t flags, const uint8_t *data, uint32_t len,
                           uint32_t now_us);
bool frac_sil_xcp_tick(frac_sil_xcp *s, uint32_t now_us);
int32_t frac_sil_xcp_tx_pop(frac_sil_xcp *s, uint32_t *id, uint32_t *flags, uint8_t *data);
uint32_t frac_sil_xcp_tx_overflow(const frac_sil_xcp *s);
uint32_t frac_sil_xcp_counter_count(void);
const char *frac_sil_xcp_counter_name(uint32_t index);
uint32_t frac_sil_xcp_counter_value(const frac_sil_xcp *s, uint32_t index);
bool frac_sil_xcp_store_pending(const frac_sil_xcp *s);
void frac_sil_xcp_store_done(frac_sil_xcp *s);
uint32_t frac_sil_xcp_page_region(const frac_sil_xcp *s, uint32_t region, uint8_t *out, uint32_t max_len);
uint32_t frac_sil_xcp_nvm_image(const frac_sil_xcp *s, uint8_t *out, uint32_t max_len);
int32_t frac_sil_xcp_nvm_load(frac_sil_xcp *s, const uint8_t *image, uint32_t len);
const char *frac_sil_xcp_nvm_describe(int32_t verdict);

static int queue_send(void *ctx, const frac_can_frame *frame)
{
    frac_sil_xcp *s = (frac_sil_xcp *)ctx;
    if (s->tx_count >= FRAC_SIL_XCP_TX_QUEUE) {
        if (s->tx_overflow != UINT32_MAX) {
            ++s->tx_overflow;
        }
        return 1;
    }
    s->tx[(s->tx_head + s->tx_count) % FRAC_SIL_XCP_TX_QUEUE] = *frame;
    ++s->tx_count;
    return 0;
}

/* A control step ran since the last look: one DAQ event (two steps in one call: one event, counted by the law) */
static void after_ecu(frac_sil_xcp *s, uint32_t now_us)
{
    const uint32_t cycle = frac_app_cycle_counter(s->ex.app);
    if (cycle != s->last_cycle) {
        s->last_cycle = cycle;
        frac_ecu_xcp_step_done(&s->ex, now_us);
    }
}

uint32_t frac_sil_xcp_abi_version(void)
{
    return FRAC_SIL_XCP_ABI_VERSION;
}

size_t frac_sil_xcp_size(void)
{
    return sizeof(frac_sil_xcp);
}

/**
 * frac_sil_xcp_init — XCP for the in-process ECU `ecu` (already initialised with `reference`,
 * NULL = frac_default_params); key: 16 bytes, nonce: 16 bytes of entropy. False if refused.
 */
bool frac_sil_xcp_init(frac_sil_xcp *s, void *ecu, const frac_params *reference, const uint8_t *key,
                       const uint8_t *nonce)
{
    frac_port port;
    frac_app *app;
    if (s == NULL) {
        return false;
    }
    memset(s, 0, sizeof *s);
    app = (ecu != NULL) ? frac_sil_ecu_app(ecu) : NULL;
    if (app == NULL) {
        return false;
    }
    port.ctx = s;
    port.send = queue_send;
    s->ecu = ecu;
    s->ready = frac_ecu_xcp_init(&s->ex, app, (reference != NULL) ? reference : &frac_default_params, &port, key,
                                 nonce);
    s->last_cycle = frac_app_cycle_counter(app);
    return s->ready;
}

/** The ECU's receive path with XCP: request ID to the slave, the rest to the application. */
void frac_sil_xcp_on_frame(frac_sil_xcp *s, uint32_t id, uint32_t flags, const uint8_t *data, uint32_t len,
                           uint32_t now_us)
{
    frac_can_frame f;
    if (s == NULL || !s->ready || (data == NULL && len != 0u)) {
        return;
    }
    memset(&f, 0, sizeof f);
    f.id = id;
    f.flags = (uint8_t)(flags & 0xFFu);
    f.len = (uint8_t)((len > 255u) ? 255u : len);
    if (len != 0u) {
        memcpy(f.data, data, (len > FRAC_CAN_FRAME_MAX_LEN) ? FRAC_CAN_FRAME_MAX_LEN : len);
    }
    if (f.len <= FRAC_CAN_FRAME_MAX_LEN && frac_ecu_xcp_on_frame(&s->ex, &f, now_us)) {
        return;
    }
    frac_sil_ecu_on_frame(s->ecu, id, flags, data, len, now_us);
    after_ecu(s, now_us);
}

/** Timer trigger: frac_sil_ecu_tick, then the DAQ event of the step. */
bool frac_sil_xcp_tick(frac_sil_xcp *s, uint32_t now_us)
{
    bool stepped;
    if (s == NULL || !s->ready) {
        return false;
    }
    stepped = frac_sil_ecu_tick(s->ecu, now_us);
    after_ecu(s, now_us);
    return stepped;
}

/** Oldest queued XCP frame (as frac_sil_ecu_tx_pop): payload length, or -1 when empty. */
int32_t frac_sil_xcp_tx_pop(frac_sil_xcp *s, uint32_t *id, uint32_t *flags, uint8_t *data)
{
    const frac_can_frame *f;
    if (s == NULL || id == NULL || flags == NULL || data == NULL || s->tx_count == 0u) {
        return -1;
    }
    f = &s->tx[s->tx_head];
    *id = f->id;
    *flags = f->flags;
    memcpy(data, f->data, FRAC_CAN_FRAME_MAX_LEN);
    s->tx_head = (s->tx_head + 1u) % FRAC_SIL_XCP_TX_QUEUE;
    --s->tx_count;
    return (int32_t)f->len;
}

uint32_t frac_sil_xcp_tx_overflow(const frac_sil_xcp *s)
{
    return (s != NULL) ? s->tx_overflow : 0u;
}

/* Counters by name: the slave's (frac_xcp_counters), then the binding's (frac_ecu_xcp_counters). */
typedef struct {
    const char *name;
    size_t offset;
    bool binding;
} counter_entry;

#define XCP_ROW(field, meaning) { "xcp_" #field, offsetof(frac_xcp_counters, field), false },
#define ECU_ROW(field, meaning) { #field, offsetof(frac_ecu_xcp_counters, field), true },
static const counter_entry k_counters[] = { FRAC_XCP_COUNTERS(XCP_ROW) FRAC_ECU_XCP_COUNTERS(ECU_ROW) };
#define COUNTER_COUNT ((uint32_t)(sizeof k_counters / sizeof k_counters[0]))

uint32_t frac_sil_xcp_counter_count(void)
{
    return COUNTER_COUNT;
}

const char *frac_sil_xcp_counter_name(uint32_t index)
{
    return (index < COUNTER_COUNT) ? k_counters[index].name : NULL;
}

uint32_t frac_sil_xcp_counter_value(const frac_sil_xcp *s, uint32_t index)
{
    uint32_t value = 0u;
    if (s != NULL && s->ready && index < COUNTER_COUNT) {
        const unsigned char *base = k_counters[index].binding
                                        ? (const unsigned char *)frac_ecu_xcp_counters_get(&s->ex)
                                        : (const unsigned char *)frac_xcp_get_counters(&s->ex.xcp);
        memcpy(&value, base + k_counters[index].offset, sizeof value);
    }
    return value;
}

bool frac_sil_xcp_store_pending(const frac_sil_xcp *s)
{
    return s != NULL && frac_ecu_xcp_store_pending(&s->ex);
}

void frac_sil_xcp_store_done(frac_sil_xcp *s)
{
    if (s != NULL) {
        frac_ecu_xcp_store_done(&s->ex);
    }
}

/** Copy the working-page bytes of calibration region `region` to out; returns their length (0: none / too small). */
uint32_t frac_sil_xcp_page_region(const frac_sil_xcp *s, uint32_t region, uint8_t *out, uint32_t max_len)
{
    uint32_t length = 0u;
    const uint8_t *p = (s != NULL) ? frac_ecu_xcp_page_region(&s->ex, region, &length) : NULL;
    if (p == NULL || out == NULL || length > max_len) {
        return 0u;
    }
    memcpy(out, p, length);
    return length;
}

/** The working page as the calibration image of the NVM (frac_ecu_xcp_nvm_image, the same file as frac-ecu's). */
uint32_t frac_sil_xcp_nvm_image(const frac_sil_xcp *s, uint8_t *out, uint32_t max_len)
{
    return (s != NULL) ? frac_ecu_xcp_nvm_image(&s->ex, out, max_len) : 0u;
}

/** Power-on: a stored image becomes the working page if valid; the verdict (0 = loaded, frac_ecu_xcp_nvm_result). */
int32_t frac_sil_xcp_nvm_load(frac_sil_xcp *s, const uint8_t *image, uint32_t len)
{
    return (s != NULL) ? (int32_t)frac_ecu_xcp_nvm_load(&s->ex, image, len) : (int32_t)FRAC_ECU_XCP_NVM_NOT_READY;
}

const char *frac_sil_xcp_nvm_describe(int32_t verdict)
{
    return frac_ecu_xcp_nvm_describe((frac_ecu_xcp_nvm_result)verdict);
}
