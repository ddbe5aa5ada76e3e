"""The ECU's A2L file (ASAM MCD-2 MC 1.71): firmware/generated/frac_ecu.a2l.

Generated from the XCP layout (:mod:`frac.xcp.layout`: addresses, Q formats, limits), the
default calibration (each characteristic's default value, in its description) and the DBC
(XCP on CAN FD identifiers, bit rates). ``python -m frac.codegen --check`` proves it fresh;
tests/python/test_xcp_a2l.py parses it with pya2l and checks every record against the layout.

Addresses are XCP addresses of the ECU's address map (docs/xcp.md section 11), the same on the
host library and on Cortex-M: the map is built from ``offsetof`` of the structures, which
firmware/generated/frac_xcp_map.c asserts at compile time on every target.
"""

from __future__ import annotations

from pathlib import Path

from frac import can_contract as cc
from frac.calibration import Calibration, load_calibration
from frac.codegen import REPO_ROOT
from frac.codegen.calibration_header import law_constants
from frac.codegen.fam_tables import FAM_POINTS, fam_tables
from frac.corners import CORNERS
from frac.xcp import layout

OUT_DIR = REPO_ROOT / "firmware" / "generated"
A2L_NAME = "frac_ecu.a2l"
EVENT_NAME = "control_step"


def _cm_name(frac_bits: int, factor: float, unit: str) -> str:
    tag = {"": "1", "m/s": "m_s", "1/s": "per_s", "N s/m": "Ns_m", "N/m": "N_m", "s/m": "s_m"}.get(unit, unit)
    if frac_bits:
        return f"CM_Q{frac_bits}_{tag}"
    return f"CM_X{factor:g}_{tag}".replace(".", "p").replace("-", "m")


def _q(text: str) -> str:
    return '"' + text.replace('"', "'") + '"'


def _num(v: float) -> str:
    return f"{v:.17g}"


def _compu_method(name: str, factor: float, unit: str, offset: float = 0.0) -> list[str]:
    text = f"physical = raw x {factor:.17g}" + (f" + {offset:g}" if offset else "")
    return [
        f"    /begin COMPU_METHOD {name} {_q(text)}",
        f'      LINEAR "%16.9" {_q(unit)}',
        f"      COEFFS_LINEAR {_num(factor)} {_num(offset)}",
        "    /end COMPU_METHOD",
    ]


def _defaults(cal: Calibration) -> dict[str, str]:
    out: dict[str, str] = {}
    for name, value in law_constants(cal).as_dict().items():
        c = layout.characteristic(name)
        vals = value if isinstance(value, tuple) else (value,)
        out[name] = ", ".join(f"{v / 2**c.frac_bits:.9g}" for v in vals)
    tables = fam_tables(cal)
    out["fam_lambda"] = f"{tables.lambda_q24[0] / 2 ** layout.characteristic('fam_lambda').frac_bits:.6g} at z = -1 .. "
    out["fam_lambda"] += f"{tables.lambda_q24[FAM_POINTS // 2] / 2**24:.6g} at z = 0"
    out["fam_kd"] = f"{tables.kd_q14[0] / 2**14:.6g} at z = -1 .. {tables.kd_q14[FAM_POINTS // 2] / 2**14:.6g} at z = 0"
    return out


def _if_data(db_request: int, db_response: int, nominal: int, data: int) -> list[str]:
    return [
        "    /begin IF_DATA XCP",
        "      /begin PROTOCOL_LAYER",
        "        0x0104 2000 2000 0 0 0 0 0 64 64 BYTE_ORDER_MSB_LAST ADDRESS_GRANULARITY_BYTE",
        "        OPTIONAL_CMD GET_COMM_MODE_INFO OPTIONAL_CMD GET_ID OPTIONAL_CMD SET_REQUEST",
        "        OPTIONAL_CMD GET_SEED OPTIONAL_CMD UNLOCK OPTIONAL_CMD SHORT_UPLOAD OPTIONAL_CMD BUILD_CHECKSUM",
        "        OPTIONAL_CMD SHORT_DOWNLOAD OPTIONAL_CMD SET_CAL_PAGE OPTIONAL_CMD GET_CAL_PAGE",
        "        OPTIONAL_CMD COPY_CAL_PAGE OPTIONAL_CMD GET_DAQ_CLOCK OPTIONAL_CMD GET_DAQ_PROCESSOR_INFO",
        "        OPTIONAL_CMD GET_DAQ_RESOLUTION_INFO OPTIONAL_CMD GET_DAQ_EVENT_INFO OPTIONAL_CMD FREE_DAQ",
        "        OPTIONAL_CMD ALLOC_DAQ OPTIONAL_CMD ALLOC_ODT OPTIONAL_CMD ALLOC_ODT_ENTRY",
        "        COMMUNICATION_MODE_SUPPORTED",
        "      /end PROTOCOL_LAYER",
        "      /begin SEGMENT 0 2 0 0 0",
        "        /begin CHECKSUM XCP_CRC_16_CITT MAX_BLOCK_SIZE 1028 /end CHECKSUM",
        "        /begin PAGE 0 ECU_ACCESS_WITH_XCP_ONLY XCP_READ_ACCESS_WITH_ECU_ONLY XCP_WRITE_ACCESS_WITH_ECU_ONLY",
        "        /end PAGE",
        "        /begin PAGE 1 ECU_ACCESS_WITH_XCP_ONLY XCP_READ_ACCESS_WITH_ECU_ONLY XCP_WRITE_ACCESS_NOT_ALLOWED",
        "        /end PAGE",
        "      /end SEGMENT",
        "      /begin DAQ",
        "        DYNAMIC 0 1 0 OPTIMISATION_TYPE_DEFAULT ADDRESS_EXTENSION_FREE IDENTIFICATION_FIELD_TYPE_ABSOLUTE",
        "        GRANULARITY_ODT_ENTRY_SIZE_DAQ_BYTE 63 NO_OVERLOAD_INDICATION",
        "        /begin TIMESTAMP_SUPPORTED 1 SIZE_DWORD UNIT_1US /end TIMESTAMP_SUPPORTED",
        f"        /begin EVENT {_q(EVENT_NAME)} {_q(EVENT_NAME)} 0 DAQ 0xFF 1 6 0xFF /end EVENT",
        "      /end DAQ",
        "      /begin PAG 1 /end PAG",
        "      /begin XCP_ON_CAN",
        f"        0x0104 CAN_ID_MASTER 0x{db_request:X} CAN_ID_SLAVE 0x{db_response:X} BAUDRATE {nominal}",
        f"        /begin CAN_FD MAX_DLC 64 CAN_FD_DATA_TRANSFER_BAUDRATE {data} /end CAN_FD",
        "      /end XCP_ON_CAN",
        "    /end IF_DATA",
    ]


def render(cal: Calibration) -> str:
    db = cc.load_database()
    request = db.get_message_by_name(cc.XCP_REQUEST_MESSAGE).frame_id
    response = db.get_message_by_name(cc.XCP_RESPONSE_MESSAGE).frame_id
    attrs = db.dbc.attributes if db.dbc else {}
    nominal = int(attrs["Baudrate"].value) if "Baudrate" in attrs else 1_000_000
    data = int(attrs["BaudrateCANFD"].value) if "BaudrateCANFD" in attrs else 4_000_000
    defaults = _defaults(cal)

    methods: dict[str, tuple[float, str]] = {}
    for c in layout.CHARACTERISTICS:
        methods.setdefault(_cm_name(c.frac_bits, 1.0, c.unit), (2.0**-c.frac_bits, c.unit))
    for s in layout.signals():
        methods.setdefault(_cm_name(0, s.factor, s.unit), (s.factor, s.unit))
    methods["CM_FAM_Z"] = (2.0 / (FAM_POINTS - 1), "")  # z_k = -1 + k/128: raw axis index k, offset -1

    out = [
        "/* Generated by python -m frac.codegen (frac.codegen.a2l) from host/frac/xcp/layout.py, "
        "host/frac/calibration/default.toml and dbc/frac.dbc. Do not edit. */",
        "ASAP2_VERSION 1 71",
        '/begin PROJECT FRAC "FRAC active-suspension controller"',
        '  /begin HEADER "FRAC ECU, XCP on CAN FD" VERSION "1"',
        "    PROJECT_NO FRAC",
        "  /end HEADER",
        '  /begin MODULE FRAC_ECU "the ECU application with its XCP slave (docs/xcp.md)"',
        '    /begin MOD_COMMON ""',
        "      BYTE_ORDER MSB_LAST",
        "      ALIGNMENT_BYTE 1 ALIGNMENT_WORD 2 ALIGNMENT_LONG 4 ALIGNMENT_INT64 8",
        "    /end MOD_COMMON",
        '    /begin MOD_PAR ""',
        "      NO_OF_INTERFACES 1",
    ]
    for region, name in enumerate(layout.REGION_NAMES):
        kind = "VARIABLES" if region == layout.REGION_MEAS else "DATA"
        mem = "RAM" if region == layout.REGION_MEAS else "FLASH"
        out += [
            f'      /begin MEMORY_SEGMENT {name} "{name.lower()} region of the XCP map" {kind} {mem} INTERN',
            f"        0x{layout.region_address(region):X} {layout.region_length(region)} -1 -1 -1 -1 -1",
            "      /end MEMORY_SEGMENT",
        ]
    out += ["    /end MOD_PAR"]
    out += _if_data(request, response, nominal, data)
    for name, (factor, unit) in sorted(methods.items()):
        out += _compu_method(name, factor, unit, -1.0 if name == "CM_FAM_Z" else 0.0)
    for dt in ("SLONG", "A_INT64"):
        out += [
            f"    /begin RECORD_LAYOUT RL_{dt}",
            f"      FNC_VALUES 1 {dt} ROW_DIR DIRECT",
            "    /end RECORD_LAYOUT",
        ]

    for c in layout.CHARACTERISTICS:
        cm = _cm_name(c.frac_bits, 1.0, c.unit)
        lo, hi = c.raw_min / 2**c.frac_bits, c.raw_max / 2**c.frac_bits
        desc = f"{c.description}; default {defaults[c.name]}"
        kind = "CURVE" if c.is_curve else ("VAL_BLK" if c.count > 1 else "VALUE")
        out.append(f"    /begin CHARACTERISTIC {c.name} {_q(desc)}")
        out.append(f"      {kind} 0x{c.address:X} RL_{c.datatype} 0 {cm} {_num(lo)} {_num(hi)}")
        if c.is_curve:
            out += [
                f"      /begin AXIS_DESCR FIX_AXIS NO_INPUT_QUANTITY CM_FAM_Z {FAM_POINTS} -1 1",
                f"        FIX_AXIS_PAR_DIST 0 1 {FAM_POINTS}",
                "      /end AXIS_DESCR",
            ]
        elif c.count > 1:
            out.append(f"      MATRIX_DIM {c.count}")
        if not c.writable:
            out.append("      READ_ONLY")
        out += [f"      PHYS_UNIT {_q(c.unit)}" if c.unit else "", "    /end CHARACTERISTIC"]
    out = [line for line in out if line]

    for s in layout.signals():
        size = layout.TYPES[s.datatype][1]
        signed = layout.TYPES[s.datatype][2]
        raw_lo, raw_hi = (-(1 << (8 * size - 1)), (1 << (8 * size - 1)) - 1) if signed else (0, (1 << (8 * size)) - 1)
        lo, hi = sorted((raw_lo * s.factor, raw_hi * s.factor))
        out += [
            f"    /begin MEASUREMENT {s.name} {_q(s.description)}",
            f"      {s.datatype} {_cm_name(0, s.factor, s.unit)} 0 0 {_num(lo)} {_num(hi)}",
            f"      ECU_ADDRESS 0x{s.address:X}",
            f"      PHYS_UNIT {_q(s.unit)}" if s.unit else "",
            "    /end MEASUREMENT",
        ]
    out = [line for line in out if line]
    per_corner = [s.name for s in layout.signals()]
    out += [
        '    /begin GROUP FRAC_CORNERS "per-corner measurements of the law" ROOT',
        "      /begin REF_MEASUREMENT",
        *[f"        {name}" for name in per_corner if name.rsplit("_", 1)[-1] in CORNERS],
        "      /end REF_MEASUREMENT",
        "    /end GROUP",
        '    /begin GROUP FRAC_PARAMETERS "the law\'s calibration page" ROOT',
        "      /begin REF_CHARACTERISTIC",
        *[f"        {c.name}" for c in layout.CHARACTERISTICS],
        "      /end REF_CHARACTERISTIC",
        "    /end GROUP",
        "  /end MODULE",
        "/end PROJECT",
        "",
    ]
    return "\n".join(out)


def outputs(cal: Calibration | None = None, out_dir: Path = OUT_DIR) -> dict[Path, str]:
    cal = cal if cal is not None else load_calibration()
    return {out_dir / A2L_NAME: render(cal)}
