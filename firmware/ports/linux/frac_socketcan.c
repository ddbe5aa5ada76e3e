/**
 * @file frac_socketcan.c
 * @brief SocketCAN raw socket for frac-ecu (see frac_socketcan.h).
 */
#define _DEFAULT_SOURCE /* struct ifreq, IFNAMSIZ */

#include "frac_socketcan.h"

#include <errno.h>
#include <fcntl.h>
#include <net/if.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#include "frac_can.h"

void frac_sc_init(frac_sc *sc, const char *ifname)
{
    memset(sc, 0, sizeof *sc);
    sc->fd = -1;
    strncpy(sc->ifname, ifname, IFNAMSIZ - 1); /* rest of ifname[] stays 0 */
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
    /* The ECU's receive IDs: the four sensors (0x110..0x113 = 0x110 under mask 0x7FC)
     * and TesterCmd. CAN_EFF_FLAG in the mask keeps 29-bit frames out; CAN_RTR_FLAG is
     * not in the mask, so remote frames pass and are counted by the app. */
    const struct can_filter filters[2] = {
        { FRAC_CAN_SENSOR_FL_FRAME_ID, CAN_EFF_FLAG | 0x7FCu },
        { FRAC_CAN_TESTER_CMD_FRAME_ID, CAN_EFF_FLAG | CAN_SFF_MASK },
    };
    const int on = 1;
    const can_err_mask_t err_mask = CAN_ERR_MASK;
    struct sockaddr_can addr;
    struct ifreq ifr;
    unsigned int ifindex;
    int fd;

    frac_sc_close(sc);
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
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters, sizeof filters) < 0 ||
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0) {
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
    return FRAC_SC_OK;
}

static int is_link_errno(int e)
{
    return e == ENETDOWN || e == ENODEV || e == ENXIO || e == ENETUNREACH;
}

frac_sc_result frac_sc_read(frac_sc *sc, frac_can_frame *out)
{
    struct canfd_frame cf;
    ssize_t n;

    if (sc->fd < 0) {
        return FRAC_SC_DOWN;
    }
    n = read(sc->fd, &cf, sizeof cf);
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
