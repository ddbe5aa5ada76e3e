/**
 * @file frac_ecu_main.c
 * @brief frac-ecu: the FRAC ECU application as a Linux process on SocketCAN.
 *
 * All logic is in the portable application (firmware/src/frac_app.c); this file only parses
 * arguments, owns the socket (frac_socketcan.c), reads the monotonic clock, schedules, reopens a
 * lost interface with backoff, keeps the TesterCmd freshness reservation in a file and prints the
 * counters on SIGINT/SIGTERM. See docs/ecu.md, section 5.
 *
 * Production (default): the ECU's own periodic tick. clock_nanosleep-free loop: poll() the socket
 * until the next absolute deadline (CLOCK_MONOTONIC, 1 ms apart), every frame to
 * frac_app_on_frame with the kernel's receive time, and at each deadline frac_app_tick. No frame
 * can make it step faster or slower.
 *
 * --test-virtual-clock (TEST ONLY, off by default): the clock is the HIL bench's. Each TestClock
 * frame (dbc/frac.dbc, ID 0x7F0) runs frac_app_tick at its TimeUs; every other frame is stamped
 * with the TimeUs of the last one (0 at start). Anyone who can send TestClock then sets the step
 * rate: never on a vehicle bus.
 *
 * XCP on CAN FD (docs/xcp.md section 11.7), on unless --no-xcp: requests on XcpRequest go to the
 * binding (frac_ecu_xcp_on_frame) before the application sees any frame, and after every control
 * step that ran the binding samples its measurements and DAQ lists (frac_ecu_xcp_step_done); its
 * responses and DTOs leave on the same socket. Calibration and DAQ are locked behind the seed & key
 * of --xcp-key-file / FRAC_XCP_KEY; without a key only reading works. --cal-store FILE is the
 * emulated NVM of the calibration page (frac_cal_store.c): written on STORE_CAL_REQ, loaded at
 * power-on only if valid.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <inttypes.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <time.h>

#include "frac_app.h"
#include "frac_cal_store.h"
#include "frac_calibration.h"
#include "frac_can.h"
#include "frac_e2e.h"
#include "frac_ecu_xcp.h"
#include "frac_secoc.h"
#include "frac_socketcan.h"

/* One control step per ActuatorCmd cycle time (1 ms, dbc/frac.dbc). */
#define CONTROL_PERIOD_NS ((int64_t)FRAC_CAN_ACTUATOR_CMD_CYCLE_TIME_MS * 1000000LL)
#define REOPEN_MIN_MS 10LL
#define REOPEN_MAX_MS 1000LL
#define EXIT_USAGE 2
#define MAX_DRAIN 256 /* frames per wake-up: the control loop keeps running under a flood */
#define XCP_KEY_ENV "FRAC_XCP_KEY" /* the same variable as `frac xcp` reads (host/frac/xcp/client.py) */

static volatile sig_atomic_t g_signal; /* the one piece of global state: set by the handler */

static void on_signal(int sig)
{
    g_signal = sig;
}

typedef struct {
    const char *channel;
    const char *freshness_store;
    int virtual_clock;
    int quiet;
    int rcvbuf;
    double time_scale; /* TEST ONLY: the ECU's clock runs at this rate of wall time (1: production) */
    int scaled;        /* --test-time-scale given */
    int no_xcp;
    const char *xcp_key_file;
    const char *cal_store;
} options;

/* The port's run-time state: the socket, its reopen schedule, the deadline, the virtual clock. */
typedef struct {
    frac_sc sc;
    int64_t reopen_at;       /* CLOCK_MONOTONIC ns of the next reopen attempt (while sc.fd < 0) */
    int64_t reopen_delay_ms; /* backoff, REOPEN_MIN_MS .. REOPEN_MAX_MS */
    int64_t deadline;        /* production: absolute deadline of the next step */
    int64_t period_ns;       /* wall time between steps: CONTROL_PERIOD_NS / time_scale */
    int64_t t0_us;           /* CLOCK_MONOTONIC at start: the app clock counts from here */
    double time_scale;       /* --test-time-scale (scaled != 0); production: unscaled */
    int scaled;
    uint64_t deadline_misses;
    uint32_t virtual_now_us; /* test mode: TimeUs of the last TestClock frame */
    uint64_t test_clock_frames;
    uint64_t test_clock_bad;
    uint64_t freshness_writes;
    uint64_t freshness_write_failures;
    frac_ecu_xcp *xcp;       /* NULL with --no-xcp */
    const char *cal_store;   /* --cal-store FILE, or NULL */
    uint64_t cal_store_loaded;   /* 1: the stored page was loaded at power-on */
    uint64_t cal_store_refused;  /* 1: a stored page was there and refused (or unreadable) */
    uint64_t cal_store_writes;
    uint64_t cal_store_write_failures;
} ecu_port;

static void usage(FILE *out)
{
    fputs("usage: frac-ecu --channel IFACE [--test-virtual-clock | --test-time-scale S] [--freshness-store FILE]\n"
          "                [--no-xcp | --xcp-key-file FILE] [--cal-store FILE] [--rcvbuf BYTES] [--quiet]\n"
          "\n"
          "The FRAC active-suspension ECU on a SocketCAN CAN FD interface (dbc/frac.dbc).\n",
          out);
    fprintf(out,
            "Receives SensorFL..RR (0x%03X..0x%03X) and the authenticated TesterCmd (0x%03X), supervises its own\n"
            "transmit IDs (masquerade); sends ActuatorCmd (0x%03X) every control step (%u ms) and\n"
            "EcuStatus/EcuRhoHat/EcuRhoHatD (0x%03X..0x%03X) every %uth step.\n",
            (unsigned)FRAC_CAN_SENSOR_FL_FRAME_ID, (unsigned)FRAC_CAN_SENSOR_RR_FRAME_ID,
            (unsigned)FRAC_CAN_TESTER_CMD_FRAME_ID, (unsigned)FRAC_CAN_ACTUATOR_CMD_FRAME_ID,
            (unsigned)FRAC_CAN_ACTUATOR_CMD_CYCLE_TIME_MS, (unsigned)FRAC_CAN_ECU_STATUS_FRAME_ID,
            (unsigned)FRAC_CAN_ECU_RHO_HAT_D_FRAME_ID, (unsigned)FRAC_APP_STATUS_EVERY);
    fputs("\n"
          "  --channel IFACE          CAN FD interface (MTU 72), e.g. vcan0 (required)\n"
          "  --test-virtual-clock     TEST ONLY, off by default: run one control step per TestClock frame\n"
          "                           (0x7F0) of a HIL bench at its TimeUs, instead of the ECU's own 1 ms tick\n"
          "                           (CLOCK_MONOTONIC deadlines). Deterministic at any simulation speed; lets\n"
          "                           any node set the step rate: never on a vehicle bus\n"
          "  --test-time-scale S      TEST ONLY, default 1: the ECU's own clock runs at S times wall time\n"
          "                           (0.1 <= S <= 10; a step every 1 ms / S of wall time, frames stamped on the\n"
          "                           same scaled clock): slow-motion real-time runs of a HIL bench\n"
          "  --freshness-store FILE   keep the TesterCmd freshness reservation in FILE (written ahead, fsync'd,\n"
          "                           renamed), so that no command accepted before a restart is accepted again;\n"
          "                           default: none (a bench; docs/security.md)\n"
          "  --xcp-key-file FILE      XCP calibration key (32 hex digits, the file `frac xcp --key-file` reads;\n"
          "                           default: the environment variable FRAC_XCP_KEY). XCP on CAN FD is on\n"
          "                           (XcpRequest 0x6F0 / XcpResponse 0x6F1, docs/xcp.md): with the key a tool\n"
          "                           unlocks calibration and DAQ by seed & key; without one it can only read\n"
          "                           (CONNECT, UPLOAD, SHORT_UPLOAD), nobody can unlock\n"
          "  --no-xcp                 no XCP slave: XcpRequest frames are not even received\n"
          "  --cal-store FILE         emulated NVM of the calibration page: STORE_CAL_REQ writes the working page\n"
          "                           to FILE (temporary file, fsync'd, renamed); at start a stored page is used\n"
          "                           only if valid (format, parameter version, CRC-32, every value within its\n"
          "                           A2L limits), else the built-in reference, said on stderr and counted\n"
          "                           (port.cal_store_refused). Default: none (STORE_CAL_REQ is refused)\n"
          "  --rcvbuf BYTES           socket receive buffer (SO_RCVBUF; default: the kernel's); small values\n"
          "                           make queue drops (counted: port.rx_queue_dropped) easy to provoke in tests\n"
          "  --timer                  accepted for compatibility: the ECU's own tick is the default\n"
          "  --quiet                  print only errors and the counters at exit\n"
          "  --help                   this text\n"
          "\n"
          "TesterCmd is verified with the public DEVELOPMENT key (firmware/keys/): this binary is for\n"
          "benches and HIL tests; EcuStatus.DevelopmentKey says so on the bus.\n"
          "SIGINT/SIGTERM: stop, print every counter, exit 0. Exit 2: usage error, or the interface\n"
          "does not exist / is not CAN FD / the kernel has no SocketCAN, or the freshness store is\n"
          "unreadable, or the XCP key is not 32 hex digits. A lost interface (down, deleted) is reopened with backoff (10 ms .. 1 s).\n",
          out);
}

static int parse_int(const char *text, int *out)
{
    char *end = NULL;
    long v;
    errno = 0;
    v = strtol(text, &end, 10);
    if (errno != 0 || end == text || *end != '\0' || v <= 0 || v > 64L * 1024L * 1024L) {
        return -1;
    }
    *out = (int)v;
    return 0;
}

static int parse_args(int argc, char **argv, options *o)
{
    int i;
    memset(o, 0, sizeof *o);
    o->time_scale = 1.0;
    for (i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--channel") == 0 && i + 1 < argc) {
            o->channel = argv[++i];
        } else if (strncmp(argv[i], "--channel=", 10) == 0) {
            o->channel = argv[i] + 10;
        } else if (strcmp(argv[i], "--freshness-store") == 0 && i + 1 < argc) {
            o->freshness_store = argv[++i];
        } else if (strcmp(argv[i], "--xcp-key-file") == 0 && i + 1 < argc) {
            o->xcp_key_file = argv[++i];
        } else if (strcmp(argv[i], "--cal-store") == 0 && i + 1 < argc) {
            o->cal_store = argv[++i];
        } else if (strcmp(argv[i], "--no-xcp") == 0) {
            o->no_xcp = 1;
        } else if (strcmp(argv[i], "--rcvbuf") == 0 && i + 1 < argc) {
            if (parse_int(argv[++i], &o->rcvbuf) != 0) {
                fprintf(stderr, "frac-ecu: --rcvbuf wants a positive number of bytes, not '%s'\n", argv[i]);
                return -1;
            }
        } else if (strcmp(argv[i], "--test-time-scale") == 0 && i + 1 < argc) {
            char *end = NULL;
            const char *text = argv[++i];
            errno = 0;
            o->time_scale = strtod(text, &end);
            o->scaled = 1;
            if (errno != 0 || end == text || *end != '\0' || !(o->time_scale >= 0.1 && o->time_scale <= 10.0)) {
                fprintf(stderr, "frac-ecu: --test-time-scale wants a number in [0.1, 10], not '%s'\n", text);
                return -1;
            }
        } else if (strcmp(argv[i], "--test-virtual-clock") == 0) {
            o->virtual_clock = 1;
        } else if (strcmp(argv[i], "--timer") == 0) {
            /* the default since the ECU owns its time base */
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
    if (o->virtual_clock && o->scaled) {
        fputs("frac-ecu: --test-virtual-clock and --test-time-scale exclude each other\n", stderr);
        return -1;
    }
    if (o->no_xcp && (o->xcp_key_file != NULL || o->cal_store != NULL)) {
        fputs("frac-ecu: --no-xcp excludes --xcp-key-file and --cal-store\n", stderr);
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

/* The app's clock: free-running microseconds since start, wrapping at 2^32 (frac_port.h); scaled in tests. */
static uint32_t app_us(const ecu_port *port, int64_t mono_us)
{
    int64_t us = mono_us - port->t0_us;
    if (port->scaled) {
        us = (int64_t)((double)us * port->time_scale);
    }
    return (uint32_t)((uint64_t)us & 0xFFFFFFFFu);
}

/* ---- the TesterCmd freshness reservation in a file (frac_secoc_store.persist) ---------------- */

typedef struct {
    const char *path;
    ecu_port *port;
} freshness_file;

static int freshness_read(const char *path, uint64_t *value)
{
    FILE *f = fopen(path, "r");
    unsigned long long v = 0u;
    int ok;
    if (f == NULL) {
        return (errno == ENOENT) ? 0 : -1; /* no file yet: a fresh key, 0 */
    }
    ok = fscanf(f, "%llu", &v) == 1;
    (void)fclose(f);
    if (!ok) {
        return -1;
    }
    *value = (uint64_t)v;
    return 0;
}

/* Write-ahead: the new reservation in PATH.tmp, flushed, then renamed over PATH (atomic on POSIX). */
static int freshness_persist(void *ctx, uint64_t reserved)
{
    freshness_file *ff = (freshness_file *)ctx;
    char tmp[4096];
    FILE *f;
    int ok;
    if (snprintf(tmp, sizeof tmp, "%s.tmp", ff->path) >= (int)sizeof tmp) {
        ++ff->port->freshness_write_failures;
        return -1;
    }
    f = fopen(tmp, "w");
    if (f == NULL) {
        ++ff->port->freshness_write_failures;
        return -1;
    }
    ok = fprintf(f, "%llu\n", (unsigned long long)reserved) > 0 && fflush(f) == 0;
    ok = (fclose(f) == 0) && ok && rename(tmp, ff->path) == 0;
    if (!ok) {
        ++ff->port->freshness_write_failures;
        return -1;
    }
    ++ff->port->freshness_writes;
    return 0;
}

/* ---- XCP: the calibration key, the power-on nonce, the stored page -------------------------- */

static int hex_digit(int c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    return -1;
}

/* 32 hex digits, whitespace anywhere and one leading 0x allowed (as `frac xcp`'s parse_key): 0 or -1. */
static int parse_xcp_key(const char *text, uint8_t key[FRAC_ECU_XCP_KEY_BYTES])
{
    char digits[2u * FRAC_ECU_XCP_KEY_BYTES + 3u];
    size_t n = 0u;
    size_t i;
    const char *d = digits;
    for (; *text != '\0'; ++text) {
        if (*text == ' ' || *text == '\t' || *text == '\n' || *text == '\r') {
            continue;
        }
        if (n + 1u >= sizeof digits) {
            return -1;
        }
        digits[n++] = *text;
    }
    digits[n] = '\0';
    if (n >= 2u && digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X')) {
        d += 2;
        n -= 2u;
    }
    if (n != 2u * FRAC_ECU_XCP_KEY_BYTES) {
        return -1;
    }
    for (i = 0u; i < FRAC_ECU_XCP_KEY_BYTES; ++i) {
        const int hi = hex_digit(d[2u * i]);
        const int lo = hex_digit(d[2u * i + 1u]);
        if (hi < 0 || lo < 0) {
            return -1;
        }
        key[i] = (uint8_t)(hi * 16 + lo);
    }
    return 0;
}

/* The calibration key: --xcp-key-file, else FRAC_XCP_KEY; 1 = have one, 0 = none, -1 = unusable (said). */
static int load_xcp_key(const options *o, uint8_t key[FRAC_ECU_XCP_KEY_BYTES])
{
    char text[256];
    const char *env = getenv(XCP_KEY_ENV);
    if (o->xcp_key_file != NULL) {
        FILE *f = fopen(o->xcp_key_file, "r");
        size_t n;
        if (f == NULL) {
            fprintf(stderr, "frac-ecu: %s: cannot read the XCP key file (%s)\n", o->xcp_key_file, strerror(errno));
            return -1;
        }
        int bad;
        n = fread(text, 1u, sizeof text - 1u, f);
        bad = ferror(f) || (n == sizeof text - 1u && fgetc(f) != EOF); /* read error, or too long */
        (void)fclose(f);
        text[n] = '\0';
        bad = bad || parse_xcp_key(text, key) != 0;
        memset(text, 0, sizeof text);
        if (bad) {
            fprintf(stderr, "frac-ecu: %s: the XCP key must be 32 hex digits (16 bytes)\n", o->xcp_key_file);
            return -1;
        }
        return 1;
    }
    if (env != NULL && env[0] != '\0') {
        if (parse_xcp_key(env, key) != 0) {
            fprintf(stderr, "frac-ecu: %s: the XCP key must be 32 hex digits (16 bytes)\n", XCP_KEY_ENV);
            return -1;
        }
        return 1;
    }
    return 0;
}

/* n bytes of the kernel's entropy (the seeds' boot nonce; the unknowable key without a key): 0 or -1. */
static int entropy(uint8_t *out, size_t n)
{
    size_t got = 0u;
    while (got < n) {
        const ssize_t r = getrandom(out + got, n - got, 0);
        if (r < 0) {
            if (errno == EINTR) {
                continue;
            }
            return -1;
        }
        got += (size_t)r;
    }
    return 0;
}

/* STORE_CAL_REQ pending: write the working page to --cal-store, then tell the slave it is done. */
static void service_cal_store(ecu_port *port)
{
    if (port->xcp == NULL || !frac_ecu_xcp_store_pending(port->xcp)) {
        return;
    }
    if (frac_cal_store_write(port->cal_store, port->xcp) == 0) {
        ++port->cal_store_writes;
    } else {
        ++port->cal_store_write_failures;
        fprintf(stderr, "frac-ecu: %s: STORE_CAL_REQ: cannot write the calibration page (%s); the old one stays\n",
                port->cal_store, strerror(errno));
    }
    frac_ecu_xcp_store_done(port->xcp); /* XCP has no failure answer to a store: counted and said above */
}

/* Every counter, one "frac-ecu: app.NAME=VALUE" / "port.NAME=VALUE" line each (the harness parses them). */
static void print_counters(const frac_app *app, const ecu_port *port)
{
#define PRINT_XCP_COUNTER(name, meaning) printf("frac-ecu: xcp.xcp_%s=%" PRIu32 "\n", #name, x->name);
#define PRINT_BINDING_COUNTER(name, meaning) printf("frac-ecu: xcp.%s=%" PRIu32 "\n", #name, b->name);
    const frac_app_counters *c = frac_app_get_counters(app);
    const frac_sc_counters *p = &port->sc.counters;
#define PRINT_APP_COUNTER(name, rejection, meaning) printf("frac-ecu: app.%s=%" PRIu32 "\n", #name, c->name);
#define PRINT_PORT_COUNTER(name, meaning) printf("frac-ecu: port.%s=%" PRIu64 "\n", #name, p->name);
    FRAC_APP_COUNTERS(PRINT_APP_COUNTER)
    printf("frac-ecu: app.cycle_counter=%" PRIu32 "\n", frac_app_cycle_counter(app));
    printf("frac-ecu: app.tester_freshness=%" PRIu64 "\n", frac_app_tester_freshness(app));
    FRAC_SC_COUNTERS(PRINT_PORT_COUNTER)
    printf("frac-ecu: port.deadline_misses=%" PRIu64 "\n", port->deadline_misses);
    printf("frac-ecu: port.test_clock_frames=%" PRIu64 "\n", port->test_clock_frames);
    printf("frac-ecu: port.test_clock_bad=%" PRIu64 "\n", port->test_clock_bad);
    printf("frac-ecu: port.freshness_writes=%" PRIu64 "\n", port->freshness_writes);
    printf("frac-ecu: port.freshness_write_failures=%" PRIu64 "\n", port->freshness_write_failures);
    printf("frac-ecu: port.cal_store_loaded=%" PRIu64 "\n", port->cal_store_loaded);
    printf("frac-ecu: port.cal_store_refused=%" PRIu64 "\n", port->cal_store_refused);
    printf("frac-ecu: port.cal_store_writes=%" PRIu64 "\n", port->cal_store_writes);
    printf("frac-ecu: port.cal_store_write_failures=%" PRIu64 "\n", port->cal_store_write_failures);
    if (port->xcp != NULL) { /* the same names as the in-process ECU's InProcessXcp.counters() */
        const frac_xcp_counters *x = frac_xcp_get_counters(&port->xcp->xcp);
        const frac_ecu_xcp_counters *b = frac_ecu_xcp_counters_get(port->xcp);
        FRAC_XCP_COUNTERS(PRINT_XCP_COUNTER)
        FRAC_ECU_XCP_COUNTERS(PRINT_BINDING_COUNTER)
    }
#undef PRINT_XCP_COUNTER
#undef PRINT_BINDING_COUNTER
#undef PRINT_APP_COUNTER
#undef PRINT_PORT_COUNTER
    fflush(stdout);
}

/* Test mode: a TestClock frame runs one step at its TimeUs. Returns 1 if the frame was one. */
static int handle_test_clock(frac_app *app, ecu_port *port, const frac_can_frame *f)
{
    struct frac_can_test_clock_t m;
    if (f->id != FRAC_CAN_TEST_CLOCK_FRAME_ID || (f->flags & (FRAC_CAN_FLAG_EXT | FRAC_CAN_FLAG_ERR |
                                                              FRAC_CAN_FLAG_RTR)) != 0u) {
        return 0;
    }
    if ((f->flags & FRAC_CAN_FLAG_FD) == 0u || f->len != FRAC_CAN_TEST_CLOCK_LENGTH ||
        frac_e2e_frame_crc((uint16_t)f->id, f->data, f->len) != f->data[0] ||
        frac_can_test_clock_unpack(&m, f->data, f->len) != 0) {
        ++port->test_clock_bad;
        return 1;
    }
    ++port->test_clock_frames;
    port->virtual_now_us = m.time_us;
    if (frac_app_tick(app, m.time_us) && port->xcp != NULL) {
        frac_ecu_xcp_step_done(port->xcp, m.time_us); /* the step's measurements and DAQ event */
    }
    return 1;
}

/* Read every pending frame (bounded) into the app. */
static void drain(frac_app *app, ecu_port *port, int virtual_clock)
{
    int burst;
    for (burst = 0; burst < MAX_DRAIN; ++burst) {
        frac_can_frame f;
        int64_t rx_us = 0;
        const frac_sc_result r = frac_sc_read(&port->sc, &f, &rx_us);
        if (r == FRAC_SC_BAD_SIZE) {
            continue;
        }
        if (r != FRAC_SC_OK) {
            return;
        }
        {
            const uint32_t now_us = virtual_clock ? port->virtual_now_us : app_us(port, rx_us);
            if (port->xcp != NULL && frac_ecu_xcp_on_frame(port->xcp, &f, now_us)) {
                continue; /* XCP's, answered on the socket; never the application's rx table */
            }
            if (!virtual_clock || !handle_test_clock(app, port, &f)) {
                frac_app_on_frame(app, &f, now_us);
            }
        }
    }
}

/* SIGINT/SIGTERM set g_signal; no SA_RESTART, so poll returns EINTR. */
static void install_signal_handlers(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    (void)sigaction(SIGINT, &sa, NULL);
    (void)sigaction(SIGTERM, &sa, NULL);
}

/* First open of the interface: 0, or EXIT_USAGE for the errors no retry can fix (others: retry later). */
static int open_interface(ecu_port *port, const options *opt)
{
    uint32_t ids[FRAC_SC_MAX_FILTERS];
    uint32_t n = 0u;
    frac_sc_result r;
    while (n < FRAC_APP_RX_MESSAGES && n < FRAC_SC_MAX_FILTERS) {
        ids[n] = frac_app_rx_id(n); /* the application's rx table: one source for the filters */
        ++n;
    }
    if (opt->virtual_clock && n < FRAC_SC_MAX_FILTERS) {
        ids[n++] = FRAC_CAN_TEST_CLOCK_FRAME_ID;
    }
    if (!opt->no_xcp && n < FRAC_SC_MAX_FILTERS) {
        ids[n++] = FRAC_CAN_XCP_REQUEST_FRAME_ID;
    }
    frac_sc_init(&port->sc, opt->channel, ids, n);
    port->sc.rcvbuf = opt->rcvbuf;
    port->reopen_at = 0;
    port->reopen_delay_ms = REOPEN_MIN_MS;
    port->deadline_misses = 0u;
    r = frac_sc_open(&port->sc);
    if (r == FRAC_SC_NO_INTERFACE || r == FRAC_SC_NOT_FD || r == FRAC_SC_NO_SOCKETCAN) {
        fprintf(stderr, "frac-ecu: %s: %s\n", opt->channel, frac_sc_describe(r));
        return EXIT_USAGE;
    }
    if (r != FRAC_SC_OK) {
        fprintf(stderr, "frac-ecu: %s: %s (%s); retrying\n", opt->channel, frac_sc_describe(r),
                strerror(port->sc.last_errno));
        port->reopen_at = mono_ns() + REOPEN_MIN_MS * 1000000LL;
    }
    return 0;
}

/* Link supervision: close a lost socket, reopen with exponential backoff (10 ms .. 1 s). */
static void supervise_link(ecu_port *port, const options *opt)
{
    frac_sc *sc = &port->sc;
    if (sc->fd >= 0 && sc->link_lost) {
        if (!opt->quiet) {
            fprintf(stderr, "frac-ecu: %s: link lost (%s); reopening\n", opt->channel,
                    sc->link_errno ? strerror(sc->link_errno) : "poll: hang-up");
        }
        frac_sc_close(sc);
        port->reopen_delay_ms = REOPEN_MIN_MS;
        port->reopen_at = mono_ns() + port->reopen_delay_ms * 1000000LL;
    }
    if (sc->fd < 0 && mono_ns() >= port->reopen_at) {
        ++sc->counters.reopen_attempts;
        if (frac_sc_open(sc) == FRAC_SC_OK) {
            ++sc->counters.reopened;
            port->reopen_delay_ms = REOPEN_MIN_MS;
            if (!opt->quiet) {
                fprintf(stderr, "frac-ecu: %s: reopened\n", opt->channel);
            }
        } else {
            port->reopen_delay_ms = (port->reopen_delay_ms * 2 > REOPEN_MAX_MS) ? REOPEN_MAX_MS
                                                                                : port->reopen_delay_ms * 2;
            port->reopen_at = mono_ns() + port->reopen_delay_ms * 1000000LL;
        }
    }
}

/* Wait for frames until `until_ns` (or a signal); read them. */
static void wait_and_drain(frac_app *app, ecu_port *port, int64_t until_ns, int virtual_clock)
{
    frac_sc *sc = &port->sc;
    const int64_t left_ns = until_ns - mono_ns();
    const int timeout_ms = (left_ns <= 0) ? 0 : (int)((left_ns + 999999LL) / 1000000LL);
    if (sc->fd < 0) {
        if (left_ns > 0) {
            struct timespec ts;
            ts.tv_sec = (time_t)(left_ns / 1000000000LL);
            ts.tv_nsec = (long)(left_ns % 1000000000LL);
            (void)nanosleep(&ts, NULL);
        }
        return;
    }
    {
        struct pollfd pfd;
        pfd.fd = sc->fd;
        pfd.events = POLLIN;
        pfd.revents = 0;
        if (poll(&pfd, 1, timeout_ms) > 0) {
            if (pfd.revents & (POLLERR | POLLHUP | POLLNVAL)) {
                frac_can_frame f;
                (void)frac_sc_read(sc, &f, NULL); /* collects the socket error (ENETDOWN) */
                if (!sc->link_lost && (pfd.revents & (POLLHUP | POLLNVAL))) {
                    sc->link_lost = 1;
                    sc->link_errno = 0;
                    ++sc->counters.link_lost;
                }
            }
            drain(app, port, virtual_clock);
        }
    }
}

/* Production: frames as they come until the deadline, then the step; a whole period late re-anchors. */
static void production_iteration(frac_app *app, ecu_port *port)
{
    int64_t now;
    wait_and_drain(app, port, port->deadline, 0);
    now = mono_ns();
    if (now < port->deadline) {
        return; /* woke for frames (or a signal): not yet time for the step */
    }
    {
        const uint32_t now_us = app_us(port, now / 1000);
        if (frac_app_tick(app, now_us) && port->xcp != NULL) {
            frac_ecu_xcp_step_done(port->xcp, now_us); /* after the step, never inside it */
        }
    }
    port->deadline += port->period_ns;
    if (now > port->deadline) {
        ++port->deadline_misses;
        port->deadline = now + port->period_ns;
    }
}

/* Test mode: frames and TestClock steps as they come; timeouts run on the virtual clock only. */
static void virtual_clock_iteration(frac_app *app, ecu_port *port)
{
    wait_and_drain(app, port, mono_ns() + 100LL * 1000000LL, 1);
}

int main(int argc, char **argv)
{
    static frac_app app;   /* static storage: not on the stack */
    static ecu_port port;
    static frac_ecu_xcp xcp;
    options opt;
    uint8_t xcp_key[FRAC_ECU_XCP_KEY_BYTES];
    uint8_t xcp_nonce[FRAC_ECU_XCP_SEED_BYTES];
    int have_key = 0;
    char store_msg[4200];
    frac_port app_port;
    frac_app_security security;
    freshness_file store_file;
    const int64_t t_start = mono_ns();
    int rc;

    if (parse_args(argc, argv, &opt) != 0) {
        return EXIT_USAGE;
    }
    if (!opt.no_xcp) {
        have_key = load_xcp_key(&opt, xcp_key);
        if (have_key < 0) {
            return EXIT_USAGE;
        }
        /* without a key: a random one nobody knows, so nothing can be unlocked (reading still works) */
        if ((have_key == 0 && entropy(xcp_key, sizeof xcp_key) != 0) || entropy(xcp_nonce, sizeof xcp_nonce) != 0) {
            fprintf(stderr, "frac-ecu: no entropy for the XCP seeds (getrandom: %s)\n", strerror(errno));
            return 1;
        }
    }
    setvbuf(stdout, NULL, _IOLBF, 0);
    install_signal_handlers();
    memset(&security, 0, sizeof security);
    security.key_slot = &frac_secoc_dev_key;
    security.allow_development_key = true;
    if (opt.freshness_store != NULL) {
        if (freshness_read(opt.freshness_store, &security.restored_freshness) != 0) {
            fprintf(stderr, "frac-ecu: %s: cannot read the freshness store (%s)\n", opt.freshness_store,
                    strerror(errno ? errno : EINVAL));
            return EXIT_USAGE;
        }
        store_file.path = opt.freshness_store;
        store_file.port = &port;
        security.store.ctx = &store_file;
        security.store.persist = freshness_persist;
    }
    rc = open_interface(&port, &opt);
    if (rc != 0) {
        return rc;
    }
    app_port.ctx = &port.sc;
    app_port.send = frac_sc_send;
    if (!frac_app_init(&app, &frac_default_params, &app_port, &security)) {
        fputs("frac-ecu: the control law refused the default calibration\n", stderr);
        return 1;
    }
    if (!opt.no_xcp) {
        if (!frac_ecu_xcp_init(&xcp, &app, &frac_default_params, &app_port, xcp_key, xcp_nonce)) {
            fputs("frac-ecu: the XCP binding refused to start\n", stderr);
            return 1;
        }
        memset(xcp_key, 0, sizeof xcp_key); /* expanded inside the binding; no second copy */
        port.xcp = &xcp;
        port.cal_store = opt.cal_store;
        if (opt.cal_store == NULL) {
            frac_ecu_xcp_disable_store(&xcp); /* no NVM: STORE_CAL_REQ is refused, not silently forgotten */
        } else {
            const frac_cal_store_result r = frac_cal_store_load(opt.cal_store, &xcp, store_msg, sizeof store_msg);
            port.cal_store_loaded = (r == FRAC_CAL_STORE_LOADED) ? 1u : 0u;
            port.cal_store_refused = (r == FRAC_CAL_STORE_REFUSED || r == FRAC_CAL_STORE_UNREADABLE) ? 1u : 0u;
            if (port.cal_store_refused != 0u || !opt.quiet) {
                fprintf(stderr, "frac-ecu: %s\n", store_msg);
            }
        }
    }
    if (!opt.quiet) {
        char timing[64];
        if (opt.virtual_clock) {
            (void)snprintf(timing, sizeof timing, "TEST virtual-clock (one step per TestClock frame)");
        } else if (opt.scaled) {
            (void)snprintf(timing, sizeof timing, "TEST time-scaled timer (clock x%g of wall time)", opt.time_scale);
        } else {
            (void)snprintf(timing, sizeof timing, "timer (own 1 ms tick)");
        }
        char xcp_text[96];
        if (opt.no_xcp) {
            (void)snprintf(xcp_text, sizeof xcp_text, "XCP off");
        } else {
            (void)snprintf(xcp_text, sizeof xcp_text, "XCP 0x%03X/0x%03X %s",
                           (unsigned)FRAC_CAN_XCP_REQUEST_FRAME_ID, (unsigned)FRAC_CAN_XCP_RESPONSE_FRAME_ID,
                           have_key ? "(calibration key loaded)" : "(no key: read-only)");
        }
        fprintf(stderr, "frac-ecu: %s, %s mode, law FRAC_FUZZY; rx 0x%03X..0x%03X, 0x%03X; DEVELOPMENT key; %s; "
                        "SIGTERM to stop\n",
                opt.channel, timing,
                (unsigned)FRAC_CAN_SENSOR_FL_FRAME_ID, (unsigned)FRAC_CAN_SENSOR_RR_FRAME_ID,
                (unsigned)FRAC_CAN_TESTER_CMD_FRAME_ID, xcp_text);
    }

    port.time_scale = opt.time_scale;
    port.scaled = opt.scaled;
    port.period_ns = (int64_t)((double)CONTROL_PERIOD_NS / opt.time_scale);
    port.t0_us = mono_ns() / 1000 - 1000000; /* the app clock starts at 1 s: no frame stamped before 0 */
    port.deadline = mono_ns() + port.period_ns;
    while (g_signal == 0) {
        supervise_link(&port, &opt);
        if (opt.virtual_clock) {
            virtual_clock_iteration(&app, &port);
        } else {
            production_iteration(&app, &port);
        }
        service_cal_store(&port);
    }

    if (!opt.quiet) {
        fprintf(stderr, "frac-ecu: %s after %.3f s\n", g_signal == SIGINT ? "SIGINT" : "SIGTERM",
                (double)(mono_ns() - t_start) / 1e9);
    }
    print_counters(&app, &port);
    frac_sc_close(&port.sc);
    return 0;
}
