/**
 * @file frac_ecu_xcp.h
 * @brief The ECU's XCP binding: the XCP slave (frac_xcp.h) bound to one frac_app.
 *
 * A frac_ecu_xcp sits NEXT TO a frac_app (not inside it: the app's RAM budget and ABI stay).
 * It owns what a calibration tool reaches through XCP on CAN FD (docs/xcp.md section 11):
 *
 *  - the calibration working page in RAM: a copy of the reference frac_params (flash) and of its
 *    two FAM curves; the law runs on it from frac_ecu_xcp_init on (same numbers, same outputs);
 *  - the measurement snapshot (frac_xcp_meas, firmware/generated/frac_xcp_map.h), refreshed by
 *    frac_ecu_xcp_step_done() after every control step, which then samples the DAQ lists;
 *  - the address map built from both (regions of the generated map), the DAQ memory and the
 *    port hooks: validate_and_commit (range check against the A2L limits of the generated
 *    characteristic table, then a copy between two steps), the page switch of the law's
 *    params pointer, seed & key with AES-128-CMAC (frac_cmac.h) and a lockout after a wrong key.
 *
 * Integration (the port, a few lines): hand every received frame to frac_ecu_xcp_on_frame()
 * first; if it returns false give it to frac_app_on_frame()/frac_app_tick(); after every
 * control step call frac_ecu_xcp_step_done() (a port sees a step as an advance of
 * frac_app_cycle_counter()). XCP commands are handled between two steps (the same context as
 * the step), so a write takes effect atomically at the next step.
 *
 * Portable C99: no heap, no float, no global mutable state.
 */
#ifndef FRAC_ECU_XCP_H
#define FRAC_ECU_XCP_H

#include <stdbool.h>
#include <stdint.h>

#include "frac_app.h"
#include "frac_cmac.h"
#include "frac_xcp.h"
#include "frac_xcp_can.h"
#include "frac_xcp_map.h"

#ifdef __cplusplus
extern "C" {
#endif

/** DAQ memory: 64 cells (8 B each) = 1 list + ~3 ODTs + ~24 entries twice over (docs/xcp.md section 6). */
#define FRAC_ECU_XCP_DAQ_CELLS 64u
/** Seed length: one AES block, one GET_SEED part on CAN FD (pyxcp's cond_unlock limit, docs/xcp.md section 9). */
#define FRAC_ECU_XCP_SEED_BYTES 16u
/** Key length: the full AES-CMAC tag. */
#define FRAC_ECU_XCP_KEY_BYTES 16u
/** After a wrong key no seed is given for this long (caller's clock): 1 guess per second at most. */
#define FRAC_ECU_XCP_LOCKOUT_US 1000000u
/** BUILD_CHECKSUM block limit: a whole FAM curve (1028 B) in one command, about 16 k instructions on an M4. */
#define FRAC_ECU_XCP_CHECKSUM_MAX 1028u

/** The binding's own counters (the slave's are frac_xcp_get_counters). Saturating. */
#define FRAC_ECU_XCP_COUNTERS(X)                                                          \
    X(frames, "frames on the XCP request ID")                                              \
    X(bad_frames, "frames on the request ID that are no XCP request (classic, RTR, empty)") \
    X(steps, "control steps seen by frac_ecu_xcp_step_done")                               \
    X(writes_out_of_limits, "writes refused: an element outside its A2L limits")           \
    X(writes_read_only, "writes refused: a read-only characteristic or padding")            \
    X(writes_misaligned, "writes refused: not whole elements")                              \
    X(writes_curve_live, "writes refused: a FAM curve while the law runs on it")           \
    X(page_switches, "ECU page switches done")                                              \
    X(page_switch_refused, "ECU page switches refused (working page inconsistent)")        \
    X(seeds, "seeds given")                                                                 \
    X(seeds_refused, "seeds refused during the lockout after a wrong key")                  \
    X(tx_failed, "XCP frames the CAN port refused")                                         \
    X(stores, "STORE_CAL_REQ requests handed to the port")                                  \
    X(stores_refused, "STORE_CAL_REQ refused: the port has no non-volatile memory")        \
    X(nvm_loaded, "stored calibration pages loaded at power-on")                            \
    X(nvm_refused, "stored calibration pages refused at power-on (the reference stays)")

#define FRAC_ECU_XCP_AS_FIELD(name, text) uint32_t name;
typedef struct {
    FRAC_ECU_XCP_COUNTERS(FRAC_ECU_XCP_AS_FIELD)
} frac_ecu_xcp_counters;
#undef FRAC_ECU_XCP_AS_FIELD

/** The binding. Treat as opaque. */
typedef struct {
    frac_xcp xcp;
    frac_xcp_config cfg;
    frac_xcp_can tl;
    frac_xcp_region regions[FRAC_XCP_REGION_COUNT];
    frac_xcp_daq_cell cells[FRAC_ECU_XCP_DAQ_CELLS];
    frac_params cal;                       /**< working page: law constants (tables point below) */
    int32_t fam_lambda[FRAC_FAM_POINTS];   /**< working page: lambda(z) */
    int32_t fam_kd[FRAC_FAM_POINTS];       /**< working page: K_D(z) */
    frac_xcp_meas meas;                    /**< measurement snapshot of the last step */
    const frac_params *reference;          /**< reference page (flash) */
    frac_app *app;
    frac_port port;                        /**< CAN transmit (responses and DTOs) */
    frac_cmac_key key;                     /**< calibration key (expanded) */
    uint8_t nonce[FRAC_ECU_XCP_SEED_BYTES];/**< power-on nonce of the port: seeds never repeat across boots */
    uint32_t seed_counter;
    uint32_t now_us;                       /**< time of the frame being handled */
    uint32_t lockout_start_us;
    bool lockout;
    bool store_pending;
    bool no_store;                         /**< the port has no NVM: STORE_CAL_REQ is refused */
    bool ready;
    frac_ecu_xcp_counters counters;
} frac_ecu_xcp;

/**
 * frac_ecu_xcp_init — bind *ex to *app: working page = copy of *reference (which must be the
 * params the app was initialised with and must outlive ex), the law switched to the working page,
 * XCP on CAN FD on the DBC's XcpRequest/XcpResponse IDs, both resources locked (seed & key with
 * the 16-byte calibration key `key`; `nonce`: 16 bytes of the port's entropy, fresh every boot).
 * Returns false, and leaves ex inert (on_frame returns false, step_done does nothing) and the app
 * untouched, for a NULL pointer, a port without send or params the law refuses.
 */
bool frac_ecu_xcp_init(frac_ecu_xcp *ex, frac_app *app, const frac_params *reference, const frac_port *port,
                       const uint8_t key[FRAC_ECU_XCP_KEY_BYTES], const uint8_t nonce[FRAC_ECU_XCP_SEED_BYTES]);

/**
 * frac_ecu_xcp_on_frame — a received frame: true when it was on the XCP request ID (it is then
 * XCP's: handled, answered on the response ID, or counted as bad), false when it belongs to the
 * application.
 */
bool frac_ecu_xcp_on_frame(frac_ecu_xcp *ex, const frac_can_frame *f, uint32_t now_us);

/**
 * frac_ecu_xcp_step_done — a control step finished: refresh the measurement snapshot and sample
 * the DAQ lists with `timestamp_us` (the step's time). Reads the app, never writes it.
 */
void frac_ecu_xcp_step_done(frac_ecu_xcp *ex, uint32_t timestamp_us);

/** frac_ecu_xcp_store_pending — SET_REQUEST STORE_CAL_REQ was received and not yet done. */
bool frac_ecu_xcp_store_pending(const frac_ecu_xcp *ex);

/**
 * frac_ecu_xcp_disable_store — the port has no non-volatile memory: STORE_CAL_REQ is answered
 * ERR_OUT_OF_RANGE (counted stores_refused) instead of being accepted and never persisted.
 */
void frac_ecu_xcp_disable_store(frac_ecu_xcp *ex);

/** frac_ecu_xcp_store_done — the port wrote the working page (frac_ecu_xcp_page_bytes) to NVM. */
void frac_ecu_xcp_store_done(frac_ecu_xcp *ex);

/**
 * frac_ecu_xcp_page_region — the working-page bytes of a calibration region (FRAC_XCP_REGION_CAL,
 * _FAM_LAMBDA, _FAM_KD) and their length, for the port's NVM image; NULL for another region.
 */
const uint8_t *frac_ecu_xcp_page_region(const frac_ecu_xcp *ex, uint32_t region, uint32_t *length);

/*
 * The calibration image in non-volatile memory (docs/xcp.md section 11.8): what a port writes
 * for STORE_CAL_REQ and offers back at power-on. Little endian:
 *
 *   0  magic "FRCL" | 4 format version (u16) | 6 reserved 0 (u16) | 8 frac_params.version (u32)
 *  12  payload length (u32) | 16 payload: the working page's CAL, FAM_LAMBDA, FAM_KD regions
 *  16 + payload: CRC-32 (frac_guard_crc32, IEEE) of every byte before it
 */
#define FRAC_ECU_XCP_NVM_MAGIC_WORD 0x4C435246u /* "FRCL" */
#define FRAC_ECU_XCP_NVM_FORMAT_VERSION 1u
#define FRAC_ECU_XCP_NVM_HEADER_BYTES 16u
#define FRAC_ECU_XCP_NVM_PAYLOAD_BYTES \
    (FRAC_XCP_MAP_CAL_END - FRAC_XCP_MAP_CAL_FIRST + 2u * 4u * FRAC_FAM_POINTS) /* unsigned constants */
/** Size of a calibration image (2232 B with the current map). */
#define FRAC_ECU_XCP_NVM_BYTES (FRAC_ECU_XCP_NVM_HEADER_BYTES + FRAC_ECU_XCP_NVM_PAYLOAD_BYTES + 4u)

/** Verdict on a stored image; only OK changes the working page. */
#define FRAC_ECU_XCP_NVM_RESULTS(X)                                                               \
    X(OK, "loaded")                                                                              \
    X(SIZE, "wrong size (not an image of this ECU's calibration map)")                           \
    X(MAGIC, "no calibration image (magic)")                                                     \
    X(FORMAT, "unknown image format version")                                                    \
    X(PARAMS_VERSION, "made for another parameter version")                                      \
    X(CRC, "CRC-32 mismatch (corrupted)")                                                        \
    X(READ_ONLY, "a read-only characteristic differs from this build's reference (other calibration)") \
    X(LIMITS, "an element outside its A2L limits")                                               \
    X(PARAMS, "the parameter set fails frac_params_check")                                       \
    X(NOT_READY, "the binding is not initialised")

#define FRAC_ECU_XCP_NVM_AS_ENUM(name, text) FRAC_ECU_XCP_NVM_##name,
typedef enum { FRAC_ECU_XCP_NVM_RESULTS(FRAC_ECU_XCP_NVM_AS_ENUM) FRAC_ECU_XCP_NVM_RESULT_COUNT } frac_ecu_xcp_nvm_result;
#undef FRAC_ECU_XCP_NVM_AS_ENUM

/**
 * frac_ecu_xcp_nvm_image — the working page as a calibration image in out[0..FRAC_ECU_XCP_NVM_BYTES);
 * returns its length, 0 if max_len is too small or ex is not ready.
 */
uint32_t frac_ecu_xcp_nvm_image(const frac_ecu_xcp *ex, uint8_t *out, uint32_t max_len);

/**
 * frac_ecu_xcp_nvm_load — power-on: make a stored image the working page, if and only if it is valid:
 * size, magic, format, params version, CRC-32, every byte outside the writable characteristics equal
 * to the reference (the same calibration build), every writable element inside its A2L limits and on
 * its quantum, frac_params_check. Anything else leaves the working page = reference and returns the
 * first failed check. Counted (nvm_loaded / nvm_refused). Call it before the first control step.
 */
frac_ecu_xcp_nvm_result frac_ecu_xcp_nvm_load(frac_ecu_xcp *ex, const uint8_t *image, uint32_t len);

/** frac_ecu_xcp_nvm_describe — one line for a verdict ("CRC-32 mismatch (corrupted)"). */
const char *frac_ecu_xcp_nvm_describe(frac_ecu_xcp_nvm_result r);

/** frac_ecu_xcp_counters_get — the binding's counters. */
const frac_ecu_xcp_counters *frac_ecu_xcp_counters_get(const frac_ecu_xcp *ex);

#ifdef __cplusplus
}
#endif

#endif /* FRAC_ECU_XCP_H */
