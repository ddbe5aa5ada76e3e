/**
 * @file frac_e2e.c
 * @brief CRC8H2F and alive-counter helpers of the FRAC CAN contract (see frac_e2e.h).
 *
 * Bitwise CRC (no table): one frame is 9 bytes, 72 shift steps; five frames
 * per 1 ms control period cost well under a microsecond on a Cortex-M4.
 */
#include "frac_e2e.h"

#define CRC8H2F_POLY 0x2Fu
#define CRC8H2F_INIT 0xFFu
#define CRC8H2F_XOR_OUT 0xFFu
#define COUNTER_MASK 0x0Fu

static uint8_t crc8h2f_update(uint8_t crc, const uint8_t *data, size_t len)
{
    size_t i;
    for (i = 0u; i < len; ++i) {
        uint8_t bit;
        crc = (uint8_t)(crc ^ data[i]);
        for (bit = 0u; bit < 8u; ++bit) {
            if ((crc & 0x80u) != 0u) {
                crc = (uint8_t)((uint8_t)(crc << 1) ^ CRC8H2F_POLY);
            } else {
                crc = (uint8_t)(crc << 1);
            }
        }
    }
    return crc;
}

uint8_t frac_e2e_crc8h2f(const uint8_t *data, size_t len)
{
    return (uint8_t)(crc8h2f_update(CRC8H2F_INIT, data, len) ^ CRC8H2F_XOR_OUT);
}

uint8_t frac_e2e_frame_crc(uint16_t can_id, const uint8_t *payload, size_t len)
{
    const uint16_t id = (uint16_t)(can_id & FRAC_E2E_MAX_STD_ID);
    const uint8_t data_id[2] = { (uint8_t)(id & 0xFFu), (uint8_t)(id >> 8) };
    uint8_t crc = crc8h2f_update(CRC8H2F_INIT, data_id, sizeof data_id);
    if (len > 1u) {
        crc = crc8h2f_update(crc, &payload[1], len - 1u);
    }
    return (uint8_t)(crc ^ CRC8H2F_XOR_OUT);
}

uint8_t frac_e2e_seal(uint16_t can_id, uint8_t *payload, size_t len)
{
    const uint8_t crc = frac_e2e_frame_crc(can_id, payload, len);
    payload[0] = crc;
    return crc;
}

uint8_t frac_e2e_counter_next(uint8_t counter)
{
    return (uint8_t)((counter + 1u) & COUNTER_MASK);
}

uint8_t frac_e2e_counter_delta(uint8_t previous, uint8_t current)
{
    return (uint8_t)(((unsigned)current - (unsigned)previous) & COUNTER_MASK);
}

frac_e2e_verdict frac_e2e_check(frac_e2e_rx_state *state, uint16_t can_id, const uint8_t *payload,
                                size_t len, size_t expected_len, uint8_t max_delta)
{
    uint8_t counter;
    uint8_t delta;
    frac_e2e_verdict verdict;

    if (len != expected_len || len < 2u) {
        return FRAC_E2E_BAD_LENGTH;
    }
    if (frac_e2e_frame_crc(can_id, payload, len) != payload[0]) {
        return FRAC_E2E_BAD_CRC;
    }
    if (max_delta < 1u) {
        max_delta = 1u;
    } else if (max_delta > COUNTER_MASK) {
        max_delta = COUNTER_MASK;
    }
    counter = (uint8_t)(payload[1] & COUNTER_MASK);
    if (!state->synced) {
        state->synced = true;
        state->last_counter = counter;
        return FRAC_E2E_OK;
    }
    delta = frac_e2e_counter_delta(state->last_counter, counter);
    if (delta == 0u) {
        return FRAC_E2E_REPEATED;
    }
    if (delta == 1u) {
        verdict = FRAC_E2E_OK;
    } else if (delta <= max_delta) {
        verdict = FRAC_E2E_OK_LOST_FRAMES;
    } else {
        verdict = FRAC_E2E_WRONG_SEQUENCE;
    }
    state->last_counter = counter;
    return verdict;
}
