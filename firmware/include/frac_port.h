/**
 * @file frac_port.h
 * @brief What the portable ECU application (frac_app.h) needs from its platform.
 *
 * The application core never includes an OS or vendor header. A port (the Linux
 * SocketCAN process firmware/ports/linux/, a CAN FD driver on an MCU, a test
 * fake) supplies:
 *
 *  - received frames, converted to frac_can_frame and handed to
 *    frac_app_on_frame() together with the port's monotonic time;
 *  - the monotonic time itself, as the `now_us` argument of every frac_app_*
 *    entry point (read once per event by the caller; the core never calls back
 *    for the time, so a test or a simulator can run it on a virtual clock);
 *  - a transmit function, in the frac_port struct below, called by the core for
 *    ActuatorCmd and the three status frames.
 *
 * Time is a free-running uint32_t microsecond count. The core only ever
 * subtracts two times (modulo 2^32), so the wrap after 71.6 minutes is harmless
 * as long as frac_app_poll()/frac_app_tick() run at least every 35 minutes
 * (docs/ecu.md, "Time").
 */
#ifndef FRAC_APP_PORT_H
#define FRAC_APP_PORT_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Largest CAN FD payload; frac_can_frame can carry any frame a controller reports. */
#define FRAC_CAN_FRAME_MAX_LEN 64u

/** frac_can_frame.flags: the frame is CAN FD (FDF set). */
#define FRAC_CAN_FLAG_FD ((uint8_t)0x01u)
/** frac_can_frame.flags: CAN FD bit-rate switch was used (informative; not checked). */
#define FRAC_CAN_FLAG_BRS ((uint8_t)0x02u)
/** frac_can_frame.flags: CAN FD error-state indicator (informative; not checked). */
#define FRAC_CAN_FLAG_ESI ((uint8_t)0x04u)
/** frac_can_frame.flags: 29-bit extended identifier. */
#define FRAC_CAN_FLAG_EXT ((uint8_t)0x08u)
/** frac_can_frame.flags: remote transmission request (classic CAN). */
#define FRAC_CAN_FLAG_RTR ((uint8_t)0x10u)
/** frac_can_frame.flags: an error frame reported by the controller/driver, not data. */
#define FRAC_CAN_FLAG_ERR ((uint8_t)0x20u)

/**
 * One CAN or CAN FD frame as the port hands it over (or receives it for sending).
 * `len` is the payload length in bytes (already decoded from the DLC); a value
 * above FRAC_CAN_FRAME_MAX_LEN is rejected by the core, never read past `data`.
 */
typedef struct {
    uint32_t id;                          /**< 11-bit (or 29-bit with FRAC_CAN_FLAG_EXT) identifier, no flag bits */
    uint8_t flags;                        /**< FRAC_CAN_FLAG_* */
    uint8_t len;                          /**< payload bytes, 0..64 */
    uint8_t data[FRAC_CAN_FRAME_MAX_LEN]; /**< payload; bytes >= len are don't-care */
} frac_can_frame;

/**
 * The platform services of the ECU application: one transmit function.
 *
 * send(ctx, frame) queues one frame. Return 0 when it was accepted by the
 * driver, any other value when it was dropped; the core counts drops
 * (frac_app_counters.tx_failed) and carries on - it never retries, the next
 * period sends fresh data. send must not call back into the frac_app.
 */
typedef struct {
    void *ctx;                                            /**< passed back to send */
    int (*send)(void *ctx, const frac_can_frame *frame);  /**< queue one frame; 0 = ok */
} frac_port;

#ifdef __cplusplus
}
#endif

#endif /* FRAC_APP_PORT_H */
