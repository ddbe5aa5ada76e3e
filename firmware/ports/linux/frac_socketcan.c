/**
 * @file frac_socketcan.c
 * @brief SocketCAN raw socket for frac-ecu (see frac_socketcan.h).
 */
#define _DEFAULT_SOURCE /* struct ifreq, IFNAMSIZ, SO_TIMESTAMP, SO_RXQ_OVFL */

#include "frac_socketcan.h"

#include <errno.h>
#include <fcntl.h>
#include <net/if.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#include "frac_can.h"

#ifndef SO_RXQ_OVFL
#define SO_RXQ_OVFL 40 /* Linux >= 2.6.33 */
#endif

void frac_sc_init(frac_sc *sc, const char *ifname, const uint32_t *ids, uint32_t n)
{
    uint32_t i;
    memset(sc, 0, sizeof *sc);
    sc->fd = -1;
    strncpy(sc->ifname, ifname, IFNAMSIZ - 1); /* rest of ifname[] stays 0 */
    for (i = 0u; i < n && i < FRAC_SC_MAX_FILTERS; ++i) {
        sc->filter_ids[i] = ids[i] & CAN_SFF_MASK;
    }
    sc->n_filters = i;
}

static int64_t mono_us(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000LL + ts.tv_nsec / 1000;
}

static int64_t real_us(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000LL + ts.tv_nsec / 1000;
}

void frac_sc_close(frac_sc *sc)
{
    if (sc->fd >= 0) {
        (void)close(sc->fd);
        sc->fd = -1;
    }
}

static frac_sc_result fail(frac_sc *sc, int fd, frac_sc_result r)
{
    sc->last_errno = errno;
    if (fd >= 0) {
        (void)close(fd);
    }
    return r;
}

frac_sc_result frac_sc_open(frac_sc *sc)
{
    /* One exact filter per receive ID (the application's rx table, and TestClock in test mode).
     * CAN_EFF_FLAG in the mask keeps 29-bit frames out; CAN_RTR_FLAG is not in the mask, so remote
     * frames pass and are counted by the app. */
    struct can_filter filters[FRAC_SC_MAX_FILTERS];
    const int on = 1;
    uint32_t i;
    const can_err_mask_t err_mask = CAN_ERR_MASK;
    struct sockaddr_can addr;
    struct ifreq ifr;
    unsigned int ifindex;
    int fd;

    frac_sc_close(sc);
    for (i = 0u; i < sc->n_filters; ++i) {
        filters[i].can_id = sc->filter_ids[i];
        filters[i].can_mask = CAN_EFF_FLAG | CAN_SFF_MASK;
    }
    ifindex = if_nametoindex(sc->ifname);
    if (ifindex == 0u) {
        sc->last_errno = errno;
        return FRAC_SC_NO_INTERFACE;
    }
    fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        return fail(sc, -1, (errno == EAFNOSUPPORT || errno == EPROTONOSUPPORT) ? FRAC_SC_NO_SOCKETCAN : FRAC_SC_ERROR);
    }
    memset(&ifr, 0, sizeof ifr);
    memcpy(ifr.ifr_name, sc->ifname, IFNAMSIZ - 1); /* sc->ifname is NUL-padded, >= IFNAMSIZ bytes */
    if (ioctl(fd, SIOCGIFMTU, &ifr) < 0) {
        return fail(sc, fd, (errno == ENODEV) ? FRAC_SC_NO_INTERFACE : FRAC_SC_ERROR);
    }
    if (ifr.ifr_mtu != (int)CANFD_MTU) {
        errno = EPROTO;
        return fail(sc, fd, FRAC_SC_NOT_FD);
    }
    if (ioctl(fd, SIOCGIFFLAGS, &ifr) < 0) {
        return fail(sc, fd, (errno == ENODEV) ? FRAC_SC_NO_INTERFACE : FRAC_SC_ERROR);
    }
    if ((ifr.ifr_flags & IFF_UP) == 0) {
        errno = ENETDOWN;
        return fail(sc, fd, FRAC_SC_DOWN);
    }
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0 ||
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters, (socklen_t)(sc->n_filters * sizeof filters[0])) < 0 ||
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0 ||
        setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) < 0 ||
        setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) < 0) {
        return fail(sc, fd, FRAC_SC_ERROR);
    }
    if (sc->rcvbuf > 0 && setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &sc->rcvbuf, sizeof sc->rcvbuf) < 0) {
        return fail(sc, fd, FRAC_SC_ERROR);
    }
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        return fail(sc, fd, (errno == ENODEV) ? FRAC_SC_NO_INTERFACE : FRAC_SC_ERROR);
    }
    if (fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK) < 0) {
        return fail(sc, fd, FRAC_SC_ERROR);
    }
    sc->fd = fd;
    sc->link_lost = 0;
    sc->link_errno = 0;
    sc->ovfl_last = 0u; /* a new socket counts its drops from 0 */
    return FRAC_SC_OK;
}

/* A reading of CLOCK_MONOTONIC - CLOCK_REALTIME is tight when the two realtime reads around the monotonic one
 * are at most this far apart; its error is then at most half of it. */
#define CLOCK_OFFSET_TIGHT_US 100
#define CLOCK_OFFSET_TRIES 3

/* CLOCK_MONOTONIC - CLOCK_REALTIME now, for converting a kernel receive stamp (CLOCK_REALTIME) to the
 * monotonic clock the ECU runs on. Two consecutive clock reads are not one instant: a preemption between
 * them (tens of ms in a loaded VM) would shift the converted stamp by the preemption, and the next frame's
 * stamp would then look that much later - a false "too fast" or, worse, a burst whose frames look apart
 * (a TesterCmd burst 2 ms long once verified two commands). So the monotonic read is bracketed by two
 * realtime reads; a reading whose brackets are within CLOCK_OFFSET_TIGHT_US is used and kept, and when none
 * of CLOCK_OFFSET_TRIES readings is tight, the last tight one is used (counted). The offset changes only when
 * the wall clock is stepped or slewed, which the next tight reading picks up. */
static int64_t clock_offset_us(frac_sc *sc)
{
    int64_t loose = 0;
    int i;
    for (i = 0; i < CLOCK_OFFSET_TRIES; ++i) {
        const int64_t r1 = real_us();
        const int64_t m = mono_us();
        const int64_t r2 = real_us();
        if (r2 >= r1 && r2 - r1 <= CLOCK_OFFSET_TIGHT_US) {
            sc->clock_offset_us = m - (r1 + (r2 - r1) / 2);
            sc->clock_offset_valid = 1;
            return sc->clock_offset_us;
        }
        loose = m - r2;
    }
    ++sc->counters.rx_clock_offset_loose;
    return sc->clock_offset_valid ? sc->clock_offset_us : loose;
}

static int is_link_errno(int e)
{
    return e == ENETDOWN || e == ENODEV || e == ENXIO || e == ENETUNREACH;
}

/* The kernel's receive time (CLOCK_REALTIME) and queue-drop count of one recvmsg(). */
static void read_ancillary(frac_sc *sc, struct msghdr *msg, int64_t *rx_time_us)
{
    struct cmsghdr *cm;
    for (cm = CMSG_FIRSTHDR(msg); cm != NULL; cm = CMSG_NXTHDR(msg, cm)) {
        if (cm->cmsg_level != SOL_SOCKET) {
            continue;
        }
        if (cm->cmsg_type == SO_TIMESTAMP && rx_time_us != NULL) {
            struct timeval tv;
            memcpy(&tv, CMSG_DATA(cm), sizeof tv);
            /* realtime -> monotonic with the offset of this moment (a clock step between the frame's
             * arrival and this read shifts it; documented in docs/ecu.md) */
            *rx_time_us = (int64_t)tv.tv_sec * 1000000LL + tv.tv_usec + clock_offset_us(sc);
            ++sc->counters.rx_kernel_timestamps;
        } else if (cm->cmsg_type == SO_RXQ_OVFL) {
            uint32_t dropped;
            memcpy(&dropped, CMSG_DATA(cm), sizeof dropped);
            sc->counters.rx_queue_dropped += (uint32_t)(dropped - sc->ovfl_last); /* cumulative, wraps at 2^32 */
            sc->ovfl_last = dropped;
        }
    }
}

frac_sc_result frac_sc_read(frac_sc *sc, frac_can_frame *out, int64_t *rx_time_us)
{
    struct canfd_frame cf;
    struct iovec iov;
    struct msghdr msg;
    union {
        char buf[CMSG_SPACE(sizeof(struct timeval)) + CMSG_SPACE(sizeof(uint32_t))];
        struct cmsghdr align;
    } control;
    ssize_t n;

    if (sc->fd < 0) {
        return FRAC_SC_DOWN;
    }
    iov.iov_base = &cf;
    iov.iov_len = sizeof cf;
    memset(&msg, 0, sizeof msg);
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control.buf;
    msg.msg_controllen = sizeof control.buf;
    if (rx_time_us != NULL) {
        *rx_time_us = mono_us();
    }
    n = recvmsg(sc->fd, &msg, 0);
    if (n < 0) {
        sc->last_errno = errno;
        if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
            return FRAC_SC_AGAIN;
        }
        if (is_link_errno(errno)) {
            if (!sc->link_lost) {
                ++sc->counters.link_lost;
                sc->link_errno = errno;
            }
            sc->link_lost = 1;
            return FRAC_SC_DOWN;
        }
        return FRAC_SC_ERROR;
    }
    read_ancillary(sc, &msg, rx_time_us);
    memset(out, 0, sizeof *out);
    if ((size_t)n == CANFD_MTU) {
        out->flags = FRAC_CAN_FLAG_FD;
        if (cf.flags & CANFD_BRS) {
            out->flags = (uint8_t)(out->flags | FRAC_CAN_FLAG_BRS);
        }
        if (cf.flags & CANFD_ESI) {
            out->flags = (uint8_t)(out->flags | FRAC_CAN_FLAG_ESI);
        }
        out->len = (cf.len <= CANFD_MAX_DLEN) ? cf.len : (uint8_t)CANFD_MAX_DLEN;
    } else if ((size_t)n == CAN_MTU) {
        /* struct can_frame shares the layout of the first 16 bytes */
        out->len = (cf.len <= CAN_MAX_DLEN) ? cf.len : (uint8_t)CAN_MAX_DLEN;
        if (cf.can_id & CAN_RTR_FLAG) {
            out->flags = (uint8_t)(out->flags | FRAC_CAN_FLAG_RTR);
        }
    } else {
        ++sc->counters.rx_bad_size;
        return FRAC_SC_BAD_SIZE;
    }
    if (cf.can_id & CAN_ERR_FLAG) {
        out->flags = (uint8_t)(out->flags | FRAC_CAN_FLAG_ERR);
    }
    if (cf.can_id & CAN_EFF_FLAG) {
        out->flags = (uint8_t)(out->flags | FRAC_CAN_FLAG_EXT);
        out->id = cf.can_id & CAN_EFF_MASK;
    } else {
        out->id = cf.can_id & CAN_SFF_MASK;
    }
    memcpy(out->data, cf.data, out->len);
    ++sc->counters.rx_frames;
    return FRAC_SC_OK;
}

int frac_sc_send(void *ctx, const frac_can_frame *frame)
{
    frac_sc *sc = (frac_sc *)ctx;
    struct canfd_frame cf;
    ssize_t n;

    if (sc->fd < 0) {
        ++sc->counters.tx_down;
        return -1;
    }
    memset(&cf, 0, sizeof cf);
    cf.can_id = (frame->flags & FRAC_CAN_FLAG_EXT) ? ((frame->id & CAN_EFF_MASK) | CAN_EFF_FLAG)
                                                    : (frame->id & CAN_SFF_MASK);
    cf.len = (frame->len <= CANFD_MAX_DLEN) ? frame->len : (uint8_t)CANFD_MAX_DLEN;
    cf.flags = (uint8_t)(((frame->flags & FRAC_CAN_FLAG_BRS) ? CANFD_BRS : 0) | CANFD_FDF);
    memcpy(cf.data, frame->data, cf.len);
    n = write(sc->fd, &cf, CANFD_MTU);
    if (n == (ssize_t)CANFD_MTU) {
        ++sc->counters.tx_frames;
        return 0;
    }
    sc->last_errno = (n < 0) ? errno : EIO;
    if (n < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EWOULDBLOCK)) {
        ++sc->counters.tx_no_buffer;
    } else if (n < 0 && is_link_errno(errno)) {
        ++sc->counters.tx_down;
        if (!sc->link_lost) {
            ++sc->counters.link_lost;
            sc->link_errno = errno;
        }
        sc->link_lost = 1;
    } else {
        ++sc->counters.tx_errors;
    }
    return -1;
}

const char *frac_sc_describe(frac_sc_result r)
{
    switch (r) {
    case FRAC_SC_OK: return "ok";
    case FRAC_SC_AGAIN: return "no frame pending";
    case FRAC_SC_NO_INTERFACE: return "no such CAN interface";
    case FRAC_SC_NOT_FD: return "interface is not CAN FD (MTU is not 72; try: ip link set <if> mtu 72)";
    case FRAC_SC_DOWN: return "interface is down";
    case FRAC_SC_NO_SOCKETCAN: return "this kernel has no SocketCAN (PF_CAN/CAN_RAW)";
    case FRAC_SC_BAD_SIZE: return "read of unexpected size";
    case FRAC_SC_ERROR: default: return "system error";
    }
}
