/**
 * @file frac_cal_store.h
 * @brief frac-ecu's emulated non-volatile memory for the calibration page: one file (docs/xcp.md 11.8).
 *
 * The file holds one calibration image of the XCP binding (frac_ecu_xcp_nvm_image: header, the
 * working page's CAL/FAM_LAMBDA/FAM_KD regions, CRC-32). STORE_CAL_REQ writes it atomically (a
 * temporary file, fsync'd, renamed over the old one, the directory fsync'd): a power cut leaves
 * the old image or the new one, never a mix. At power-on frac_cal_store_load() offers it to
 * frac_ecu_xcp_nvm_load(), which takes it only if every check passes. POSIX; no SocketCAN.
 */
#ifndef FRAC_CAL_STORE_H
#define FRAC_CAL_STORE_H

#include <stddef.h>

#include "frac_ecu_xcp.h"

typedef enum {
    FRAC_CAL_STORE_NONE,       /**< no file: the built-in reference page (a new ECU) */
    FRAC_CAL_STORE_LOADED,     /**< the stored page is the working page */
    FRAC_CAL_STORE_REFUSED,    /**< an image that failed a check: the built-in reference page (counted nvm_refused) */
    FRAC_CAL_STORE_UNREADABLE  /**< the file exists but cannot be read: the built-in reference page */
} frac_cal_store_result;

/**
 * frac_cal_store_load — power-on: load the image in `path` into the binding's working page if it is
 * valid. `msg` gets one line for the operator (what was loaded, or why the reference is kept).
 */
frac_cal_store_result frac_cal_store_load(const char *path, frac_ecu_xcp *ex, char *msg, size_t msg_len);

/** frac_cal_store_write — the working page to `path`, atomically; 0, or -1 (errno set) with the old file intact. */
int frac_cal_store_write(const char *path, const frac_ecu_xcp *ex);

#endif /* FRAC_CAL_STORE_H */
