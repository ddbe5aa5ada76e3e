"""The one calibration validator: the plausibility table, the consumers' checks at load, and the promise
that a file ``frac calibration`` accepts runs in every command (docs/calibration.md)."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import pytest
from calibration_files import DEFAULT_DATA, DEFAULT_TEXT, with_values, write_calibration
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from frac import cli
from frac.calibration import DEFAULT_CALIBRATION_PATH, CalibrationError, load_calibration, parse_calibration
from frac.calibration.limits import LIMITS


def _numeric_leaves(node: Any, prefix: str = "") -> dict[str, Any]:
    """Dotted key -> value of every leaf the table must cover (fuzzy-set tables as ``<table>.*``)."""
    out: dict[str, Any] = {}
    for key, value in node.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, dict):
            if key.endswith("_sets"):
                out[f"{dotted}.*"] = value
            elif key != "rules":
                out.update(_numeric_leaves(value, dotted + "."))
        elif key not in ("schema_version", "rules"):
            out[dotted] = value
    return out


def test_every_key_has_one_row_and_every_default_lies_inside_it() -> None:
    leaves = _numeric_leaves(DEFAULT_DATA)
    assert set(leaves) == set(LIMITS), "one row per key, no row without a key"
    for key, value in leaves.items():
        row = LIMITS[key]
        lo, hi = row.range()
        if isinstance(value, dict):
            values = [v for tri in value.values() for v in tri]
        elif isinstance(value, list):
            values = value
        elif isinstance(value, str):
            continue  # "vehicle" / "static-share": the derived values are checked at load
        else:
            values = [value]
        assert all(lo <= v <= hi for v in values), f"{key} default {value} outside {lo} .. {hi}"
        assert row.unit is not None and row.reason, key


def _error(changes: dict[str, Any]) -> str:
    with pytest.raises(CalibrationError) as info:
        parse_calibration(with_values(changes))
    message = str(info.value)
    assert "\n" not in message
    return message


# --------------------------------------------------------------------------- the measured defects of issue 13


@pytest.mark.parametrize(
    ("changes", "expected"),
    [
        ({"frac.psi": 1e200}, "'frac.psi' = 1e+200 is outside the allowed range 0 .. 100"),  # was OverflowError
        ({"timing.control_rate_hz": 333}, "'timing.control_rate_hz' = 333 Hz is outside the allowed range 500 .. 2500"),
        ({"timing.control_rate_hz": 1e9}, "'timing.control_rate_hz' = 1e+09 Hz is outside"),  # was an 18 GB process
        ({"timing.plant_substeps": 10**9}, "'timing.plant_substeps' = 1e+09 is outside the allowed range 1 .. 100"),
        ({"actuator.force_limit_n": 5000}, "'actuator.force_limit_n' = 5000 N is outside the allowed range 1 .. 4000"),
        ({"actuator.force_limit_n": 3999.5}, "'actuator.force_limit_n' = 3999.5 N must be a whole number"),
        ({"frac.B1": 1e30}, "'frac.B1' = 1e+30 N s/m is outside the allowed range 0 .. 10000"),
        ({"frac.eps_d": 1e-300}, "'frac.eps_d' = 1e-300 m/s is outside the allowed range 0.0001 .. 1"),
        ({"sensors.deflection_range_m": 1e-9}, "'sensors.deflection_range_m' = 1e-09 m must be 0.16 m"),
        ({"sensors.deflection_range_m": 1e9}, "'sensors.deflection_range_m' = 1e+09 m must be 0.16 m"),
        ({"sensors.velocity_range_m_per_s": 3.0}, "'sensors.velocity_range_m_per_s' = 3 m/s must be 2.5 m/s"),
        ({"frac.schedule.lambda_sets": {"M": [-150.0, -100.0, -50.0], "B": [100.0, 150.0, 200.0],
                                        "VB": [150.0, 200.0, 250.0]}},
         "'frac.schedule.lambda_sets.M[0]' = -150 is outside the allowed range 0 .. 10000"),
        ({"frac.schedule.kd_sets": {"VS": [-400.0, 0.0, 400.0], "S": [800.0, 1200.0, 1600.0],
                                    "M": [1200.0, 1600.0, 2000.0]}},
         "'frac.schedule.kd_sets.VS[0]' = -400 is outside"),
        ({"flc.rules": [["NB", ["NB"], "NM", "NS", "ZE"], *DEFAULT_DATA["flc"]["rules"][1:]]},
         "'flc.rules[0][1]' must name an output set, got ['NB']"),  # was TypeError: unhashable type: 'list'
        ({"vehicle.speed_m_per_s": [20.0]}, "'vehicle.speed_m_per_s' must be a number, got [20.0]"),
        ({"vehicle.unsprung_mass_kg": [60.0, 60.0, 60.0, "60"]}, "'vehicle.unsprung_mass_kg[3]' must be a number"),
        ({"timing.plant_substeps": 2.0}, "'timing.plant_substeps' must be an integer, got 2.0"),
        ({"schema_version": True}, "'schema_version' must be 1, got True"),
        ({"vehicle.sprung_mass_kg": 10**400}, "'vehicle.sprung_mass_kg' = 1000000"),  # was OverflowError in float()
    ],
)  # fmt: skip
def test_the_cases_of_issue_13_are_one_line_naming_key_value_and_range(changes: dict[str, Any], expected: str) -> None:
    assert expected in _error(changes)


@pytest.mark.parametrize(
    ("changes", "expected"),
    [
        # psi and gamma are each plausible; psi^2/gamma does not fit the fixed-point law's Q16.16 (C builder's check)
        ({"frac.psi": 100.0, "frac.gamma": 0.01},
         "frac.psi^2/frac.gamma (psi = 100, gamma = 0.01) = 1e+06 does not fit"),
        # lambda scaled by SF2_lambda beyond Q8.24 (the FAM table builder's check)
        ({"frac.schedule.SF2_lambda": 10.0}, "gives lambda = 2000, outside Q8.24"),
        ({"frac.schedule.SF2_KD": 100.0, "frac.schedule.kd_sets.M": [1200.0, 1600.0, 2000.0]},
             "gives K_D = 160000, outside Q18.14"),
        # light wheels and hard dampers: the plant's RK4 step is unstable at 1 kHz with one sub-step
        ({"vehicle.unsprung_mass_kg": [5.0] * 4, "vehicle.damping_n_s_per_m": [100000.0] * 4},
         "'timing.plant_substeps' = 1 at 'timing.control_rate_hz' = 1000 Hz: RK4 step"),
        # "static-share" derives M0 from the geometry: held against the M0 row too
        ({"vehicle.sprung_mass_kg": 45000.0, "vehicle.cg_to_front_axle_m": 0.1, "vehicle.cg_to_left_side_m": 0.1},
         'frac.nominal_mass_kg[0]'),
        ({"frac.rho_hat_initial": 20.0, "frac.rho_hat_max": 10.0},
         "'frac.rho_hat_initial' = 20 must not exceed 'frac.rho_hat_max' = 10"),
    ],
)  # fmt: skip
def test_limits_across_keys_are_the_consumers_own_checks_made_at_load(changes: dict[str, Any], expected: str) -> None:
    assert expected in _error(changes)


def test_non_utf8_file_is_one_line_naming_the_byte(tmp_path: Path) -> None:
    path = tmp_path / "latin1.toml"
    path.write_bytes(DEFAULT_TEXT.replace("# FRAC calibration", "# FRAC calibration \xe9t\xe9").encode("latin-1"))
    with pytest.raises(CalibrationError, match=r"not UTF-8 text \(byte 0xe9 at offset 19\)"):
        load_calibration(path)  # was UnicodeDecodeError in every command


def test_byte_order_mark_is_not_content(tmp_path: Path) -> None:
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + DEFAULT_TEXT.encode("utf-8"))
    assert load_calibration(path) == load_calibration()  # was "not valid TOML"


def test_a_directory_or_a_huge_file_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(CalibrationError, match="cannot read calibration file"):
        load_calibration(tmp_path)
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * (2 << 20))
    with pytest.raises(CalibrationError, match="larger than 1024 KiB"):
        load_calibration(big)


@pytest.mark.parametrize(
    ("changes", "expected"),
    [
        ({"frac.B1": 1e30}, "'frac.B1' = 1e+30 N s/m is outside the allowed range 0 .. 10000 N s/m (robust gain of "
                            "eq. 13; Q16.16 of the fixed-point law: < 32768)"),  # frac-fixed crashed, hil one line
        # frac hil used to exit 0 with empty metrics and "error": null, simulate with WeightingError
        ({"timing.control_rate_hz": 333}, "'timing.control_rate_hz' = 333 Hz is outside the allowed range 500 .. 2500 "
                                          "Hz (ISO 2631 Wk metrics need >= 5 x 100 Hz; above 2.5 kHz the DBC's frames "
                                          "of one period would not fit the CAN FD bus with margin (frac busload))"),
    ],
)  # fmt: skip
def test_every_command_refuses_a_bad_file_with_the_same_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], changes: dict[str, Any], expected: str
) -> None:
    bad = write_calibration(tmp_path / "bad.toml", changes)
    lines = set()
    for command in (["calibration"], ["simulate"], ["frf"], ["sweep"], ["hil"], ["frontier"], ["report"]):
        out = ["--out", str(tmp_path / command[0])] if command[0] != "calibration" else []
        rc = cli.main([*command, "--calibration", str(bad), *out])
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2 and len(err) == 1, (command, err)
        lines.add(err[0])
        assert not (tmp_path / command[0]).exists(), "nothing is created for a refused file"
    assert lines == {f"frac: error: {bad}: {expected}"}


# --------------------------------------------------------------------------- accepted <=> every command runs

#: plausible extremes, one key at a time (each accepted by the loader); more in the slow corpus below
EDGES: list[dict[str, Any]] = [
    {"timing.control_rate_hz": 500.0},
    {"timing.control_rate_hz": 2500.0},
    {"timing.plant_substeps": 100},
    {"actuator.force_limit_n": 1.0},
    {"vehicle.sprung_mass_kg": 50.0},
    {"vehicle.unsprung_mass_kg": [5.0] * 4},
    {"vehicle.tyre_stiffness_n_per_m": [5e6] * 4},
    {"vehicle.speed_m_per_s": 100.0},
    {"frac.psi": 100.0},
    {"frac.B1": 10000.0},
    {"frac.eps_d": 1e-4, "frac.eps_p": 1e-4},
    {"frac.alpha1": 10.0, "frac.rho_hat_max": 25.0, "frac.rho_hat_initial": 25.0},
    {"frac.reference_time_constant_s": 7.9},
    {"frac.schedule.SF1_per_s": 10000.0},
]
EDGES_SLOW: list[dict[str, Any]] = [
    {key: (LIMITS[key].range()[i] if not isinstance(DEFAULT_DATA_VALUE, list) else [LIMITS[key].range()[i]] * 4)}
    for key, DEFAULT_DATA_VALUE in (
        (k, v) for k, v in _numeric_leaves(DEFAULT_DATA).items() if not k.endswith("*") and not k.startswith("sensors")
    )
    for i in (0, 1)
]  # fmt: skip


def _every_command_runs(tmp_path: Path, cal_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    common = ["--calibration", str(cal_file), "--duration", "0.05", "--quiet", "--no-plots", "--road-option",
              "start_m=0"]  # fmt: skip
    for name, args in (("frac", ["simulate", "--controller", "frac,frac-fixed"]), ("hil", ["hil"])):
        rc = cli.main([*args, *common, "--out", str(tmp_path / name)])
        err = capsys.readouterr().err
        assert rc == 0, (cal_file.read_text()[:0], args, err)


def _check_equivalence(tmp_path: Path, changes: dict[str, Any], capsys: pytest.CaptureFixture[str]) -> bool:
    cal_file = write_calibration(tmp_path / "cal.toml", changes)
    rc = cli.main(["calibration", "--calibration", str(cal_file)])
    err = capsys.readouterr().err
    if rc == 0:
        _every_command_runs(tmp_path, cal_file, capsys)
        return True
    assert rc == 2 and err.startswith("frac: error:"), err
    rc_sim = cli.main(["simulate", "--calibration", str(cal_file), "--out", str(tmp_path / "refused")])
    assert rc_sim == 2 and capsys.readouterr().err == err, "simulate refuses with frac calibration's line"
    return False


@pytest.mark.firmware
@pytest.mark.parametrize("changes", EDGES, ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()))
def test_a_file_the_validator_accepts_runs_in_simulate_frac_fixed_and_hil(
    tmp_path: Path, changes: dict[str, Any], capsys: pytest.CaptureFixture[str]
) -> None:
    assert _check_equivalence(tmp_path, changes, capsys), "the edges of the table are accepted"


@pytest.mark.slow
@pytest.mark.firmware
@pytest.mark.parametrize("changes", EDGES_SLOW, ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()))
def test_every_bound_of_the_table_is_accepted_everywhere_or_refused_by_a_consumer(
    tmp_path: Path, changes: dict[str, Any], capsys: pytest.CaptureFixture[str]
) -> None:
    _check_equivalence(tmp_path, changes, capsys)


@st.composite
def _mutations(draw: st.DrawFn) -> dict[str, Any]:
    keys = [k for k in _numeric_leaves(DEFAULT_DATA) if not k.endswith("*") and not k.startswith("sensors")]
    out: dict[str, Any] = {}
    for key in draw(st.lists(st.sampled_from(keys), min_size=1, max_size=3, unique=True)):
        lo, hi = LIMITS[key].range()
        if LIMITS[key].whole:
            v: float = draw(st.integers(int(lo), int(hi)))
        elif lo > 0:
            v = math.exp(draw(st.floats(math.log(lo), math.log(hi))))
        else:
            v = draw(st.floats(lo, hi))
        v = v if draw(st.integers(0, 9)) else draw(st.sampled_from([-1.0, 0.0, 1e30, -1e30, hi * 1.01 + 1]))
        out[key] = [v] * 4 if isinstance(DEFAULT_DATA_VALUE_OF(key), list) else v
    return out


def DEFAULT_DATA_VALUE_OF(key: str) -> Any:
    node: Any = DEFAULT_DATA
    for part in key.split("."):
        node = node[part]
    return node


@pytest.mark.slow
@pytest.mark.firmware
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(changes=_mutations())
def test_random_mutations_accepted_run_everywhere_refused_are_refused_everywhere(
    tmp_path_factory: pytest.TempPathFactory, changes: dict[str, Any], capsys: pytest.CaptureFixture[str]
) -> None:
    _check_equivalence(tmp_path_factory.mktemp("mut"), changes, capsys)


def test_the_default_calibration_loads_unchanged() -> None:
    """The validator refuses nothing of the shipped file and changes no value (metrics stay identical)."""
    data = tomllib.loads(DEFAULT_CALIBRATION_PATH.read_text(encoding="utf-8"))
    assert parse_calibration(data) == parse_calibration(data, check_consumers=False) == load_calibration()


def test_a_damping_above_the_split_without_a_split_is_refused_and_missing_split_keys_mean_no_split() -> None:
    msg = _error({"frac.damping_split_hz": 0.0})  # the default's C0_hi differs from its C0
    assert "'frac.damping_split_hz' is 0 (no split)" in msg
    doc = with_values({})
    del doc["frac"]["damping_split_hz"], doc["frac"]["nominal_damping_above_split_n_s_per_m"]
    g = parse_calibration(doc).frac  # a calibration written before the split: the paper's damper term
    assert g.damping_split_hz == 0.0 and g.nominal_damping_above_split_n_s_per_m == g.nominal_damping_n_s_per_m
