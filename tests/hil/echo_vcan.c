/*
 * echo_vcan.c - tiny SocketCAN raw-socket echo peer for the vcan smoke test.
 *
 * Usage: echo_vcan [IFACE [MAX_SECONDS]]      (defaults: vcan0, 60)
 *
 * Protocol (shared with tests/hil/smoke_vcan.py):
 *   - a request is any frame whose "reply bit" is clear:
 *       standard id: bit 10 (0x400) clear; extended id: bit 28 (0x10000000) clear
 *   - the echo is the same frame (same length, data, FD flags) with the
 *     reply bit set
 *   - a standard-id frame 0x3FF carrying the 4 bytes "STOP" ends the peer
 *     (exit 0); so does MAX_SECONDS of wall-clock time (exit 2)
 * Classic CAN and CAN FD frames are both accepted (CAN_RAW_FD_FRAMES is
 * enabled when the kernel/interface allow it); an FD frame is echoed as an
 * FD frame, a classic frame as a classic frame.
 * "READY fd=<0|1>" is printed on stdout once the socket is bound.
 * Statistics go to stderr at exit.
 *
 * Build: cc -O2 -Wall -Wextra -o echo_vcan tests/hil/echo_vcan.c
 */
#define _GNU_SOURCE
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#define STD_REPLY_BIT 0x400u
#define EXT_REPLY_BIT 0x10000000u
#define STOP_ID 0x3FFu

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

int main(int argc, char **argv)
{
    const char *ifname = argc > 1 ? argv[1] : "vcan0";
    double max_s = argc > 2 ? atof(argv[2]) : 60.0;
    unsigned long n_rx = 0, n_tx = 0, n_fd = 0;
    int fd_on = 1;
    int rc = 2;

    int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (s < 0) {
        perror("echo_vcan: socket(PF_CAN)");
        return 1;
    }
    if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &fd_on, sizeof fd_on) < 0)
        fd_on = 0; /* old kernel: classic frames only */

    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    strncpy(ifr.ifr_name, ifname, IFNAMSIZ - 1);
    if (ioctl(s, SIOCGIFINDEX, &ifr) < 0) {
        fprintf(stderr, "echo_vcan: no interface %s: %s\n", ifname, strerror(errno));
        close(s);
        return 1;
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(s, (struct sockaddr *)&addr, sizeof addr) < 0) {
        perror("echo_vcan: bind");
        close(s);
        return 1;
    }
    printf("READY fd=%d\n", fd_on);
    fflush(stdout);

    const double deadline = now_s() + max_s;
    for (;;) {
        double left = deadline - now_s();
        if (left <= 0) {
            fprintf(stderr, "echo_vcan: MAX_SECONDS reached without STOP\n");
            break;
        }
        struct pollfd pfd = { .fd = s, .events = POLLIN };
        int pr = poll(&pfd, 1, (int)(left * 1000.0) + 1);
        if (pr < 0) {
            if (errno == EINTR)
                continue;
            perror("echo_vcan: poll");
            rc = 1;
            break;
        }
        if (pr == 0)
            continue;

        struct canfd_frame f;
        ssize_t n = read(s, &f, sizeof f);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            perror("echo_vcan: read");
            rc = 1;
            break;
        }
        if (n != CAN_MTU && n != CANFD_MTU) {
            fprintf(stderr, "echo_vcan: unexpected frame size %zd\n", n);
            continue;
        }
        n_rx++;
        if (n == CANFD_MTU)
            n_fd++;
        if (f.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG))
            continue;

        const int ext = (f.can_id & CAN_EFF_FLAG) != 0;
        const canid_t id = f.can_id & (ext ? CAN_EFF_MASK : CAN_SFF_MASK);
        if (!ext && id == STOP_ID && f.len == 4 && memcmp(f.data, "STOP", 4) == 0) {
            rc = 0;
            break;
        }
        const canid_t bit = ext ? EXT_REPLY_BIT : STD_REPLY_BIT;
        if (id & bit)
            continue; /* somebody's reply, not a request */

        f.can_id |= bit;
        if (write(s, &f, (size_t)n) != n) {
            perror("echo_vcan: write");
            rc = 1;
            break;
        }
        n_tx++;
    }
    fprintf(stderr, "echo_vcan: rx=%lu (fd=%lu) tx=%lu\n", n_rx, n_fd, n_tx);
    close(s);
    return rc;
}
