/**
 * fuzz_xcp.c — libFuzzer target over the XCP slave (firmware/src/frac_xcp.c, frac_xcp_can.c).
 *
 * Input: byte 0 picks the sizes and the protection (bit 0: MAX_CTO/MAX_DTO 8 instead of 64,
 * bit 1: every resource locked), then records
 *
 *   [op] [payload: (op & 0x3F) + 1 bytes]
 *
 *   op bits 0..5  payload length - 1 (1..64 bytes): one CAN (FD) frame on the request ID
 *   op bit 6      after the frame: one DAQ event (the control step) with timestamp = record index
 *   op bit 7      the frame is classic CAN (no FDF flag)
 *
 * A truncated final record is dropped. The slave is always reconnected after a DISCONNECT or a
 * wrong key so that inputs reach the deeper states. Besides the sanitizers, the target aborts
 * when an invariant of docs/xcp.md breaks (the same as tests/c/test_xcp_fuzz.c, whose rig it uses):
 * a response is longer than MAX_CTO or not RES/ERR, an upload or DTO returns a guard byte (a read
 * outside the map), memory changes without an accepted validate_and_commit.
 *
 * Build and run (clang's libFuzzer; the ctest test_xcp_fuzz is the deterministic CI variant):
 *   clang -std=c99 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
 *     -Ifirmware/include -Itests/c tests/fuzz/fuzz_xcp.c firmware/src/frac_xcp.c \
 *     firmware/src/frac_xcp_can.c -o build/fuzz/fuzz_xcp
 *   build/fuzz/fuzz_xcp -max_total_time=60 -max_len=4096 build/fuzz/xcp_corpus
 */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "frac_xcp.h"
#include "frac_xcp_can.h"
#include "xcp_rig.h"

static xcp_rig g_rig; /* one rig, re-initialised per input */
static uint8_t g_before[offsetof(xcp_rig, guard4) + RIG_GUARD - offsetof(xcp_rig, guard0)];

static void check(int ok)
{
    if (!ok) {
        abort();
    }
}

static int has_guard(const uint8_t *p, uint32_t n)
{
    uint32_t i;
    for (i = 0u; i < n; ++i) {
        if (p[i] == RIG_BAD_BYTE) {
            return 1;
        }
    }
    return 0;
}

static void check_memory(const xcp_rig *r, uint32_t commits, uint32_t copies)
{
    const size_t cal = offsetof(xcp_rig, cal_work) - offsetof(xcp_rig, guard0);
    const uint8_t *now = r->guard0;
    size_t i;
    for (i = 0u; i < sizeof g_before; ++i) {
        if (now[i] != g_before[i]) {
            check(i >= cal && i < cal + RIG_CAL_LEN); /* only the working page */
            check(r->commits == commits + 1u || r->copies == copies + 1u);
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const frac_xcp_can tl = { 0x7E0u, 0x7E1u, false, true, false, 0x00u };
    xcp_rig *r = &g_rig;
    size_t pos = 1u;
    uint32_t index = 0u;
    if (size < 1u) {
        return 0;
    }
    check(rig_init(r, (data[0] & 1u) ? 8u : 64u, (data[0] & 2u) ? FRAC_XCP_RES_ALL : 0u));
    (void)RIG_CMD(r, FRAC_XCP_CMD_CONNECT, 0u);
    while (pos < size) {
        const uint8_t op = data[pos];
        const size_t n = (size_t)(op & 0x3Fu) + 1u;
        frac_can_frame in;
        frac_can_frame out;
        uint32_t commits = r->commits;
        uint32_t copies = r->copies;
        if (pos + 1u + n > size) {
            break;
        }
        memset(&in, 0, sizeof in);
        in.id = tl.request_id;
        in.flags = (op & 0x80u) ? 0u : (uint8_t)(FRAC_CAN_FLAG_FD | FRAC_CAN_FLAG_BRS);
        in.len = (uint8_t)n;
        memcpy(in.data, &data[pos + 1u], n);
        memcpy(g_before, r->guard0, sizeof g_before);
        if (frac_xcp_can_on_frame(&r->x, &tl, &in, &out, index)) {
            check(out.len >= 1u && out.len <= FRAC_CAN_FRAME_MAX_LEN);
            check(out.data[0] == FRAC_XCP_PID_RES || out.data[0] == FRAC_XCP_PID_ERR);
            if (out.data[0] == FRAC_XCP_PID_RES &&
                (in.data[0] == FRAC_XCP_CMD_UPLOAD || in.data[0] == FRAC_XCP_CMD_SHORT_UPLOAD)) {
                const uint32_t want = in.data[1];
                check(want < out.len && !has_guard(&out.data[1], want));
            }
        }
        check_memory(r, commits, copies);
        if (!frac_xcp_connected(&r->x)) {
            (void)RIG_CMD(r, FRAC_XCP_CMD_CONNECT, 0u);
        }
        if (op & 0x40u) {
            uint32_t i;
            r->n_dtos = 0u;
            (void)frac_xcp_daq_event(&r->x, FRAC_XCP_EVENT_CONTROL_STEP, index & 0xFFFFu);
            for (i = 0u; i < r->n_dtos; ++i) {
                check(r->dtos[i].len >= 1u && r->dtos[i].len <= r->cfg.max_dto && r->dtos[i].bytes[0] < 0xFCu);
                check(!has_guard(&r->dtos[i].bytes[1], r->dtos[i].len - 1u));
            }
        }
        pos += 1u + n;
        ++index;
    }
    return 0;
}
