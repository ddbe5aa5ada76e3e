/**
 * @file frac_ecu_main.c
 * @brief frac-ecu: the FRAC ECU application as a Linux process on SocketCAN.
 *
 * All logic is in the portable application (firmware/src/frac_app.c); this
 * file only parses arguments, owns the socket (frac_socketcan.c), reads the
 * monotonic clock, schedules (poll() in lockstep mode, clock_nanosleep with
 * absolute deadlines in --timer mode), reopens a lost interface with backoff
 * and prints the counters on SIGINT/SIGTERM. See docs/ecu.md.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <inttypes.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "frac_app.h"
#include "frac_calibration.h"
#include "frac_socketcan.h"

#define CONTROL_PERIOD_NS 1000000LL /* 1 kHz, docs/can-contract.md */
#define REOPEN_MIN_MS 10LL
#define REOPEN_MAX_MS 1000LL
#define EXIT_USAGE 2

static volatile sig_atomic_t g_signal; /* the one piece of global state: set by the handler */

static void on_signal(int sig)
{
    g_signal = sig;
}

typedef struct {
    const char *channel;
    int timer;
    int quiet;
} options;

static void usage(FILE *out)
{
    fputs("usage: frac-ecu --channel IFACE [--timer] [--quiet]\n"
          "\n"
          "The FRAC active-suspension ECU on a SocketCAN CAN FD interface (dbc/frac.dbc).\n"
          "Receives SensorFL..RR (0x110..0x113) and TesterCmd (0x200); sends ActuatorCmd (0x100)\n"
          "every control step and EcuStatus/EcuRhoHat/EcuRhoHatD (0x300..0x302) every 10th step.\n"
          "\n"
          "  --channel IFACE  CAN FD interface (MTU 72), e.g. vcan0 (required)\n"
          "  --timer          timer-driven: one step every 1 ms (absolute deadlines, CLOCK_MONOTONIC)\n"
          "                   with the latest samples; default: lockstep, one step per complete\n"
          "                   set of sensor frames (deterministic for simulations)\n"
          "  --quiet          print only errors and the counters at exit\n"
          "  --help           this text\n"
          "\n"
          "SIGINT/SIGTERM: stop, print every counter, exit 0. Exit 2: usage error, or the\n"
          "interface does not exist / is not CAN FD / the kernel has no SocketCAN.\n"
          "A lost interface (down, deleted) is reopened with backoff (10 ms .. 1 s).\n",
          out);
}

static int parse_args(int argc, char **argv, options *o)
{
    int i;
    memset(o, 0, sizeof *o);
    for (i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--channel") == 0 && i + 1 < argc) {
            o->channel = argv[++i];
        } else if (strncmp(argv[i], "--channel=", 10) == 0) {
            o->channel = argv[i] + 10;
        } else if (strcmp(argv[i], "--timer") == 0) {
            o->timer = 1;
        } else if (strcmp(argv[i], "--quiet") == 0) {
            o->quiet = 1;
        } else if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage(stdout);
            exit(0);
        } else {
            fprintf(stderr, "frac-ecu: unknown or incomplete argument '%s' (see --help)\n", argv[i]);
            return -1;
        }
    }
    if (o->channel == NULL || o->channel[0] == '\0') {
        fputs("frac-ecu: --channel IFACE is required (see --help)\n", stderr);
        return -1;
    }
    if (strlen(o->channel) >= 16u) {
        fprintf(stderr, "frac-ecu: interface name '%s' is longer than 15 characters\n", o->channel);
        return -1;
    }
    return 0;
}

static int64_t mono_ns(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

/* The app's clock: free-running microseconds, wrapping at 2^32 (frac_port.h). */
static uint32_t app_now_us(void)
{
    return (uint32_t)((uint64_t)mono_ns() / 1000u);
}

static struct timespec ts_of(int64_t ns)
{
    struct timespec ts;
    ts.tv_sec = (time_t)(ns / 1000000000LL);
    ts.tv_nsec = (long)(ns % 1000000000LL);
    return ts;
}

static void print_counters(const frac_app *app, const frac_sc *sc, uint64_t deadline_misses)
{
    const frac_app_counters *c = frac_app_get_counters(app);
    const frac_sc_counters *p = &sc->counters;
#define APP_COUNTER(name) printf("frac-ecu: app.%s=%" PRIu32 "\n", #name, c->name)
#define PORT_COUNTER(name) printf("frac-ecu: port.%s=%" PRIu64 "\n", #name, p->name)
    APP_COUNTER(rx_frames);
    APP_COUNTER(rx_accepted);
    APP_COUNTER(invalid_argument);
    APP_COUNTER(error_frame);
    APP_COUNTER(unknown_id);
    APP_COUNTER(remote);
    APP_COUNTER(not_fd);
    APP_COUNTER(wrong_length);
    APP_COUNTER(bad_crc);
    APP_COUNTER(counter_repeated);
    APP_COUNTER(counter_jump);
    APP_COUNTER(lost_frames);
    APP_COUNTER(sensor_fault);
    APP_COUNTER(out_of_range);
    APP_COUNTER(timeout);
    APP_COUNTER(corner_faults);
    APP_COUNTER(corner_recoveries);
    APP_COUNTER(held_samples);
    APP_COUNTER(faulted_outputs);
    APP_COUNTER(overrun_steps);
    APP_COUNTER(tester_commands);
    APP_COUNTER(mode_changes);
    APP_COUNTER(adaptation_resets);
    APP_COUNTER(ticks_ignored);
    APP_COUNTER(tx_frames);
    APP_COUNTER(tx_failed);
    printf("frac-ecu: app.cycle_counter=%" PRIu32 "\n", frac_app_cycle_counter(app));
    PORT_COUNTER(rx_frames);
    PORT_COUNTER(rx_bad_size);
    PORT_COUNTER(tx_frames);
    PORT_COUNTER(tx_no_buffer);
    PORT_COUNTER(tx_down);
    PORT_COUNTER(tx_errors);
    PORT_COUNTER(link_lost);
    PORT_COUNTER(reopen_attempts);
    PORT_COUNTER(reopened);
    printf("frac-ecu: port.deadline_misses=%" PRIu64 "\n", deadline_misses);
#undef APP_COUNTER
#undef PORT_COUNTER
    fflush(stdout);
}

/* Read every pending frame into the app. */
static void drain(frac_app *app, frac_sc *sc)
{
    int burst;
    for (burst = 0; burst < 256; ++burst) { /* bounded: the control loop keeps running under a flood */
        frac_can_frame f;
        const frac_sc_result r = frac_sc_read(sc, &f);
        if (r == FRAC_SC_OK) {
            frac_app_on_frame(app, &f, app_now_us());
        } else if (r == FRAC_SC_BAD_SIZE) {
            continue;
        } else {
            return;
        }
    }
}

int main(int argc, char **argv)
{
    static frac_app app; /* static storage: not on the stack */
    options opt;
    frac_sc sc;
    frac_port port;
    struct sigaction sa;
    frac_sc_result r;
    int64_t reopen_at = 0, reopen_delay_ms = REOPEN_MIN_MS, deadline;
    uint64_t deadline_misses = 0u;
    const int64_t t_start = mono_ns();

    if (parse_args(argc, argv, &opt) != 0) {
        return EXIT_USAGE;
    }
    setvbuf(stdout, NULL, _IOLBF, 0);

    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0; /* no SA_RESTART: poll/clock_nanosleep return EINTR */
    (void)sigaction(SIGINT, &sa, NULL);
    (void)sigaction(SIGTERM, &sa, NULL);

    frac_sc_init(&sc, opt.channel);
    r = frac_sc_open(&sc);
    if (r == FRAC_SC_NO_INTERFACE || r == FRAC_SC_NOT_FD || r == FRAC_SC_NO_SOCKETCAN) {
        fprintf(stderr, "frac-ecu: %s: %s\n", opt.channel, frac_sc_describe(r));
        return EXIT_USAGE;
    }
    if (r != FRAC_SC_OK) {
        fprintf(stderr, "frac-ecu: %s: %s (%s); retrying\n", opt.channel, frac_sc_describe(r),
                strerror(sc.last_errno));
        reopen_at = mono_ns() + REOPEN_MIN_MS * 1000000LL;
    }

    port.ctx = &sc;
    port.send = frac_sc_send;
    if (!frac_app_init(&app, &frac_default_params, &port, opt.timer ? FRAC_APP_TIMER : FRAC_APP_LOCKSTEP)) {
        fputs("frac-ecu: the control law refused the default calibration\n", stderr);
        return 1;
    }
    if (!opt.quiet) {
        fprintf(stderr, "frac-ecu: %s, %s mode, law FRAC_FUZZY; rx 0x110..0x113, 0x200; SIGTERM to stop\n",
                opt.channel, opt.timer ? "timer (1 ms)" : "lockstep");
    }

    deadline = mono_ns() + CONTROL_PERIOD_NS;
    while (g_signal == 0) {
        /* --- link supervision: reopen with exponential backoff ------------ */
        if (sc.fd >= 0 && sc.link_lost) {
            if (!opt.quiet) {
                fprintf(stderr, "frac-ecu: %s: link lost (%s); reopening\n", opt.channel,
                        sc.link_errno ? strerror(sc.link_errno) : "poll: hang-up");
            }
            frac_sc_close(&sc);
            reopen_delay_ms = REOPEN_MIN_MS;
            reopen_at = mono_ns() + reopen_delay_ms * 1000000LL;
        }
        if (sc.fd < 0 && mono_ns() >= reopen_at) {
            ++sc.counters.reopen_attempts;
            if (frac_sc_open(&sc) == FRAC_SC_OK) {
                ++sc.counters.reopened;
                reopen_delay_ms = REOPEN_MIN_MS;
                if (!opt.quiet) {
                    fprintf(stderr, "frac-ecu: %s: reopened\n", opt.channel);
                }
            } else {
                reopen_delay_ms = (reopen_delay_ms * 2 > REOPEN_MAX_MS) ? REOPEN_MAX_MS : reopen_delay_ms * 2;
                reopen_at = mono_ns() + reopen_delay_ms * 1000000LL;
            }
        }

        if (!opt.timer) {
            /* --- lockstep: wake on a frame, or every 1 ms for the timeouts --- */
            if (sc.fd >= 0) {
                struct pollfd pfd;
                pfd.fd = sc.fd;
                pfd.events = POLLIN;
                pfd.revents = 0;
                if (poll(&pfd, 1, 1) > 0) {
                    if (pfd.revents & (POLLERR | POLLHUP | POLLNVAL)) {
                        frac_can_frame f;
                        (void)frac_sc_read(&sc, &f); /* collects the socket error (ENETDOWN) */
                        if (!sc.link_lost && (pfd.revents & (POLLHUP | POLLNVAL))) {
                            sc.link_lost = 1;
                            sc.link_errno = 0;
                            ++sc.counters.link_lost;
                        }
                    }
                    drain(&app, &sc);
                }
            } else {
                const struct timespec ms = ts_of(CONTROL_PERIOD_NS);
                (void)nanosleep(&ms, NULL);
            }
            frac_app_poll(&app, app_now_us());
        } else {
            /* --- timer: absolute deadlines at the control period -------------- */
            const struct timespec ts = ts_of(deadline);
            int64_t now;
            if (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
                continue; /* signal: the loop condition decides */
            }
            if (sc.fd >= 0) {
                drain(&app, &sc);
            }
            (void)frac_app_tick(&app, app_now_us());
            deadline += CONTROL_PERIOD_NS;
            now = mono_ns();
            if (now > deadline) { /* a whole period late: skip, re-anchor */
                ++deadline_misses;
                deadline = now + CONTROL_PERIOD_NS;
            }
        }
    }

    if (!opt.quiet) {
        fprintf(stderr, "frac-ecu: %s after %.3f s\n", g_signal == SIGINT ? "SIGINT" : "SIGTERM",
                (double)(mono_ns() - t_start) / 1e9);
    }
    print_counters(&app, &sc, deadline_misses);
    frac_sc_close(&sc);
    return 0;
}
