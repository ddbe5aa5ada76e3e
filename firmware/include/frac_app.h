/**
 * @file frac_app.h
 * @brief The FRAC ECU application: CAN receive checks, rate supervision, plausibility, corner
 *        fault handling, authenticated tester commands, the ECU's own control tick, the output
 *        stage (slew limit, ramps) and the ECU's transmit frames, around the law.
 *
 * Portable C99: no OS header, no heap, no float, no global mutable state. All state lives in a
 * caller-owned frac_app; the platform (frame transmission) is injected through frac_port
 * (frac_port.h) and the monotonic time is the `now_us` argument of every entry point.
 * docs/ecu.md is the specification, docs/can-contract.md the frames, docs/security.md the
 * threat model.
 *
 * Time base: the control step runs ONLY from frac_app_tick(), called by the port's periodic
 * timer (SysTick / a timer interrupt on an MCU, clock_nanosleep deadlines in frac-ecu) once per
 * control period; it uses the newest accepted sample of each corner, checked for age. No received
 * frame ever runs a step. A test bench may drive the same entry point from a virtual clock
 * (frac-ecu --test-virtual-clock, the harness's in-process ECU): the application cannot tell.
 *
 * Receive path (frac_app_on_frame): every frame goes through ONE check loop driven by a const
 * table (k_rx_checks in frac_app.c: id, length, kind, minimum inter-arrival, timeout, counter
 * window, leaky-bucket limit, reserved-bit mask, handler), then the message's handler (sensor
 * content and plausibility; SecOC verification of TesterCmd). The first failing check is counted
 * in its counter of FRAC_APP_COUNTERS and the frame goes no further.
 *
 * Call frac_app_on_frame, frac_app_poll and frac_app_tick from one execution context (or with the
 * others masked): they share the frac_app.
 */
#ifndef FRAC_APP_H
#define FRAC_APP_H

#include <stdbool.h>
#include <stdint.h>

#include "frac_can.h"
#include "frac_e2e.h"
#include "frac_law.h"
#include "frac_output.h"
#include "frac_port.h"
#include "frac_secoc.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------ */
/* Rows of the rx table                                                      */
/* ------------------------------------------------------------------------ */

/** Slot of TesterCmd in the rx table and frac_app.rx (the sensor of corner c is slot c). */
#define FRAC_APP_RX_TESTER FRAC_N_CORNERS
/** Frames the ECU sends: ActuatorCmd, EcuStatus, EcuRhoHat, EcuRhoHatD. */
#define FRAC_APP_TX_MESSAGES 4u
/** First slot of the ECU's own transmit IDs (masquerade supervision), after TesterCmd. */
#define FRAC_APP_RX_OWN_FIRST (FRAC_APP_RX_TESTER + 1u)
/** Received IDs supervised by the rx table: 4 sensor frames, TesterCmd, the 4 own transmit IDs. */
#define FRAC_APP_RX_MESSAGES (FRAC_APP_RX_OWN_FIRST + FRAC_APP_TX_MESSAGES)

/* ------------------------------------------------------------------------ */
/* Documented limits (docs/ecu.md gives each its reason and measured margin)  */
/* ------------------------------------------------------------------------ */

/** Sensor timeout: no E2E-valid frame for more than 3 x 1000 us of the caller's clock. */
#define FRAC_APP_SENSOR_TIMEOUT_PERIODS 3u
/** Largest counter advance of a sensor frame still accepted (2..3 = 1..2 frames lost, counted). */
#define FRAC_APP_SENSOR_MAX_DELTA 3u
/** Leaky bucket of bad frames per message: + FRAC_APP_BAD_UP per rejected frame ... */
#define FRAC_APP_BAD_UP 2u
/** ... - FRAC_APP_BAD_DOWN per accepted frame (floor 0) ... */
#define FRAC_APP_BAD_DOWN 1u
/** ... the corner faults when the level reaches FRAC_APP_BAD_LIMIT (the level never exceeds it). */
#define FRAC_APP_BAD_LIMIT 8u
/** A faulted corner recovers after this many consecutive good frames (law state of the corner reset). */
#define FRAC_APP_RECOVERY_FRAMES 10u
/**
 * Minimum inter-arrival of every supervised message = its DBC period (cycle time, or the minimum
 * gap of a spontaneous message) x NUM / DEN = 0.6 periods: a genuine stream may jitter by 0.4
 * periods, and a third frame inside one period is always closer than 0.6 to one of its neighbours.
 */
#define FRAC_APP_MIN_GAP_NUM 3u
#define FRAC_APP_MIN_GAP_DEN 5u
/** Plausibility: largest change between consecutive samples, DBC raw units per period of counter advance. */
#define FRAC_APP_PLAUS_STEP_DEFLECTION 1000 /**< 5 mm per ms = twice the 2.5 m/s deflection-rate range */
#define FRAC_APP_PLAUS_STEP_RATE 10000      /**< 1 m/s per ms = 1000 m/s^2 deflection acceleration */
#define FRAC_APP_PLAUS_STEP_VELOCITY 1000   /**< 0.1 m/s per ms = 100 m/s^2 body-side acceleration */
/** Plausibility: |deflection change - mean reported rate x time| <= TOLERANCE + |prediction| / 4 (deflection LSB). */
#define FRAC_APP_PLAUS_RATE_TOLERANCE 100
/** A sample counts as moving when its deflection changed by at least this (raw, 0.1 m/s at 1 kHz) ... */
#define FRAC_APP_STUCK_MOVE 20
/** ... a corner is stuck when its three values stayed bit-identical over this many control steps in which
 *  another controlled corner was moving. */
#define FRAC_APP_STUCK_STEPS 25u
/** TesterCmd: consecutive frames with a bad MAC that lock the command out ... */
#define FRAC_APP_TESTER_LOCKOUT_FAILURES 8u
/** ... for this long (caller's clock); during the lockout every TesterCmd is refused unverified. */
#define FRAC_APP_TESTER_LOCKOUT_US 1000000u
/** TesterCmd SecOC parameters (docs/security.md 1.3): truncated MAC and freshness bits, window, reserve. */
#define FRAC_APP_TESTER_MAC_BITS 40u
#define FRAC_APP_TESTER_FV_BITS 24u
#define FRAC_APP_TESTER_WINDOW 2048u
#define FRAC_APP_TESTER_RESERVE 1024u
/** TesterCmd bytes: the authentic payload (bytes 1..7, after the CRC), the freshness and MAC fields. */
#define FRAC_APP_TESTER_AUTH_FIRST 1u
#define FRAC_APP_TESTER_AUTH_BYTES 7u
#define FRAC_APP_TESTER_MAC_FIRST 11u
/**
 * Status frames (EcuStatus, EcuRhoHat, EcuRhoHatD) after every FRAC_APP_STATUS_EVERY-th control
 * step: their DBC cycle time over the control step's (ActuatorCmd's), 10 ms / 1 ms = 10.
 */
#define FRAC_APP_STATUS_EVERY (FRAC_CAN_ECU_STATUS_CYCLE_TIME_MS / FRAC_CAN_ACTUATOR_CMD_CYCLE_TIME_MS)
FRAC_STATIC_ASSERT(FRAC_CAN_ECU_STATUS_CYCLE_TIME_MS % FRAC_CAN_ACTUATOR_CMD_CYCLE_TIME_MS == 0u &&
                       FRAC_CAN_ECU_RHO_HAT_CYCLE_TIME_MS == FRAC_CAN_ECU_STATUS_CYCLE_TIME_MS &&
                       FRAC_CAN_ECU_RHO_HAT_D_CYCLE_TIME_MS == FRAC_CAN_ECU_STATUS_CYCLE_TIME_MS,
                   status_frames_every_whole_number_of_steps);

/* ------------------------------------------------------------------------ */
/* States and reasons (raw values of the EcuStatus value tables)              */
/* ------------------------------------------------------------------------ */

/** Health of one corner's input. */
typedef enum {
    FRAC_APP_CORNER_INIT = 0, /**< no good frame yet since start: 0 N */
    FRAC_APP_CORNER_OK = 1,   /**< controlled with its newest accepted sample */
    FRAC_APP_CORNER_FAULT = 2 /**< ramps to 0 N, law not stepped; needs FRAC_APP_RECOVERY_FRAMES good frames */
} frac_app_corner_state;

/** Why a corner is not controlled (EcuStatus.Degrade*): the DBC value table's raw values. */
typedef enum {
    FRAC_APP_FAULT_NONE = 0,
    FRAC_APP_FAULT_TIMEOUT = 1,      /**< no E2E-valid frame for FRAC_APP_SENSOR_TIMEOUT_PERIODS periods, fewer than
                                          that many refused (silence); more refused: the refusal's reason */
    FRAC_APP_FAULT_SENSOR = 2,       /**< frame with SensorFault = 1 */
    FRAC_APP_FAULT_OUT_OF_RANGE = 3, /**< raw value outside the DBC's declared [min, max] */
    FRAC_APP_FAULT_BAD_FRAMES = 4,   /**< leaky bucket reached FRAC_APP_BAD_LIMIT through transport/E2E failures */
    FRAC_APP_FAULT_TOO_FAST = 5,     /**< ... through frames closer than the minimum inter-arrival */
    FRAC_APP_FAULT_IMPLAUSIBLE = 6,  /**< ... through implausible samples (step or rate consistency) */
    FRAC_APP_FAULT_STUCK = 7,        /**< the three values stuck while other corners moved */
    FRAC_APP_FAULT_NOT_STARTED = 8   /**< INIT: no good frame since start */
} frac_app_fault_reason;
FRAC_STATIC_ASSERT(FRAC_APP_FAULT_STUCK == FRAC_CAN_ECU_STATUS_DEGRADE_FL_STUCK_CHOICE &&
                       FRAC_APP_FAULT_NOT_STARTED == FRAC_CAN_ECU_STATUS_DEGRADE_FL_NOT_STARTED_CHOICE &&
                       FRAC_APP_FAULT_TOO_FAST == FRAC_CAN_ECU_STATUS_DEGRADE_FL_TOO_FAST_CHOICE,
                   fault_reasons_are_the_dbc_value_table);

/** E2E check status of a corner per control step, in the AUTOSAR sense (EcuStatus.E2eStatus*); larger = worse. */
typedef enum {
    FRAC_APP_E2E_VALID = 0,          /**< a new frame passed CRC and counter (possibly after lost frames) */
    FRAC_APP_E2E_NO_NEW_DATA = 1,    /**< no frame of the corner since the previous step */
    FRAC_APP_E2E_REPEATED = 2,       /**< a frame repeated the previous counter */
    FRAC_APP_E2E_WRONG_SEQUENCE = 3, /**< a frame's counter jumped by more than FRAC_APP_SENSOR_MAX_DELTA */
    FRAC_APP_E2E_ERROR = 4,          /**< a frame failed CRC, length, format or reserved bits */
    FRAC_APP_E2E_NOT_AVAILABLE = 5   /**< the corner is timed out or was never heard of */
} frac_app_e2e_status;
FRAC_STATIC_ASSERT(FRAC_APP_E2E_NOT_AVAILABLE == FRAC_CAN_ECU_STATUS_E2E_STATUS_FL_NOT_AVAILABLE_CHOICE &&
                       FRAC_APP_E2E_REPEATED == FRAC_CAN_ECU_STATUS_E2E_STATUS_FL_REPEATED_CHOICE,
                   e2e_status_is_the_dbc_value_table);

/** Verdict on a TesterCmd (EcuStatus.TesterVerdict): the DBC value table's raw values. */
typedef enum {
    FRAC_APP_TESTER_NONE = 0,
    FRAC_APP_TESTER_ACCEPTED = 1,
    FRAC_APP_TESTER_BAD_FRAME = 2,    /**< remote, classic CAN or wrong length */
    FRAC_APP_TESTER_TOO_FAST = 3,     /**< closer than the minimum inter-arrival to the previous TesterCmd */
    FRAC_APP_TESTER_RESERVED_BITS = 4,
    FRAC_APP_TESTER_BAD_CRC = 5,
    FRAC_APP_TESTER_LOCKED_OUT = 6,
    FRAC_APP_TESTER_NO_KEY = 7,
    FRAC_APP_TESTER_BAD_MAC = 8,
    FRAC_APP_TESTER_REPLAY = 9,
    FRAC_APP_TESTER_STALE = 10,
    FRAC_APP_TESTER_OUT_OF_WINDOW = 11,
    FRAC_APP_TESTER_PERSIST_FAILED = 12
} frac_app_tester_verdict;
FRAC_STATIC_ASSERT(FRAC_APP_TESTER_PERSIST_FAILED == FRAC_CAN_ECU_STATUS_TESTER_VERDICT_PERSIST_FAILED_CHOICE &&
                       FRAC_APP_TESTER_BAD_MAC == FRAC_CAN_ECU_STATUS_TESTER_VERDICT_BAD_MAC_CHOICE,
                   tester_verdicts_are_the_dbc_value_table);

/** Why the mode is what it is (EcuStatus.ModeReason). */
typedef enum {
    FRAC_APP_MODE_POWER_ON = 0, /**< FRAC_MODE_FUZZY, the default at init */
    FRAC_APP_MODE_TESTER = 1    /**< set by an authenticated TesterCmd */
} frac_app_mode_reason;

/* ------------------------------------------------------------------------ */
/* Counters                                                                  */
/* ------------------------------------------------------------------------ */

/**
 * Everything the application counted: FRAC_APP_COUNTERS(X) calls X(name, rejection, meaning) once
 * per counter, in the order of the struct, the status dump of frac-ecu and the in-process ECU's
 * export (one list, three uses). Each counter saturates at UINT32_MAX. `rejection` is 1 for the
 * counters of rejected frames: every frame handed to frac_app_on_frame is counted in exactly one
 * of them or in rx_accepted (the first failing check wins, in the order listed).
 */
#define FRAC_APP_COUNTERS(X)                                                                               \
    X(rx_frames, 0, "frames handed to frac_app_on_frame (incl. NULL)")                                     \
    X(rx_accepted, 0, "frames that passed every check and reached their effect")                           \
    X(invalid_argument, 1, "NULL frame pointers")                                                          \
    X(error_frame, 1, "FRAC_CAN_FLAG_ERR frames")                                                          \
    X(unknown_id, 1, "ID not in the rx table, or a 29-bit ID")                                             \
    X(masquerade, 1, "frames on one of the ECU's own transmit IDs (not sent by this ECU)")                 \
    X(remote, 1, "RTR frames on a known ID")                                                               \
    X(not_fd, 1, "classic CAN frames on a known ID")                                                       \
    X(wrong_length, 1, "payload length != the DBC length")                                                 \
    X(too_fast, 1, "frames closer than the minimum inter-arrival to the previous frame of the ID")         \
    X(bad_crc, 1, "CRC8H2F mismatch")                                                                      \
    X(reserved_bits, 1, "a bit no DBC signal uses was set")                                                \
    X(counter_repeated, 1, "sensor counter unchanged (stale or duplicated frame)")                         \
    X(counter_jump, 1, "sensor counter advanced by more than FRAC_APP_SENSOR_MAX_DELTA")                   \
    X(sensor_fault, 1, "E2E-valid sensor frames with SensorFault = 1")                                     \
    X(out_of_range, 1, "E2E-valid sensor frames with a raw value beyond the DBC bounds")                   \
    X(implausible_step, 1, "sensor samples that moved further than physically possible since the last")    \
    X(implausible_rate, 1, "sensor samples whose deflection change contradicts their deflection rate")     \
    X(tester_locked_out, 1, "TesterCmd refused unverified during a lockout")                               \
    X(tester_no_key, 1, "TesterCmd refused: no usable key")                                                \
    X(tester_bad_mac, 1, "TesterCmd with a MAC that does not verify (forged, corrupt, other key)")         \
    X(tester_replay, 1, "authentic TesterCmd with the freshness of the last accepted one")                 \
    X(tester_stale, 1, "authentic TesterCmd older than the last accepted one")                             \
    X(tester_out_of_window, 1, "authentic TesterCmd more than the window ahead (tester must resync)")       \
    X(tester_persist_failed, 1, "authentic, fresh TesterCmd whose freshness reservation could not be stored") \
    X(lost_frames, 0, "frames missing according to accepted counter advances of 2..3")                    \
    X(timeout, 0, "sensor timeouts (one per silence, not per poll)")                                       \
    X(stuck, 0, "corners faulted because their sensor stuck while others moved")                           \
    X(corner_faults, 0, "transitions of a corner into FRAC_APP_CORNER_FAULT")                              \
    X(corner_recoveries, 0, "transitions FAULT -> OK")                                                     \
    X(held_samples, 0, "corner steps that reused the previous sample (no new frame)")                      \
    X(suspect_samples, 0, "new samples not used because a frame of the corner came too fast")              \
    X(faulted_outputs, 0, "corner steps without the law (INIT or FAULT): the force ramps to or stays at 0 N") \
    X(ramp_steps, 0, "corner steps with a ramp running")                                                   \
    X(slew_limited, 0, "corner steps in which the slew limit cut the law's force change")                  \
    X(tester_commands, 0, "authenticated TesterCmd frames acted on")                                       \
    X(mode_changes, 0, "TesterCmd ModeRequest 0..2 applied")                                               \
    X(adaptation_resets, 0, "TesterCmd ResetAdaptation = 1 applied")                                       \
    X(tester_lockouts, 0, "TesterCmd lockouts started")                                                    \
    X(ticks, 0, "control steps run by frac_app_tick")                                                      \
    X(tx_frames, 0, "frames accepted by frac_port.send")                                                   \
    X(tx_failed, 0, "frames frac_port.send refused")

#define FRAC_APP_COUNTER_FIELD(name, rejection, meaning) uint32_t name;
/** The counters of FRAC_APP_COUNTERS, one uint32_t each. */
typedef struct {
    FRAC_APP_COUNTERS(FRAC_APP_COUNTER_FIELD)
} frac_app_counters;
#undef FRAC_APP_COUNTER_FIELD

/* ------------------------------------------------------------------------ */
/* State                                                                     */
/* ------------------------------------------------------------------------ */

/** One sensor sample in DBC raw units (Deflection 5 um, rates 0.1 mm/s). */
typedef struct {
    int16_t deflection;
    int16_t deflection_rate;
    int16_t velocity;
} frac_app_sample;

/** Receive supervision of one message (indexed like the rx table). */
typedef struct {
    frac_e2e_rx_state e2e;    /**< counter state of frac_e2e_check_counter */
    uint32_t last_valid_us;   /**< time of the last E2E-valid frame (or start of the start-up grace) */
    uint32_t last_arrival_us; /**< time of the last frame on the ID past the transport checks */
    uint8_t bad_level;        /**< leaky bucket, 0..FRAC_APP_BAD_LIMIT */
    bool alive;               /**< not timed out: supervised by the timeout clock */
    bool arrived;             /**< last_arrival_us is valid */
    uint8_t refused;          /**< frames refused since the last E2E-valid one (saturates at 255) */
} frac_app_rx;

/** Input and output state of one corner. */
typedef struct {
    frac_app_sample sample;   /**< newest accepted sample (also the plausibility reference) */
    frac_app_sample used;     /**< the sample the law was last stepped with */
    uint32_t sample_us;       /**< arrival of `sample` */
    uint32_t used_us;         /**< arrival of `used` */
    frac_output_state out;    /**< slew limit and ramps of the commanded force */
    uint16_t still_samples;   /**< accepted samples in a row bit-identical to the previous one */
    uint16_t stuck_steps;     /**< control steps of that run in which another controlled corner moved */
    uint8_t state;            /**< frac_app_corner_state */
    uint8_t reason;           /**< frac_app_fault_reason of the last fault (kept after recovery) */
    uint8_t held_reason;      /**< why not controlled, last since the previous EcuStatus (0: controlled) */
    uint8_t good_streak;      /**< consecutive good frames while FAULT */
    uint8_t sample_counter;   /**< E2E counter of `sample` */
    uint8_t e2e_step;         /**< worst E2E status since the previous step, 0xFF = no frame */
    uint8_t e2e_held;         /**< worst per-step E2E status since the previous EcuStatus */
    uint8_t rejected_reason;  /**< frac_app_fault_reason of the last rejected frame since the last accepted one */
    bool has_sample;          /**< `sample` is valid */
    bool has_used;            /**< `used` is valid */
    bool fresh;               /**< a sample was accepted since the previous step */
    bool suspect;             /**< a frame of the corner came too fast since the previous step */
    bool moved;               /**< the sample accepted since the previous step moved (stuck detection) */
} frac_app_corner;

/** Authentication of TesterCmd (docs/security.md, section 3). */
typedef struct {
    frac_secoc_key key;        /**< loaded key (secret) */
    frac_secoc_rx rx;          /**< freshness manager */
    uint32_t lockout_start_us; /**< start of the running lockout */
    uint8_t failures;          /**< consecutive BAD_MAC verdicts */
    bool locked_out;
    bool key_ok;               /**< a key was loaded and allowed */
    bool development_key;      /**< the loaded key is the public development key */
    uint8_t verdict_held;      /**< frac_app_tester_verdict of the last TesterCmd since the previous EcuStatus */
    bool reset_held;           /**< an adaptation reset was applied since the previous EcuStatus */
    uint8_t mode_reason;       /**< frac_app_mode_reason */
} frac_app_tester;

/** The ECU application. Treat as opaque; read it through the accessors below. Never copy it after init. */
typedef struct {
    frac_controller law;             /**< the four-corner controller (frac_law.h) */
    frac_port port;
    frac_app_rx rx[FRAC_APP_RX_MESSAGES];
    frac_app_corner corner[FRAC_N_CORNERS];
    frac_app_tester tester;
    frac_app_counters counters;
    uint32_t cycle_counter;          /**< control steps executed, mod 2^32 (EcuStatus.CycleCounter) */
    bool grace_started;              /**< first E2E-valid sensor frame seen */
    bool masquerade_held;            /**< a frame on an own transmit ID since the previous EcuStatus */
    uint8_t tx_counter[FRAC_APP_TX_MESSAGES]; /**< alive counters: ActuatorCmd, EcuStatus, EcuRhoHat, EcuRhoHatD */
    uint8_t held_fault_bits;         /**< bit i: corner i not controlled in a step since the previous EcuStatus */
    uint8_t held_sat_bits;           /**< bit i: corner i's law output clamped since the previous EcuStatus */
    uint8_t held_ramp_bits;          /**< bit i: corner i's force on a ramp since the previous EcuStatus */
    uint16_t rho_hat_raw[FRAC_N_CORNERS];   /**< last rho_hat, EcuRhoHat raw (0.005) */
    uint16_t rho_hat_d_raw[FRAC_N_CORNERS]; /**< last rho_hat_d, EcuRhoHatD raw (0.01 N) */
} frac_app;

/**
 * What the application needs to authenticate TesterCmd. A NULL frac_app_security (or key_slot)
 * leaves the ECU without a key: every TesterCmd is refused (EcuStatus.KeyMissing).
 */
typedef struct {
    const frac_secoc_key_slot *key_slot; /**< the provisioned slot (section ".frac_keys") */
    frac_secoc_store store;              /**< NVM of the freshness reservation; persist = NULL on benches only */
    uint64_t restored_freshness;         /**< the reservation stored before the reset (0 for a fresh key) */
    bool allow_development_key;          /**< false: a slot flagged FRAC_SECOC_KEY_FLAG_DEVELOPMENT is refused */
} frac_app_security;

/* ------------------------------------------------------------------------ */
/* API                                                                       */
/* ------------------------------------------------------------------------ */

/**
 * frac_app_init — initialise *app: law initialised (frac_controller_init) and set to
 * FRAC_MODE_FUZZY, all corners FRAC_APP_CORNER_INIT, counters 0, the TesterCmd key loaded from
 * security->key_slot (refused: no key, see frac_app_security). `params` and `security->key_slot`
 * must outlive the app (the law keeps the pointer); *port and *security are copied. Returns
 * false, and leaves *app inert (every later call is a no-op), if app, params or port is NULL,
 * port->send is NULL or the law refuses the params.
 */
bool frac_app_init(frac_app *app, const frac_params *params, const frac_port *port,
                   const frac_app_security *security);

/**
 * frac_app_on_frame — one received frame at time now_us: timeout supervision, the rx checks and
 * the message's effect (a sample stored, a command applied). Never runs a control step and never
 * fails: bad input of any kind is counted.
 */
void frac_app_on_frame(frac_app *app, const frac_can_frame *frame, uint32_t now_us);

/** frac_app_poll — timeout supervision at now_us (frac_app_tick does it too; optional between ticks). */
void frac_app_poll(frac_app *app, uint32_t now_us);

/**
 * frac_app_tick — the control step of one period, called by the port's periodic timer: timeout and
 * stuck supervision, the law for every controlled corner with its newest accepted sample (if no
 * older than the timeout), the output stage, ActuatorCmd and every FRAC_APP_STATUS_EVERY-th step
 * the status frames. Returns false only for an inert app.
 */
bool frac_app_tick(frac_app *app, uint32_t now_us);

/** frac_app_get_counters — the rejection and event counters. */
const frac_app_counters *frac_app_get_counters(const frac_app *app);

/** frac_app_corner_status — health of corner 0..3 (FL, FR, RL, RR); FAULT for an invalid index. */
frac_app_corner_state frac_app_corner_status(const frac_app *app, uint32_t corner);

/** frac_app_corner_reason — the corner's last fault reason (kept after recovery); NONE for an invalid index. */
frac_app_fault_reason frac_app_corner_reason(const frac_app *app, uint32_t corner);

/** frac_app_corner_force — the force last commanded for the corner, N; 0 for an invalid index. */
int16_t frac_app_corner_force(const frac_app *app, uint32_t corner);

/** frac_app_cycle_counter — control steps executed since init, mod 2^32. */
uint32_t frac_app_cycle_counter(const frac_app *app);

/** frac_app_mode — the control mode currently applied (0 PASSIVE, 1 CONSTANT_GAINS, 2 FUZZY). */
frac_mode_t frac_app_mode(const frac_app *app);

/** frac_app_tester_freshness — the freshness of the last accepted TesterCmd (what the tester syncs to). */
uint64_t frac_app_tester_freshness(const frac_app *app);

/** frac_app_rx_id — the CAN ID of rx-table row `index` (0..FRAC_APP_RX_MESSAGES-1), 0xFFFFFFFF past the end:
 *  the IDs a port's acceptance filter must pass (and no others need to). */
uint32_t frac_app_rx_id(uint32_t index);

#ifdef __cplusplus
}
#endif

#endif /* FRAC_APP_H */
