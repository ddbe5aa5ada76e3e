/**
 * @file frac_xcp_can.h
 * @brief XCP on CAN and CAN FD: the transport layer around frac_xcp.h, a few framing rules only.
 *
 * ASAM XCP on CAN adds no header and no tail: one CAN frame carries one XCP packet (CTO or DTO),
 * byte 0 is the PID / command code. Two identifiers: master -> slave (CMD, STIM) and
 * slave -> master (RES, ERR, EV, DAQ). A CAN FD payload has one of the lengths 0..8, 12, 16, 20,
 * 24, 32, 48, 64, so a packet is padded to the next of them with a fill byte (classic CAN:
 * optionally to 8, MAX_DLC_REQUIRED). Received frames are accepted on the request ID only;
 * their padding reaches the protocol layer, which ignores bytes past each command's layout.
 *
 * FRAC's choice (docs/xcp.md "Transport"): CAN FD, MAX_CTO = MAX_DTO = 64, padding 0x00,
 * responses padded only to the next valid CAN FD length (what pyxcp's CAN transport expects).
 */
#ifndef FRAC_XCP_CAN_H
#define FRAC_XCP_CAN_H

#include <stdbool.h>
#include <stdint.h>

#include "frac_port.h"
#include "frac_xcp.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The transport's configuration (IDs come from the DBC in phase 2). */
typedef struct {
    uint32_t request_id;   /**< master -> slave identifier (11-bit, or 29-bit with `extended`) */
    uint32_t response_id;  /**< slave -> master identifier of RES/ERR/EV and DTO frames */
    bool extended;         /**< both identifiers are 29-bit */
    bool fd;               /**< CAN FD: frames sent with FDF + BRS, FD requests accepted */
    bool max_dlc_required; /**< pad every frame to the largest length (8 classic, 64 FD) */
    uint8_t padding;       /**< fill byte of the padding */
} frac_xcp_can;

/**
 * frac_xcp_can_frame_length — the CAN (FD) payload length that carries len packet bytes: len for
 * 0..8, else the next of 12, 16, 20, 24, 32, 48, 64; 0 for len > 64 (does not fit a frame).
 */
uint8_t frac_xcp_can_frame_length(uint32_t len);

/**
 * frac_xcp_can_pack — one packet (1..64 bytes, at most 8 without fd) into *out on response_id,
 * padded (frac_xcp_can_frame_length, or to the maximum with max_dlc_required). Returns false and
 * leaves *out untouched when the packet is empty or does not fit.
 */
bool frac_xcp_can_pack(const frac_xcp_can *tl, const uint8_t *packet, uint32_t len, frac_can_frame *out);

/**
 * frac_xcp_can_is_request — the frame is an XCP command frame for this slave: request_id with the
 * right ID width, data (no RTR, no error frame), 1..64 bytes, FD only when tl->fd, classic at most
 * 8 bytes.
 */
bool frac_xcp_can_is_request(const frac_xcp_can *tl, const frac_can_frame *f);

/**
 * frac_xcp_can_on_frame — a received frame: when it is a request, frac_xcp_command() runs on its
 * payload and the response (if any) is packed into *out. Returns true when *out holds a frame
 * to send. Other frames (other IDs, RTR, error frames) are left alone and return false.
 */
bool frac_xcp_can_on_frame(frac_xcp *x, const frac_xcp_can *tl, const frac_can_frame *f, frac_can_frame *out,
                           uint32_t now_us);

#ifdef __cplusplus
}
#endif

#endif /* FRAC_XCP_CAN_H */
