"""The XCP on CAN FD identifiers of the DBC (XcpRequest / XcpResponse), the one source of them."""

from __future__ import annotations

import functools

import can

from frac import can_contract as cc


@functools.cache
def xcp_ids() -> tuple[int, int]:
    """(request ID master -> ECU, response ID ECU -> master) from dbc/frac.dbc."""
    db = cc.load_database()
    return (db.get_message_by_name(cc.XCP_REQUEST_MESSAGE).frame_id,
            db.get_message_by_name(cc.XCP_RESPONSE_MESSAGE).frame_id)  # fmt: skip


def is_xcp_request(msg: can.Message) -> bool:
    """A standard-ID frame on the XCP request ID (the ECU's XCP slave decides the rest)."""
    return not msg.is_extended_id and not msg.is_error_frame and msg.arbitration_id == xcp_ids()[0]
