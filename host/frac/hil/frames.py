"""The frames of the HIL bus: IDs, sensor/tester frames, ECU frame decoding.

Every payload is built and read by :mod:`frac.can_contract` (cantools on ``dbc/frac.dbc``, alive
counter and CRC8H2F filled in), the one frame encoder of the host side, so the harness and the SIL
binding quantise the same way (``raw = round_half_even(value / factor)``, saturated to the
signal's bits). The CAN IDs are read from the DBC.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import can

from frac import can_contract as cc
from frac.corners import CORNERS
from frac.secoc import DEVELOPMENT_KEY

ACTUATOR_ID = cc.arbitration_id(cc.ACTUATOR_MESSAGE)
SENSOR_IDS = {c: cc.arbitration_id(cc.SENSOR_MESSAGES[c]) for c in CORNERS}
TESTER_ID = cc.arbitration_id(cc.TESTER_MESSAGE)
STATUS_ID = cc.arbitration_id(cc.STATUS_MESSAGE)
RHO_HAT_ID = cc.arbitration_id(cc.RHO_HAT_MESSAGE)
RHO_HAT_D_ID = cc.arbitration_id(cc.RHO_HAT_D_MESSAGE)
TEST_CLOCK_ID = cc.arbitration_id(cc.TEST_CLOCK_MESSAGE)
ECU_TX_IDS = (ACTUATOR_ID, STATUS_ID, RHO_HAT_ID, RHO_HAT_D_ID)
#: the E2E-protected frames of the contract (the XCP transport frames have their own rules, docs/xcp.md)
CONTRACT_IDS = frozenset(m.frame_id for m in cc.load_database().messages if m.name not in cc.XCP_MESSAGES)
#: what frac-ecu's kernel filters pass (frac_socketcan.c, one exact filter per row of the application's rx
#: table): the sensor frames, TesterCmd and the ECU's own transmit IDs (masquerade supervision); TestClock
#: only in test mode (--test-virtual-clock), where the port consumes it before the application
ECU_RX_IDS = frozenset((*SENSOR_IDS.values(), TESTER_ID, *ECU_TX_IDS))

#: Declared maxima of the sensor signals (dbc/frac.dbc), physical units
SENSOR_DECLARED_MAX = {
    s.name: float(s.maximum)
    for s in cc.load_database().get_message_by_name(cc.SENSOR_MESSAGES["FL"]).signals
    if s.name in ("Deflection", "DeflectionRate", "Velocity") and s.maximum is not None
}


def sensor_value_in_range(signal: str, value: float) -> bool:
    """True when ``value`` of sensor signal ``signal``, encoded as the harness encodes it (cantools' rounding,
    then saturation to the bits), decodes inside the DBC's declared range: the ECU's range check passes it."""
    sig = cc.load_database().get_message_by_name(cc.SENSOR_MESSAGES["FL"]).get_signal_by_name(signal)
    raw, _ = cc.physical_to_raw(sig, value)
    return not cc.raw_out_of_range(sig, raw)


def ecu_port_accepts(msg: can.Message) -> bool:
    """True when ``frac-ecu``'s kernel filters would pass the frame to the application.

    ``frac-ecu`` installs one exact standard-ID filter per row of the application's rx table
    (:data:`ECU_RX_IDS`; 29-bit frames filtered out, remote frames let through) and enables error
    frames (docs/ecu.md, section 5). The in-process ECU applies the same rule, so both ECUs see the
    same frames.
    """
    if msg.is_error_frame:
        return True
    if msg.is_extended_id:
        return False
    return msg.arbitration_id in ECU_RX_IDS


def copy_message(msg: can.Message, **changes: object) -> can.Message:
    """A copy of ``msg`` with some attributes replaced (e.g. ``data=``)."""
    fields: dict[str, object] = {
        "timestamp": msg.timestamp,
        "arbitration_id": msg.arbitration_id,
        "data": bytes(msg.data),
        "is_extended_id": msg.is_extended_id,
        "is_fd": msg.is_fd,
        "bitrate_switch": msg.bitrate_switch,
        "error_state_indicator": msg.error_state_indicator,
        "is_remote_frame": msg.is_remote_frame,
        "is_error_frame": msg.is_error_frame,
    }
    fields.update(changes)
    return can.Message(**fields)  # type: ignore[arg-type]


# --------------------------------------------------------------------------- frames the harness sends


@dataclass(frozen=True)
class SensorValues:
    """One corner's measurements before encoding (physical units)."""

    deflection_m: float
    deflection_rate_m_s: float
    velocity_m_s: float
    fault: bool = False

    def with_signal(self, signal: str, value: float) -> SensorValues:
        """A copy with the DBC signal ``signal`` (Deflection, DeflectionRate, Velocity) set to ``value``."""
        if signal == "Deflection":
            return SensorValues(value, self.deflection_rate_m_s, self.velocity_m_s, self.fault)
        if signal == "DeflectionRate":
            return SensorValues(self.deflection_m, value, self.velocity_m_s, self.fault)
        if signal == "Velocity":
            return SensorValues(self.deflection_m, self.deflection_rate_m_s, value, self.fault)
        raise cc.CanContractError(f"sensor signal {signal!r} is not one of {', '.join(SENSOR_DECLARED_MAX)}")


def sensor_frame(corner: str, values: SensorValues, counter: int) -> can.Message:
    """The Sensor<corner> frame (CAN FD, BRS, 8 bytes) with alive counter and CRC."""
    frame = cc.encode_sensor_frame(
        corner, values.deflection_m, values.deflection_rate_m_s, values.velocity_m_s, counter, values.fault
    )
    return frame.to_can_message()


def tester_frame(
    mode: cc.Mode | None, reset_adaptation: bool, counter: int, freshness: int, key: bytes = DEVELOPMENT_KEY
) -> can.Message:
    """An authenticated TesterCmd frame (``mode=None``: KEEP) with the full freshness value ``freshness``."""
    return cc.encode_tester_command(mode, reset_adaptation, counter, freshness, key=key).to_can_message()


def virtual_clock_frame(time_us: int, counter: int) -> can.Message:
    """TEST ONLY: the TestClock frame of a virtual-clock bench (one control step at ``time_us``)."""
    return cc.encode_test_clock(time_us, counter).to_can_message()


# --------------------------------------------------------------------------- frames the ECU sends


@dataclass(frozen=True)
class StatusRecord:
    """One status triple of the ECU (EcuStatus + EcuRhoHat + EcuRhoHatD after every 10th step).

    ``e2e_status``, ``degrade``, ``tester_verdict`` and ``mode_reason`` are value-table names of the DBC
    (:data:`frac.can_contract.E2E_STATUSES` ...); every field covers the 10 steps since the previous record.
    """

    cycle_counter: int
    mode: int
    corner_fault: tuple[bool, bool, bool, bool]
    force_saturated: tuple[bool, bool, bool, bool]
    rho_hat: tuple[float, float, float, float] | None = None
    rho_hat_d_n: tuple[float, float, float, float] | None = None
    e2e_status: tuple[str, str, str, str] = ("VALID",) * 4
    degrade: tuple[str, str, str, str] = ("NONE",) * 4
    ramp: tuple[bool, bool, bool, bool] = (False,) * 4
    masquerade: bool = False
    mode_reason: str = "POWER_ON"
    tester_verdict: str = "NONE"
    adaptation_reset: bool = False
    freshness_latest: int = 0
    tester_lockout: bool = False
    development_key: bool = False
    key_missing: bool = False


_STATUS_LENGTHS = {
    i: cc.load_database().get_message_by_frame_id(i).length for i in (STATUS_ID, RHO_HAT_ID, RHO_HAT_D_ID)
}


def actuator_command(msg: can.Message) -> cc.ActuatorCommand | None:
    """The ActuatorCmd of a frame, or None when it is not a well-formed one (ID, length, flags)."""
    if msg.arbitration_id != ACTUATOR_ID or msg.is_extended_id or msg.is_remote_frame or len(msg.data) != 8:
        return None
    return cc.decode_actuator_frame(msg.data)


def forces_raw(command: cc.ActuatorCommand) -> tuple[int, int, int, int]:
    """The command's integer newtons (ActuatorCmd raw values, factor 1)."""
    return tuple(round(f) for f in command.forces_n)  # type: ignore[return-value]


class StatusAssembler:
    """Groups EcuStatus, EcuRhoHat and EcuRhoHatD frames into :class:`StatusRecord` s.

    The ECU sends the three in that order right after its ActuatorCmd; a RhoHat frame belongs
    to the last EcuStatus. Frames with a bad CRC are counted in ``bad_frames`` and dropped.
    """

    def __init__(self) -> None:
        self.records: list[StatusRecord] = []
        self.bad_frames = 0

    def feed(self, msg: can.Message) -> bool:
        """Take a status frame; returns False when ``msg`` is not one of the three."""
        if msg.arbitration_id not in (STATUS_ID, RHO_HAT_ID, RHO_HAT_D_ID) or msg.is_extended_id:
            return False
        data = bytes(msg.data)
        if len(data) != _STATUS_LENGTHS[msg.arbitration_id]:
            self.bad_frames += 1
            return True
        if msg.arbitration_id == STATUS_ID:
            st = cc.decode_ecu_status(data)
            if st.crc_ok:
                self.records.append(StatusRecord(
                    st.cycle_counter, int(st.mode), st.corner_fault, st.force_saturated,
                    e2e_status=st.e2e_status, degrade=st.degrade, ramp=st.ramp, masquerade=st.masquerade,
                    mode_reason=st.mode_reason, tester_verdict=st.tester_verdict,
                    adaptation_reset=st.adaptation_reset, freshness_latest=st.freshness_latest,
                    tester_lockout=st.tester_lockout, development_key=st.development_key,
                    key_missing=st.key_missing,
                ))  # fmt: skip
            else:
                self.bad_frames += 1
            return True
        est = cc.decode_rho_hat(data, d=msg.arbitration_id == RHO_HAT_D_ID)
        values, ok = est.values, est.crc_ok
        if not ok or not self.records:
            self.bad_frames += 1
            return True
        last = self.records[-1]
        if msg.arbitration_id == RHO_HAT_ID:
            self.records[-1] = replace(last, rho_hat=values)
        else:
            self.records[-1] = replace(last, rho_hat_d_n=values)
        return True


def corners_from_text(text: str) -> tuple[str, ...]:
    """``FL``, ``FL+RR``, ``all`` -> corner names in contract order."""
    if text.strip().lower() in ("all", "*"):
        return CORNERS
    names = [c.strip().upper() for c in text.replace("|", "+").split("+") if c.strip()]
    bad = [c for c in names if c not in CORNERS]
    if bad or not names:
        raise cc.CanContractError(f"corner {text!r}: use FL, FR, RL, RR, a '+' list of them, or all")
    return tuple(c for c in CORNERS if c in names)


def payload_hex(data: Sequence[int]) -> str:
    """``0a1b...`` for messages."""
    return bytes(data).hex()
