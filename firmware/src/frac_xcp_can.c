/**
 * @file frac_xcp_can.c
 * @brief XCP on CAN (FD) framing (frac_xcp_can.h).
 */
#include "frac_xcp_can.h"

#include <stddef.h>
#include <string.h>

/* CAN FD payload lengths above 8 (DLC 9..15). */
static const uint8_t k_fd_lengths[7] = { 12u, 16u, 20u, 24u, 32u, 48u, 64u };

#define CLASSIC_MAX 8u

uint8_t frac_xcp_can_frame_length(uint32_t len)
{
    uint32_t i;
    if (len <= CLASSIC_MAX) {
        return (uint8_t)len;
    }
    for (i = 0u; i < sizeof k_fd_lengths; ++i) {
        if (len <= k_fd_lengths[i]) {
            return k_fd_lengths[i];
        }
    }
    return 0u;
}

bool frac_xcp_can_pack(const frac_xcp_can *tl, const uint8_t *packet, uint32_t len, frac_can_frame *out)
{
    uint32_t max;
    uint32_t frame_len;
    if (tl == NULL || packet == NULL || out == NULL) {
        return false;
    }
    max = tl->fd ? FRAC_CAN_FRAME_MAX_LEN : CLASSIC_MAX;
    if (len == 0u || len > max) {
        return false;
    }
    frame_len = tl->max_dlc_required ? max : frac_xcp_can_frame_length(len);
    out->id = tl->response_id;
    out->flags = (uint8_t)((tl->fd ? (FRAC_CAN_FLAG_FD | FRAC_CAN_FLAG_BRS) : 0u) |
                           (tl->extended ? FRAC_CAN_FLAG_EXT : 0u));
    out->len = (uint8_t)frame_len;
    memcpy(out->data, packet, len);
    memset(&out->data[len], tl->padding, frame_len - len);
    return true;
}

bool frac_xcp_can_is_request(const frac_xcp_can *tl, const frac_can_frame *f)
{
    const bool ext = (f->flags & FRAC_CAN_FLAG_EXT) != 0u;
    const bool fd = (f->flags & FRAC_CAN_FLAG_FD) != 0u;
    if (f->id != tl->request_id || ext != tl->extended) {
        return false;
    }
    if ((f->flags & (FRAC_CAN_FLAG_RTR | FRAC_CAN_FLAG_ERR)) != 0u || f->len == 0u ||
        f->len > FRAC_CAN_FRAME_MAX_LEN) {
        return false;
    }
    return fd ? tl->fd : (f->len <= CLASSIC_MAX);
}

bool frac_xcp_can_on_frame(frac_xcp *x, const frac_xcp_can *tl, const frac_can_frame *f, frac_can_frame *out,
                           uint32_t now_us)
{
    uint8_t res[FRAC_XCP_PACKET_MAX];
    uint32_t n;
    if (x == NULL || tl == NULL || f == NULL || out == NULL || !frac_xcp_can_is_request(tl, f)) {
        return false;
    }
    n = frac_xcp_command(x, f->data, f->len, res, now_us);
    return n > 0u && frac_xcp_can_pack(tl, res, n, out);
}
