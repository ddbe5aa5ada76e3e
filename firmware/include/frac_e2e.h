/**
 * @file frac_e2e.h
 * @brief End-to-end protection of FRAC CAN frames: CRC-8 and alive counter.
 *
 * The rule (docs/can-contract.md, "CRC and counter"), the same for every frame
 * of dbc/frac.dbc:
 *
 * - byte 0 is the CRC: AUTOSAR CRC8H2F (polynomial 0x2F, init 0xFF, no
 *   reflection, xor-out 0xFF; check value 0xDF for "123456789") computed over
 *   the data ID (the 11-bit CAN ID as two bytes, low byte first) followed by
 *   payload bytes 1 .. len-1. A frame with the right layout on the wrong ID fails.
 * - byte 1 bits 0..3 is the alive counter, 0..15, +1 per transmitted frame,
 *   wrapping 15 -> 0.
 *
 * Pack a frame with the generated codec (firmware/generated/frac_can.h) with
 * crc = 0, then call frac_e2e_seal(). On receipt, frac_e2e_check() decides
 * whether the frame may reach the controller. Pure functions, no globals; the
 * receive state lives in a caller-owned frac_e2e_rx_state.
 */
#ifndef FRAC_E2E_H
#define FRAC_E2E_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Counter values are 0 .. FRAC_E2E_COUNTER_MODULO - 1. */
#define FRAC_E2E_COUNTER_MODULO 16u
/** Largest 11-bit standard CAN ID. */
#define FRAC_E2E_MAX_STD_ID 0x7FFu
/** CRC8H2F of the ASCII bytes "123456789" (the catalogue check value). */
#define FRAC_E2E_CRC8H2F_CHECK 0xDFu

/** Verdict of frac_e2e_check(); only the two OK values may reach the controller. */
typedef enum {
    FRAC_E2E_OK = 0,            /**< CRC good, counter advanced by exactly 1 (or first frame). */
    FRAC_E2E_OK_LOST_FRAMES,    /**< CRC good, counter advanced by 2..max_delta: frames were lost. */
    FRAC_E2E_REPEATED,          /**< CRC good, counter unchanged: stale or duplicated frame. */
    FRAC_E2E_WRONG_SEQUENCE,    /**< CRC good, counter jumped by more than max_delta. */
    FRAC_E2E_BAD_CRC,           /**< CRC mismatch (corrupt, or a frame on the wrong ID). */
    FRAC_E2E_BAD_LENGTH         /**< payload length differs from the DBC length (or < 2 bytes). */
} frac_e2e_verdict;

/** Receive state of one message; zero-initialise (synced = false) before the first frame. */
typedef struct {
    uint8_t last_counter; /**< counter of the last frame with a good CRC */
    bool synced;          /**< false until the first frame with a good CRC */
} frac_e2e_rx_state;

/**
 * frac_e2e_crc8h2f — CRC8H2F of len bytes (init 0xFF, xor-out 0xFF).
 * len = 0 returns 0x00 (0xFF ^ 0xFF). data may be NULL only when len = 0.
 */
uint8_t frac_e2e_crc8h2f(const uint8_t *data, size_t len);

/**
 * frac_e2e_frame_crc — the contract CRC of a frame: CRC8H2F over
 * [can_id & 0xFF, can_id >> 8, payload[1], ..., payload[len-1]].
 * payload[0] (the CRC slot) is not read. len must be >= 1; can_id is taken
 * modulo 2^11 (callers pass FRAC_CAN_*_FRAME_ID).
 */
uint8_t frac_e2e_frame_crc(uint16_t can_id, const uint8_t *payload, size_t len);

/**
 * frac_e2e_seal — write frac_e2e_frame_crc() into payload[0]; returns it.
 * The counter is packed by the codec before sealing.
 */
uint8_t frac_e2e_seal(uint16_t can_id, uint8_t *payload, size_t len);

/** frac_e2e_counter_next — the counter after `counter`: (counter + 1) mod 16 (input taken mod 16). */
uint8_t frac_e2e_counter_next(uint8_t counter);

/**
 * frac_e2e_counter_delta — frames advanced from `previous` to `current`,
 * (current - previous) mod 16, in 0..15 (0 = repeated). Inputs taken mod 16.
 */
uint8_t frac_e2e_counter_delta(uint8_t previous, uint8_t current);

/**
 * frac_e2e_check_counter — the counter part of frac_e2e_check for a frame whose length and
 * CRC have already been checked by the caller: the first call after reset is OK and syncs;
 * after that delta 0 -> REPEATED (state kept), 1 -> OK, 2..max_delta -> OK_LOST_FRAMES,
 * larger -> WRONG_SEQUENCE. OK, OK_LOST_FRAMES and WRONG_SEQUENCE store the counter.
 * counter is taken mod 16; max_delta is clamped to 1..15.
 */
frac_e2e_verdict frac_e2e_check_counter(frac_e2e_rx_state *state, uint8_t counter, uint8_t max_delta);

/**
 * frac_e2e_check — receive check of one frame; updates *state.
 *
 * Order: length (len != expected_len or len < 2 -> BAD_LENGTH), CRC
 * (-> BAD_CRC); neither touches *state. Then the counter (byte 1 bits 0..3):
 * the first good frame after reset is OK and syncs; after that delta 0 ->
 * REPEATED (state kept), 1 -> OK, 2..max_delta -> OK_LOST_FRAMES, larger ->
 * WRONG_SEQUENCE. OK, OK_LOST_FRAMES and WRONG_SEQUENCE store the counter, so
 * one good frame after a jump resynchronises. max_delta is clamped to 1..15.
 */
frac_e2e_verdict frac_e2e_check(frac_e2e_rx_state *state, uint16_t can_id, const uint8_t *payload,
                                size_t len, size_t expected_len, uint8_t max_delta);

#ifdef __cplusplus
}
#endif

#endif /* FRAC_E2E_H */
