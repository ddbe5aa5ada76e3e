/*
 * attack_vcan.c - the attacks of issue 10 against a running frac-ecu on a SocketCAN vcan, in C.
 *
 * Usage: attack_vcan IFACE SCENARIO [TIME_SCALE]
 *
 * The tool is the car's sensors, the tester and an attacker on the bus at once; frac-ecu runs on its own
 * 1 ms tick (the production arrangement) or, for the "virtual" scenario, with --test-virtual-clock.
 * TIME_SCALE (default 1) paces the sensor periods at 1 ms / TIME_SCALE of wall time, for a frac-ecu
 * started with --test-time-scale TIME_SCALE: under qemu TCG (the CI VM) neither process can hold 1 ms,
 * so the tests run both at 0.1 (10 ms periods); the mechanisms are the production ones.
 * Python inside the test VM is ~20x slower than C (docs/hil.md), so everything timed is done here; the
 * pytest side (tests/hil/test_hil_vcan.py) starts frac-ecu, runs one scenario, stops frac-ecu and judges
 * the JSON line this tool prints together with frac-ecu's counters.
 *
 * Scenarios:
 *   rate      150 periods of plausible sensor sets (one every >= 1 ms, never two closer: no catch-up bursts),
 *             then 1000 valid FL frames as fast as the socket takes them, then 105 periods of sets:
 *             ActuatorCmds counted per phase (the ECU's tick, not the frames, sets the rate), and the
 *             EcuStatus degradation reasons seen.
 *   tester    authenticated TesterCmds (the library's SecOC sender, development key): PASSIVE, FUZZY; a
 *             replay, a forgery, 100 commands 1 us apart; the modes and verdicts EcuStatus shows.
 *   masquerade  20 frames on ActuatorCmd's ID: EcuStatus.Masquerade seen.
 *   sensor    a forged FL frame (plausible, the right counter) racing each genuine one for 10 periods, then,
 *             after FL recovered, +-0.16 m on FL every period for 60 periods (issue 10: +-2 kN chatter):
 *             the FL force steps of the ActuatorCmds, the E2E states and degradation reasons EcuStatus shows.
 *   overflow  20000 frames back to back (a reader with a small SO_RCVBUF must drop some: SO_RXQ_OVFL).
 *   virtual   frac-ecu --test-virtual-clock: 50 sets each closed by a TestClock frame -> exactly one
 *             ActuatorCmd per TestClock; 1000 FL frames without a TestClock -> none.
 *
 * Output: one JSON object on stdout; exit 0 when the scenario could run (the verdict is the test's).
 * Build: cc -O2 -std=c99 -Ifirmware/include -Ifirmware/generated tests/hil/attack_vcan.c firmware/src/frac_e2e.c
 *        firmware/src/frac_aes.c firmware/src/frac_cmac.c firmware/src/frac_secoc.c firmware/keys/frac_secoc_dev_key.c
 */
#define _GNU_SOURCE
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "frac_can.h"
#include "frac_e2e.h"
#include "frac_secoc.h"

#define STATUS_MAX 512

static double g_period_s = 0.001; /* one sensor period of wall time: 1 ms / TIME_SCALE */

typedef struct {
    int fd;
    uint8_t counter[4];
    uint32_t k;            /* sensor period counter (the triangle's phase) */
    /* observations */
    uint32_t cmds;         /* ActuatorCmds received */
    uint32_t statuses;
    uint32_t masquerade_seen;
    uint32_t mode_last;
    uint32_t mode_reason_last;
    uint32_t degrade_seen[4]; /* bit r: DegradeXX == r seen */
    uint32_t verdict_seen;    /* bit v: TesterVerdict == v seen */
    uint32_t verdict_last;
    uint32_t passive_seen;
    uint32_t devkey_seen;
    uint64_t freshness_last;
    uint32_t e2e_seen[4];     /* bit e: E2eStatusXX == e seen */
    int32_t offset[4];        /* added to the plausible deflection (raw) */
    int track;                /* track the FL force steps of the ActuatorCmds */
    int32_t fl_last;
    uint32_t fl_valid;
    int32_t fl_max_step;      /* max |ForceFL(k) - ForceFL(k-1)| while tracking, N */
} bus;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static int open_bus(const char *ifname, bus *b)
{
    struct ifreq ifr;
    struct sockaddr_can addr;
    const int on = 1;
    memset(b, 0, sizeof *b);
    b->fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (b->fd < 0) {
        perror("attack_vcan: socket");
        return -1;
    }
    if (setsockopt(b->fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0) {
        perror("attack_vcan: CAN_RAW_FD_FRAMES");
        return -1;
    }
    memset(&ifr, 0, sizeof ifr);
    strncpy(ifr.ifr_name, ifname, IFNAMSIZ - 1);
    if (ioctl(b->fd, SIOCGIFINDEX, &ifr) < 0) {
        fprintf(stderr, "attack_vcan: no interface %s: %s\n", ifname, strerror(errno));
        return -1;
    }
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(b->fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        perror("attack_vcan: bind");
        return -1;
    }
    return 0;
}

static uint64_t le_bits(const uint8_t *d, unsigned start, unsigned len)
{
    uint64_t w = 0u;
    int i;
    for (i = 7; i >= 0; --i) {
        w = (w << 8) | d[(start / 64u) * 8u + (unsigned)i];
    }
    return (w >> (start % 64u)) & ((len >= 64u) ? ~UINT64_C(0) : ((UINT64_C(1) << len) - 1u));
}

static void observe(bus *b, const struct canfd_frame *f)
{
    if (f->can_id == FRAC_CAN_ACTUATOR_CMD_FRAME_ID) {
        uint64_t raw = le_bits(f->data, 12u, 13u);
        const int32_t fl = (int32_t)raw - ((raw & 0x1000u) ? 0x2000 : 0);
        ++b->cmds;
        if (b->track && b->fl_valid) {
            const int32_t step = (fl > b->fl_last) ? fl - b->fl_last : b->fl_last - fl;
            b->fl_max_step = (step > b->fl_max_step) ? step : b->fl_max_step;
        }
        b->fl_last = fl;
        b->fl_valid = 1u;
    } else if (f->can_id == FRAC_CAN_ECU_STATUS_FRAME_ID && f->len == FRAC_CAN_ECU_STATUS_LENGTH &&
               f->data[0] == frac_e2e_frame_crc(FRAC_CAN_ECU_STATUS_FRAME_ID, f->data, f->len)) {
        unsigned c;
        ++b->statuses;
        b->mode_last = (uint32_t)le_bits(f->data, 12u, 2u);
        b->passive_seen |= (b->mode_last == 0u);
        b->masquerade_seen += (uint32_t)le_bits(f->data, 14u, 1u);
        b->devkey_seen |= (uint32_t)le_bits(f->data, 15u, 1u);
        b->mode_reason_last = (uint32_t)le_bits(f->data, 56u, 2u);
        b->verdict_last = (uint32_t)le_bits(f->data, 60u, 4u);
        b->verdict_seen |= 1u << b->verdict_last;
        for (c = 0u; c < 4u; ++c) {
            b->e2e_seen[c] |= 1u << le_bits(f->data, 64u + 8u * c, 3u);
            b->degrade_seen[c] |= 1u << le_bits(f->data, 67u + 8u * c, 4u);
        }
        b->freshness_last = le_bits(f->data, 96u, 24u);
    }
}

/* Read and observe everything that arrives for `wait_s` (the whole time: callers pace the bus with it). */
static void drain(bus *b, double wait_s)
{
    const double end = now_s() + wait_s;
    for (;;) {
        struct pollfd p = { b->fd, POLLIN, 0 };
        const double left = end - now_s();
        struct timespec ts;
        struct canfd_frame f;
        if (left <= 0.0) {
            while (recv(b->fd, &f, sizeof f, MSG_DONTWAIT) > 0) {
                observe(b, &f);
            }
            return;
        }
        ts.tv_sec = (time_t)left;
        ts.tv_nsec = (long)((left - (double)ts.tv_sec) * 1e9);
        if (ppoll(&p, 1, &ts, NULL) > 0) {
            while (recv(b->fd, &f, sizeof f, MSG_DONTWAIT) > 0) {
                observe(b, &f);
            }
        }
    }
}

/* Observe until `cmds` ActuatorCmds have been seen or `max_s` passed (a loaded VM answers late, not never). */
static void drain_until_cmds(bus *b, uint32_t cmds, double max_s)
{
    const double end = now_s() + max_s;
    while (b->cmds < cmds && now_s() < end) {
        drain(b, 0.005);
    }
}

static void send_frame(bus *b, uint32_t id, const uint8_t *data, uint8_t len)
{
    struct canfd_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = id;
    f.len = len;
    f.flags = CANFD_BRS;
    memcpy(f.data, data, len);
    while (write(b->fd, &f, CANFD_MTU) != (ssize_t)CANFD_MTU) {
        if (errno != ENOBUFS && errno != EAGAIN) {
            perror("attack_vcan: write");
            exit(1);
        }
        drain(b, 0.0002); /* queue full: let the kernel drain, keep observing */
    }
}

static void put_le16(uint8_t *p, int32_t v)
{
    const uint16_t u = (uint16_t)(int16_t)v;
    p[0] = (uint8_t)(u & 0xFFu);
    p[1] = (uint8_t)(u >> 8);
}

/* One sealed sensor frame with the given raw signals. */
static void sensor_raw(bus *b, unsigned corner, uint8_t counter, int32_t defl, int32_t rate, int32_t acc)
{
    uint8_t d[8] = { 0 };
    d[1] = (uint8_t)(counter & 0x0Fu);
    put_le16(&d[2], defl);
    put_le16(&d[4], rate);
    put_le16(&d[6], acc);
    (void)frac_e2e_seal((uint16_t)(FRAC_CAN_SENSOR_FL_FRAME_ID + corner), d, 8u);
    send_frame(b, FRAC_CAN_SENSOR_FL_FRAME_ID + corner, d, 8u);
}

/* The corner's plausible deflection of period k (0.2 mm per ms, rate 0.2 m/s consistent). */
static int32_t plausible_defl(const bus *b, unsigned corner)
{
    const uint32_t phase = (b->k + 37u * corner) % 400u;
    const int32_t tri = (phase < 200u) ? (int32_t)phase : 400 - (int32_t)phase;
    return 40 * tri - 4000;
}

static int32_t plausible_rate(const bus *b, unsigned corner)
{
    return (((b->k + 37u * corner) % 400u) < 200u) ? 2000 : -2000;
}

static int32_t plausible_acc(const bus *b, unsigned corner)
{
    return (int32_t)((b->k * 7u + corner * 331u) % 2000u) - 1000;
}

/* The corner's plausible sample of period k, counter given. */
static void sensor(bus *b, unsigned corner, uint8_t counter)
{
    sensor_raw(b, corner, counter, plausible_defl(b, corner) + b->offset[corner], plausible_rate(b, corner),
               plausible_acc(b, corner));
}

static void sensor_set(bus *b)
{
    unsigned c;
    for (c = 0u; c < 4u; ++c) {
        sensor(b, c, b->counter[c]);
        b->counter[c] = (uint8_t)((b->counter[c] + 1u) & 0x0Fu);
    }
    ++b->k;
}

/* `n` periods of sensor sets, each >= 1 ms after the previous (a late one is never followed by a burst). */
static void periods(bus *b, unsigned n)
{
    unsigned i;
    for (i = 0u; i < n; ++i) {
        sensor_set(b);
        drain(b, g_period_s);
    }
}

static void print_common(const bus *b)
{
    printf("\"cmds\": %u, \"statuses\": %u, \"mode_last\": %u, \"mode_reason_last\": %u, \"passive_seen\": %u, "
           "\"masquerade_seen\": %u, \"devkey_seen\": %u, \"verdict_seen\": %u, \"freshness_last\": %llu, "
           "\"degrade_seen\": [%u, %u, %u, %u]",
           b->cmds, b->statuses, b->mode_last, b->mode_reason_last, b->passive_seen, b->masquerade_seen, b->devkey_seen,
           b->verdict_seen, (unsigned long long)b->freshness_last, b->degrade_seen[0], b->degrade_seen[1],
           b->degrade_seen[2], b->degrade_seen[3]);
}

static void scenario_rate(bus *b)
{
    double t0, t1, t2, t3;
    uint32_t cmds_a, cmds_flood, n;
    uint8_t d[8];
    periods(b, 20); /* warm-up */
    b->cmds = 0u;
    t0 = now_s();
    periods(b, 150);
    t1 = now_s();
    cmds_a = b->cmds;
    b->cmds = 0u;
    for (n = 0u; n < 1000u; ++n) { /* 1000 valid FL frames, counters continuing: a node racing the sensor */
        sensor(b, 0u, b->counter[0]);
        b->counter[0] = (uint8_t)((b->counter[0] + 1u) & 0x0Fu);
    }
    t2 = now_s();
    periods(b, 5); /* the genuine sensors go on: FL recovers only after FRAC_APP_RECOVERY_FRAMES good frames */
    t3 = now_s();
    cmds_flood = b->cmds;
    periods(b, 100);
    (void)d;
    printf("{\"scenario\": \"rate\", \"period_ms\": %.3f, \"phase_a_periods\": 150, \"phase_a_ms\": %.1f, "
           "\"cmds_a\": %u, \"flood_frames\": 1000, \"flood_ms\": %.2f, \"flood_window_ms\": %.2f, "
           "\"cmds_flood\": %u, ",
           1e3 * g_period_s, 1e3 * (t1 - t0), cmds_a, 1e3 * (t2 - t1), 1e3 * (t3 - t1), cmds_flood);
    print_common(b);
    printf("}\n");
}

/* An authenticated TesterCmd with the sender's next freshness; the MAC's first bytes in 11..15, CRC over 16. */
static void tester_frame(frac_secoc_tx *tx, uint8_t mode, uint8_t counter, uint8_t out[16])
{
    frac_secoc_authenticator a;
    unsigned i;
    memset(out, 0, 16u);
    out[1] = (uint8_t)((counter & 0x0Fu) | ((mode & 3u) << 4));
    if (frac_secoc_authenticate(tx, FRAC_CAN_TESTER_CMD_FRAME_ID, &out[1], 7u, &a) != FRAC_SECOC_OK) {
        fputs("attack_vcan: authenticate failed\n", stderr);
        exit(1);
    }
    for (i = 0u; i < 3u; ++i) {
        out[8u + i] = (uint8_t)(a.truncated_freshness >> (8u * i));
    }
    memcpy(&out[11], a.mac, 5u);
    (void)frac_e2e_seal(FRAC_CAN_TESTER_CMD_FRAME_ID, out, 16u);
}

static void scenario_tester(bus *b)
{
    static frac_secoc_key key;
    static frac_secoc_tx tx;
    const frac_secoc_config cfg = { 40u, 24u, 2048u, 1024u };
    const frac_secoc_store none = { NULL, NULL };
    uint8_t passive[16], fuzzy[16], forged[16], burst[16];
    uint32_t passive_after_cmd, passive_after_replay, passive_after_forgery, mode_after_burst, n;
    uint32_t mode_after[5], verdict_after[5];
    double burst_t0, burst_ms;
    if (frac_secoc_key_load(&key, &frac_secoc_dev_key) != FRAC_SECOC_OK ||
        frac_secoc_tx_init(&tx, &key, &cfg, none, 0u) != FRAC_SECOC_OK) {
        fputs("attack_vcan: key\n", stderr);
        exit(1);
    }
    periods(b, 30);
    tester_frame(&tx, 0u, 0u, passive);
    send_frame(b, FRAC_CAN_TESTER_CMD_FRAME_ID, passive, 16u);
    periods(b, 40);
    passive_after_cmd = (b->mode_last == 0u);
    mode_after[0] = b->mode_last;
    verdict_after[0] = b->verdict_last;
    tester_frame(&tx, 2u, 1u, fuzzy);
    send_frame(b, FRAC_CAN_TESTER_CMD_FRAME_ID, fuzzy, 16u);
    periods(b, 40);
    mode_after[1] = b->mode_last;
    verdict_after[1] = b->verdict_last;
    send_frame(b, FRAC_CAN_TESTER_CMD_FRAME_ID, passive, 16u); /* a recorded PASSIVE: stale */
    periods(b, 40);
    passive_after_replay = (b->mode_last == 0u);
    mode_after[2] = b->mode_last;
    verdict_after[2] = b->verdict_last;
    tester_frame(&tx, 0u, 2u, forged);
    forged[13] ^= 0x10u; /* one MAC bit: a forgery */
    (void)frac_e2e_seal(FRAC_CAN_TESTER_CMD_FRAME_ID, forged, 16u);
    send_frame(b, FRAC_CAN_TESTER_CMD_FRAME_ID, forged, 16u);
    periods(b, 40);
    passive_after_forgery = (b->mode_last == 0u);
    mode_after[3] = b->mode_last;
    verdict_after[3] = b->verdict_last;
    burst_t0 = now_s();
    for (n = 0u; n < 100u; ++n) { /* 100 authentic commands back to back (us apart): one is verified */
        tester_frame(&tx, (uint8_t)((n % 2u) ? 0u : 2u), (uint8_t)n, burst);
        send_frame(b, FRAC_CAN_TESTER_CMD_FRAME_ID, burst, 16u);
    }
    burst_ms = 1e3 * (now_s() - burst_t0); /* a loaded VM may stretch the burst past the minimum gap */
    periods(b, 40);
    mode_after_burst = b->mode_last;
    mode_after[4] = b->mode_last;
    verdict_after[4] = b->verdict_last;
    printf("{\"scenario\": \"tester\", \"passive_after_cmd\": %u, \"passive_after_replay\": %u, "
           "\"passive_after_forgery\": %u, \"mode_after_burst\": %u, \"mode_after\": [%u, %u, %u, %u, %u], "
           "\"verdict_after\": [%u, %u, %u, %u, %u], \"burst_ms\": %.2f, ",
           passive_after_cmd, passive_after_replay, passive_after_forgery, mode_after_burst, mode_after[0],
           mode_after[1], mode_after[2], mode_after[3], mode_after[4], verdict_after[0], verdict_after[1],
           verdict_after[2], verdict_after[3], verdict_after[4], burst_ms);
    print_common(b);
    printf("}\n");
}

static void scenario_masquerade(bus *b)
{
    unsigned n;
    periods(b, 30);
    for (n = 0u; n < 20u; ++n) {
        uint8_t d[8] = { 0 };
        d[1] = (uint8_t)(n & 0x0Fu);
        (void)frac_e2e_seal(FRAC_CAN_ACTUATOR_CMD_FRAME_ID, d, 8u);
        send_frame(b, FRAC_CAN_ACTUATOR_CMD_FRAME_ID, d, 8u);
        periods(b, 1);
    }
    periods(b, 30);
    printf("{\"scenario\": \"masquerade\", \"sent\": 20, ");
    print_common(b);
    printf("}\n");
}

static void scenario_overflow(bus *b)
{
    unsigned n;
    periods(b, 10);
    for (n = 0u; n < 20000u; ++n) { /* unrelated-looking but passing frac-ecu's filter: sensor frames */
        sensor(b, n % 4u, (uint8_t)n);
    }
    periods(b, 50);
    printf("{\"scenario\": \"overflow\", \"sent\": 20000, ");
    print_common(b);
    printf("}\n");
}

static void scenario_sensor(bus *b)
{
    unsigned i;
    int32_t forced_step, forced_end;
    periods(b, 50); /* start-up ramp */
    for (i = 0u; i < 10u; ++i) { /* a forged FL frame (0.3 mm off, the right counter) just before the genuine one */
        sensor_raw(b, 0u, b->counter[0], plausible_defl(b, 0u) + 60, plausible_rate(b, 0u), plausible_acc(b, 0u));
        periods(b, 1);
    }
    periods(b, 150); /* FL recovers: 10 good frames, then the ramp up */
    b->track = 1;
    for (i = 0u; i < 60u; ++i) { /* +-0.16 m every period on FL, rate 0: implausible */
        const int32_t defl = (i % 2u) ? -32000 : 32000;
        unsigned c;
        sensor_raw(b, 0u, b->counter[0], defl, 0, plausible_acc(b, 0u));
        for (c = 1u; c < 4u; ++c) {
            sensor(b, c, b->counter[c]);
        }
        for (c = 0u; c < 4u; ++c) {
            b->counter[c] = (uint8_t)((b->counter[c] + 1u) & 0x0Fu);
        }
        ++b->k;
        drain(b, g_period_s);
    }
    forced_step = b->fl_max_step;
    forced_end = b->fl_last;
    b->track = 0;
    periods(b, 20);
    printf("{\"scenario\": \"sensor\", \"fl_max_step_implausible\": %d, \"fl_force_end_implausible\": %d, "
           "\"e2e_seen\": [%u, %u, %u, %u], ",
           (int)forced_step, (int)forced_end, b->e2e_seen[0], b->e2e_seen[1], b->e2e_seen[2], b->e2e_seen[3]);
    print_common(b);
    printf("}\n");
}

static void scenario_virtual(bus *b)
{
    unsigned k, n;
    uint32_t cmds_per_tick_ok = 1u, cmds_before, cmds_flood;
    uint8_t clk_counter = 0u;
    for (k = 0u; k < 50u; ++k) {
        uint8_t d[8] = { 0 };
        const uint32_t t = (k + 1u) * 1000u;
        cmds_before = b->cmds;
        sensor_set(b);
        drain(b, 0.002);
        if (b->cmds != cmds_before) {
            cmds_per_tick_ok = 0u; /* a sensor frame ran a step */
        }
        d[1] = (uint8_t)(clk_counter++ & 0x0Fu);
        d[4] = (uint8_t)(t & 0xFFu);
        d[5] = (uint8_t)((t >> 8) & 0xFFu);
        d[6] = (uint8_t)((t >> 16) & 0xFFu);
        d[7] = (uint8_t)(t >> 24);
        (void)frac_e2e_seal(FRAC_CAN_TEST_CLOCK_FRAME_ID, d, 8u);
        send_frame(b, FRAC_CAN_TEST_CLOCK_FRAME_ID, d, 8u);
        drain_until_cmds(b, cmds_before + 1u, 5.0); /* its command, however late the VM lets it come */
        drain(b, 0.02);                             /* and a second one, if the ECU sent two */
        if (b->cmds != cmds_before + 1u) {
            cmds_per_tick_ok = 0u;
        }
    }
    cmds_before = b->cmds;
    for (n = 0u; n < 1000u; ++n) {
        sensor(b, 0u, b->counter[0]);
        b->counter[0] = (uint8_t)((b->counter[0] + 1u) & 0x0Fu);
    }
    drain(b, 0.2);
    cmds_flood = b->cmds - cmds_before;
    printf("{\"scenario\": \"virtual\", \"ticks\": 50, \"one_cmd_per_tick\": %u, \"cmds_flood\": %u, ",
           cmds_per_tick_ok, cmds_flood);
    print_common(b);
    printf("}\n");
}

int main(int argc, char **argv)
{
    bus b;
    if (argc != 3 && argc != 4) {
        fputs("usage: attack_vcan IFACE rate|tester|masquerade|sensor|overflow|virtual [TIME_SCALE]\n", stderr);
        return 2;
    }
    if (argc == 4) {
        const double scale = atof(argv[3]);
        if (!(scale >= 0.1 && scale <= 10.0)) {
            fputs("attack_vcan: TIME_SCALE must be in [0.1, 10]\n", stderr);
            return 2;
        }
        g_period_s = 0.001 / scale;
    }
    if (open_bus(argv[1], &b) != 0) {
        return 1;
    }
    if (strcmp(argv[2], "rate") == 0) {
        scenario_rate(&b);
    } else if (strcmp(argv[2], "tester") == 0) {
        scenario_tester(&b);
    } else if (strcmp(argv[2], "masquerade") == 0) {
        scenario_masquerade(&b);
    } else if (strcmp(argv[2], "overflow") == 0) {
        scenario_overflow(&b);
    } else if (strcmp(argv[2], "sensor") == 0) {
        scenario_sensor(&b);
    } else if (strcmp(argv[2], "virtual") == 0) {
        scenario_virtual(&b);
    } else {
        fprintf(stderr, "attack_vcan: unknown scenario %s\n", argv[2]);
        return 2;
    }
    fflush(stdout);
    close(b.fd);
    return 0;
}
