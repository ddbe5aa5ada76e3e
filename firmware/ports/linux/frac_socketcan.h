/**
 * @file frac_socketcan.h
 * @brief Thin Linux SocketCAN layer of frac-ecu: a raw CAN FD socket with
 *        kernel filters, frame conversion to/from frac_can_frame, and the
 *        frac_port.send implementation. No application logic here.
 */
#ifndef FRAC_SOCKETCAN_H
#define FRAC_SOCKETCAN_H

#include <stddef.h>
#include <stdint.h>

#include "frac_port.h"

/** Result of frac_sc_open / frac_sc_read. */
typedef enum {
    FRAC_SC_OK = 0,
    FRAC_SC_AGAIN,         /**< read: nothing pending (non-blocking) */
    FRAC_SC_NO_INTERFACE,  /**< the interface does not exist (ENODEV) */
    FRAC_SC_NOT_FD,        /**< the interface's MTU is not CANFD_MTU (72) */
    FRAC_SC_DOWN,          /**< interface down or gone (ENETDOWN, ENODEV, ENXIO): reopen */
    FRAC_SC_NO_SOCKETCAN,  /**< the kernel has no PF_CAN / CAN_RAW */
    FRAC_SC_BAD_SIZE,      /**< read: neither CAN_MTU nor CANFD_MTU bytes */
    FRAC_SC_ERROR          /**< any other system error (errno kept in frac_sc.last_errno) */
} frac_sc_result;

/** Transport counters of the port (the app counts frame contents): X(name, meaning) per counter. */
#define FRAC_SC_COUNTERS(X)                                               \
    X(rx_frames, "frames read")                                           \
    X(rx_bad_size, "reads of an unexpected size")                         \
    X(rx_queue_dropped, "frames the kernel dropped because the socket queue was full (SO_RXQ_OVFL)") \
    X(rx_kernel_timestamps, "frames stamped with the kernel's receive time (SO_TIMESTAMP)") \
    X(rx_clock_offset_loose, "stamps converted with the last tight clock offset: no reading was tight") \
    X(tx_frames, "frames written")                                        \
    X(tx_no_buffer, "writes refused with ENOBUFS/EAGAIN (queue full)")    \
    X(tx_down, "writes refused because the interface is down")            \
    X(tx_errors, "other write errors")                                    \
    X(link_lost, "ENETDOWN / ENODEV seen on the socket")                  \
    X(reopen_attempts, "attempts to reopen the interface")                \
    X(reopened, "successful reopens after a link loss")

#define FRAC_SC_COUNTER_FIELD(name, meaning) uint64_t name;
/** The counters of FRAC_SC_COUNTERS, one uint64_t each. */
typedef struct {
    FRAC_SC_COUNTERS(FRAC_SC_COUNTER_FIELD)
} frac_sc_counters;
#undef FRAC_SC_COUNTER_FIELD

/** Most acceptance filters a channel installs (the application's rx table + the test clock). */
#define FRAC_SC_MAX_FILTERS 16u

/** One SocketCAN channel. */
typedef struct {
    int fd;               /**< -1 when closed */
    char ifname[32];
    int last_errno;
    int link_lost;        /**< set by send/read on ENETDOWN/ENODEV: main loop reopens */
    int link_errno;       /**< the errno that signalled the link loss */
    uint32_t filter_ids[FRAC_SC_MAX_FILTERS]; /**< standard IDs passed by the kernel filter */
    uint32_t n_filters;
    int rcvbuf;           /**< SO_RCVBUF to request (0: the kernel default) */
    uint32_t ovfl_last;   /**< the socket's cumulative SO_RXQ_OVFL count at the last read */
    int64_t clock_offset_us;  /**< CLOCK_MONOTONIC - CLOCK_REALTIME of the last tight reading */
    int clock_offset_valid;   /**< clock_offset_us holds a tight reading */
    frac_sc_counters counters;
} frac_sc;

/**
 * frac_sc_init — closed channel for interface `ifname` (truncated to 15 characters) whose kernel
 * filter passes exactly the `n` standard IDs `ids` (at most FRAC_SC_MAX_FILTERS; more are dropped).
 */
void frac_sc_init(frac_sc *sc, const char *ifname, const uint32_t *ids, uint32_t n);

/**
 * frac_sc_open — open a non-blocking CAN_RAW socket on sc->ifname with CAN_RAW_FD_FRAMES, one exact
 * kernel filter per ID of sc->filter_ids (standard IDs; remote frames pass so that the app counts
 * them), error frames enabled, SO_RXQ_OVFL (queue drops reported with each frame) and SO_TIMESTAMP
 * (the kernel's receive time). The interface must exist, have the CAN FD MTU and be up.
 */
frac_sc_result frac_sc_open(frac_sc *sc);

/** frac_sc_close — close the socket if open. */
void frac_sc_close(frac_sc *sc);

/**
 * frac_sc_read — one frame into *out (non-blocking) and, if rx_time_us is not NULL, its receive
 * time in CLOCK_MONOTONIC microseconds (the kernel's timestamp converted, or the time of the read
 * when the kernel gave none). Counts the kernel's queue drops (rx_queue_dropped).
 */
frac_sc_result frac_sc_read(frac_sc *sc, frac_can_frame *out, int64_t *rx_time_us);

/** frac_sc_send — frac_port.send: ctx is a frac_sc *; returns 0 when the kernel took the frame. */
int frac_sc_send(void *ctx, const frac_can_frame *frame);

/** frac_sc_describe — short human text for a result ("interface does not exist", ...). */
const char *frac_sc_describe(frac_sc_result r);

#endif /* FRAC_SOCKETCAN_H */
