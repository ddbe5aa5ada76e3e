/**
 * fuzz_app_rx.c — libFuzzer target over the ECU application's receive path.
 *
 * Input: byte 0 picks the key (bit 0: 1 = the development key, 0 = no key); then records
 *
 *   [op] [id lo] [id hi] [len] [dt lo] [dt hi] [payload: min(len, 64) bytes]
 *
 *   op bits 0..5  frame flags (FRAC_CAN_FLAG_FD, BRS, ESI, EXT, RTR, ERR)
 *   op bit 6      seal: write the contract CRC (over the first min(len, 16) bytes)
 *                 so that inputs get past the CRC check
 *   op bit 7      after the frame: frac_app_tick (the ECU's control step)
 *   id            bit 15 set: one of the contract's IDs (index = id % 9),
 *                 else id & 0x7FFF (so 11-bit, and some beyond 11 bits)
 *   dt            microseconds before this frame; bit 15 set: x 256 (gaps up to 8.4 s)
 *   len           the frame's len field as given (0..255); the payload read from the
 *                 input is at most 64 bytes, the rest is zero
 *
 * A truncated final record is dropped. Every frame goes to frac_app_on_frame.
 * Besides the sanitizers, the target aborts if an invariant of docs/ecu.md breaks:
 *  - every frame is counted exactly once (rejection counters + accepted = rx_frames);
 *  - every transmitted frame has its DBC length, is FD, and carries a valid CRC;
 *  - ActuatorCmd forces are within +-4000 N and move by at most FRAC_OUTPUT_SLEW_N per step;
 *    a corner not OK only moves towards 0 N, by at most FRAC_OUTPUT_RAMP_N per step;
 *  - EcuStatus.Mode <= 2; a corner's stored sample is always inside the DBC range;
 *  - no ActuatorCmd is sent except by frac_app_tick (frames never run a step).
 */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "frac_app.h"
#include "frac_calibration.h"
#include "frac_can.h"
#include "frac_e2e.h"
#include "frac_output.h"
#include "frac_secoc.h"

#define REC_HEADER 6u

static const uint32_t k_ids[10] = { 0x110u, 0x111u, 0x112u, 0x113u, 0x200u, 0x100u, 0x300u, 0x301u, 0x302u, 0x7F0u };

typedef struct {
    frac_app app;
    uint64_t sent;
    int in_tick;                   /* 1 while frac_app_tick runs */
    int32_t force[FRAC_N_CORNERS]; /* last ActuatorCmd */
} fuzz_ctx;

static fuzz_ctx g_ctx; /* one app, re-initialised per input */

static void check(int ok)
{
    if (!ok) {
        abort();
    }
}

static int32_t s13(const uint8_t *d, unsigned start)
{
    uint64_t v = 0u;
    int i;
    uint32_t u;
    for (i = 7; i >= 0; --i) {
        v = (v << 8) | d[i];
    }
    u = (uint32_t)((v >> start) & 0x1FFFu);
    return (u & 0x1000u) ? (int32_t)u - 0x2000 : (int32_t)u;
}

static int fuzz_send(void *ctx, const frac_can_frame *f)
{
    fuzz_ctx *c = (fuzz_ctx *)ctx;
    uint32_t i;
    check(c->in_tick);
    check((f->flags & FRAC_CAN_FLAG_FD) != 0u);
    check(f->len == ((f->id == FRAC_CAN_ECU_STATUS_FRAME_ID) ? FRAC_CAN_ECU_STATUS_LENGTH : 8u));
    check(f->data[0] == frac_e2e_frame_crc((uint16_t)f->id, f->data, f->len));
    if (f->id == FRAC_CAN_ACTUATOR_CMD_FRAME_ID) {
        for (i = 0u; i < FRAC_N_CORNERS; ++i) {
            const int32_t force = s13(f->data, 12u + 13u * i);
            const int32_t delta = force - c->force[i];
            check(force >= -4000 && force <= 4000);
            check(delta >= -FRAC_OUTPUT_SLEW_N && delta <= FRAC_OUTPUT_SLEW_N);
            if (frac_app_corner_status(&c->app, i) != FRAC_APP_CORNER_OK) {
                const int32_t mag = (force < 0) ? -force : force;
                const int32_t prev = (c->force[i] < 0) ? -c->force[i] : c->force[i];
                check(mag <= prev && delta >= -FRAC_OUTPUT_RAMP_N && delta <= FRAC_OUTPUT_RAMP_N);
            }
            c->force[i] = force;
        }
    } else if (f->id == FRAC_CAN_ECU_STATUS_FRAME_ID) {
        check(((f->data[1] >> 4) & 3u) <= 2u);
    } else {
        check(f->id == FRAC_CAN_ECU_RHO_HAT_FRAME_ID || f->id == FRAC_CAN_ECU_RHO_HAT_D_FRAME_ID);
    }
    c->sent++;
    return 0;
}

static void check_invariants(const frac_app *app)
{
    const frac_app_counters *c = frac_app_get_counters(app);
    uint64_t sum = c->rx_accepted;
    uint32_t i;
#define ADD_REJECTION(name, rejection, meaning) sum += (rejection) ? (uint64_t)c->name : 0u;
    FRAC_APP_COUNTERS(ADD_REJECTION)
#undef ADD_REJECTION
    check(sum == c->rx_frames);
    for (i = 0u; i < FRAC_N_CORNERS; ++i) {
        const frac_app_corner *k = &app->corner[i];
        if (k->has_sample) {
            check(k->sample.deflection >= -32000 && k->sample.deflection <= 32000);
            check(k->sample.deflection_rate >= -25000 && k->sample.deflection_rate <= 25000);
            check(k->sample.velocity >= -25000 && k->sample.velocity <= 25000);
        }
        check(app->rx[i].bad_level <= FRAC_APP_BAD_LIMIT);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    frac_port port;
    frac_app_security security;
    uint32_t now = 0x7FFF0000u; /* wraps within long inputs */
    size_t pos = 1u;

    if (size < 1u) {
        return 0;
    }
    memset(&g_ctx, 0, sizeof g_ctx);
    memset(&security, 0, sizeof security);
    security.key_slot = (data[0] & 1u) ? &frac_secoc_dev_key : NULL;
    security.allow_development_key = true;
    port.ctx = &g_ctx;
    port.send = fuzz_send;
    check(frac_app_init(&g_ctx.app, &frac_default_params, &port, &security));

    while (size - pos >= REC_HEADER) {
        const uint8_t op = data[pos];
        const uint16_t id16 = (uint16_t)(data[pos + 1u] | (data[pos + 2u] << 8));
        const uint8_t len = data[pos + 3u];
        const uint16_t dt16 = (uint16_t)(data[pos + 4u] | (data[pos + 5u] << 8));
        size_t n;
        frac_can_frame f;

        pos += REC_HEADER;
        n = (len < FRAC_CAN_FRAME_MAX_LEN) ? len : FRAC_CAN_FRAME_MAX_LEN;
        if (n > size - pos) {
            n = size - pos;
        }
        memset(&f, 0, sizeof f);
        f.flags = (uint8_t)(op & 0x3Fu);
        f.id = (id16 & 0x8000u) ? k_ids[id16 % 10u] : (uint32_t)(id16 & 0x7FFFu);
        f.len = len;
        memcpy(f.data, &data[pos], n);
        pos += n;
        if ((op & 0x40u) != 0u && len >= 1u) {
            (void)frac_e2e_seal((uint16_t)(f.id & 0x7FFu), f.data, (len < 16u) ? len : 16u);
        }
        now += (dt16 & 0x8000u) ? (uint32_t)(dt16 & 0x7FFFu) * 256u : dt16;

        frac_app_on_frame(&g_ctx.app, &f, now);
        if ((op & 0x80u) != 0u) {
            g_ctx.in_tick = 1;
            check(frac_app_tick(&g_ctx.app, now));
            g_ctx.in_tick = 0;
        }
        check_invariants(&g_ctx.app);
    }
    return 0;
}
