"""The SIL binding (frac.sil) and the generators behind it.

Layout check and its failure path, raw units against the DBC, run-time parameters against the
generated C, generated files reproducible and fresh, user calibrations in SIL, batch
independence, modes, one-line errors, and property tests over raw inputs inside and far
outside the sensor ranges (full int16).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import re
import subprocess
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from frac import can_contract as cc
from frac.calibration import DEFAULT_CALIBRATION_PATH, load_calibration, parse_calibration
from frac.codegen import REPO_ROOT, calibration_header, fam_tables
from frac.codegen import __main__ as codegen_main
from frac.codegen.calibration_header import F, FirmwareParamError, law_constants
from frac.controllers import ControllerError, FracController
from frac.sil import abi, library, quantise
from frac.sil.law import FixedFracController, law_library

CAL = load_calibration()
INT16 = st.integers(min_value=-32768, max_value=32767)


def _cal_with(**changes: object):
    """The default calibration with dotted keys replaced, e.g. ``actuator.force_limit_n=1500.0``."""
    data = tomllib.loads(DEFAULT_CALIBRATION_PATH.read_text(encoding="utf-8"))
    data = copy.deepcopy(data)
    for key, value in changes.items():
        *path, leaf = key.split("__")
        d = data
        for p in path:
            d = d[p]
        d[leaf] = value
    return parse_calibration(data, source="<test>")


@pytest.fixture(scope="module")
def lib() -> library.SilLibrary:
    return law_library()


# --------------------------------------------------------------------------- layout


@pytest.mark.firmware
def test_library_layout_matches_the_binding(lib):
    library.check_layout(lib)  # raises on any difference
    exported = lib.abi()
    assert exported == abi.expected_abi()
    assert exported["sizeof(frac_controller)"] <= 1024  # four corners of state within the 1 KiB RAM budget
    assert exported["FRAC_FAM_POINTS"] == 257


@pytest.mark.firmware
@pytest.mark.parametrize(
    ("key", "delta"),
    [("frac_corner.sigma", 4), ("sizeof(frac_params)", 8), ("FRAC_F_SIGMA", 1), ("FRAC_PARAMS_VERSION", 1)],
)
def test_wrong_expected_layout_raises_layout_error(lib, key, delta):
    wrong = abi.expected_abi()
    wrong[key] += delta
    with pytest.raises(library.SilLayoutError, match=re.escape(key)) as info:
        library.check_layout(lib, wrong)
    assert "\n" not in str(info.value)
    missing = abi.expected_abi()
    missing["frac_corner.not_a_field"] = 0
    with pytest.raises(library.SilLayoutError, match="not_a_field"):
        library.check_layout(lib, missing)


# --------------------------------------------------------------------------- raw units


@pytest.mark.firmware
def test_raw_conversion_constants_follow_the_dbc_within_1e_9(lib):
    scaling = quantise.sensor_scaling()
    db = cc.load_database()
    for corner in cc.CORNERS:
        sensor = db.get_message_by_name(cc.SENSOR_MESSAGES[corner])
        assert tuple(sensor.get_signal_by_name(n).scale for n in ("Deflection", "DeflectionRate", "Velocity")) == (
            scaling.lsbs)  # fmt: skip
    have = lib.abi()
    force = db.get_message_by_name(cc.ACTUATOR_MESSAGE).get_signal_by_name("ForceFL")
    assert (force.scale, force.length, force.is_signed, force.maximum) == (1, 13, True, have["FRAC_FORCE_RAW_MAX"])
    # C constants: round(LSB * 2^(F + shift)), relative error < 1e-9, below 2^31
    for name, lsb, bits in (
        ("DEFLECTION", scaling.deflection_lsb_m, F["FRAC_F_DELTA"]),
        ("RATE", scaling.rate_lsb_m_s, F["FRAC_F_RATE"]),
    ):
        mul, shift = have[f"FRAC_RAW_{name}_MUL"], have[f"FRAC_RAW_{name}_SHIFT"]
        exact = lsb * 2.0 ** (bits + shift)
        assert mul < 2**31 and abs(mul - exact) / exact < 1e-9, name


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.one_of(
            st.floats(-0.2, 0.2, allow_nan=False),
            st.integers(-40000, 40000).map(lambda k: (k + 0.5) * 5e-6),  # exact ties of the deflection LSB
            st.integers(-40000, 40000).map(lambda k: (k + 0.5) * 1e-4),
            st.floats(-1e3, 1e3, allow_nan=False),
        ),
        min_size=3,
        max_size=3,
    )
)
def test_quantiser_rounds_like_cantools(values):
    d, r, v = values
    raw = quantise.quantise_sensors(np.array([d]), np.array([r]), np.array([v]))[0]
    msg = cc.load_database().get_message_by_name(cc.SENSOR_MESSAGES["RR"])
    expect = [cc.physical_to_raw(msg.get_signal_by_name(n), x)[0] for n, x in
              (("Deflection", d), ("DeflectionRate", r), ("Velocity", v))]  # fmt: skip
    assert raw.tolist() == expect


def test_quantiser_rejects_non_finite_values():
    with pytest.raises(ControllerError, match="non-finite"):
        quantise.quantise_sensors(np.array([np.nan]), np.array([0.0]), np.array([0.0]))


@pytest.mark.firmware
def test_c_input_conversion_of_every_raw_value(lib):
    raw = np.repeat(np.arange(-32768, 32768, dtype=np.int16)[:, None], 3, axis=1).copy()
    out = np.zeros(raw.shape, dtype=np.int32)
    lib.cdll.frac_sil_inputs_from_raw(raw.ctypes.data, raw.shape[0], out.ctypes.data)
    scaling = quantise.sensor_scaling()
    err_d = np.max(np.abs(out[:, 0] - raw[:, 0] * scaling.deflection_lsb_m * 2.0 ** F["FRAC_F_DELTA"]))
    err_v = np.max(np.abs(out[:, 2] - raw[:, 2] * scaling.velocity_lsb_m_s * 2.0 ** F["FRAC_F_RATE"]))
    assert err_d <= 0.62 and err_v <= 0.62, (err_d, err_v)


# --------------------------------------------------------------------------- parameters and generated files


def _generated_initialisers() -> dict[str, list[int]]:
    text = (REPO_ROOT / "firmware/generated/frac_calibration.c").read_text(encoding="utf-8")
    out = {}
    for name, body in re.findall(r"^\s+\.(\w+) = (.+?),\s*/\*", text, flags=re.M):
        out[name] = [int(x) for x in re.findall(r"-?\d+", body.replace("INT64_C", ""))]
    return out


def _generated_table(name: str) -> list[int]:
    text = (REPO_ROOT / "firmware/generated/frac_fam_tables.c").read_text(encoding="utf-8")
    body = re.search(rf"{name}\[FRAC_FAM_POINTS\] = \{{(.*?)\}};", text, flags=re.S)
    assert body is not None
    return [int(x) for x in re.findall(r"-?\d+", body.group(1))]


def test_runtime_parameters_equal_the_generated_default():
    c = law_constants(CAL).as_dict()
    gen = _generated_initialisers()
    for name, value in c.items():
        assert gen[name] == (list(value) if isinstance(value, tuple) else [value]), name
    t = fam_tables.fam_tables(CAL)
    assert _generated_table("frac_fam_lambda") == list(t.lambda_q24)
    assert _generated_table("frac_fam_kd") == list(t.kd_q14)
    # a few constants by value
    assert c["force_limit"] == 4000 << 16
    g = CAL.frac
    assert c["beta"] == round((1 - np.exp(-1e-3 / g.reference_time_constant_s)) * 2**31)
    assert c["beta_c"] == round((1 - np.exp(-2 * np.pi * g.damping_split_hz * 1e-3)) * 2**31) > 0
    assert c["k0"] == tuple(round(k * 2**12) for k in g.nominal_stiffness_n_per_m)
    assert c["c0_hi"] == tuple(round(x * 2**12) for x in g.nominal_damping_above_split_n_s_per_m)


def test_generated_files_are_reproducible_and_up_to_date(capsys):
    first = {**fam_tables.outputs(), **calibration_header.outputs()}
    again = {**fam_tables.outputs(), **calibration_header.outputs()}
    assert first == again
    for path, text in first.items():
        line = text.splitlines()[0]
        first_line = r"/\* Generated by python -m frac\.codegen\.\w+ from host/frac/calibration/default\.toml\. "
        assert re.match(first_line, line), line
        assert not re.search(r"\b20\d\d-\d\d-\d\d\b|\d\d:\d\d:\d\d", text), f"timestamp in {path.name}"
    assert calibration_header.stale(first) == []
    assert codegen_main.main(["--check"]) == 0
    capsys.readouterr()


def test_codegen_check_names_a_stale_file(monkeypatch, capsys):
    files = codegen_main.all_outputs()
    target = REPO_ROOT / "firmware/generated/frac_fam_tables.c"
    files[target] = files[target] + "/* edited */\n"
    monkeypatch.setattr(codegen_main, "all_outputs", lambda: files)
    assert codegen_main.main(["--check"]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "firmware/generated/frac_fam_tables.c" in err
    assert "frac_calibration" not in err


def test_unrepresentable_calibration_values_raise_one_line_errors():
    # built in memory past the loader (which refuses all four at load, tests/python/test_calibration.py):
    # law_constants keeps its own checks for API callers
    force = lambda f: dataclasses.replace(CAL, actuator=dataclasses.replace(CAL.actuator, force_limit_n=f))  # noqa: E731
    gains = lambda **kw: dataclasses.replace(CAL, frac=dataclasses.replace(CAL.frac, **kw))  # noqa: E731
    with pytest.raises(FirmwareParamError, match="force_limit_n"):
        law_constants(force(4000.5))
    with pytest.raises(FirmwareParamError, match="force_limit_n"):
        law_constants(force(5000.0))
    with pytest.raises(FirmwareParamError, match="reference_time_constant_s"):
        law_constants(gains(reference_time_constant_s=0.005))  # 1/tau = 200 > Q8.24
    with pytest.raises(FirmwareParamError, match="eps_p") as info:
        law_constants(gains(eps_p=1.5))
    assert "\n" not in str(info.value)


@pytest.mark.firmware
def test_user_calibration_runs_in_sil_without_regenerating():
    cal = _cal_with(actuator__force_limit_n=1500.0, frac__B1=20.0, frac__constant_kd_n_s_per_m=900.0)
    fix = FixedFracController(cal, 1, mode="constant-gains")
    ref = FracController(cal, 1, mode="constant-gains")
    raw = np.array([[[2000, 1000, 500], [-1500, -300, 200], [600, 2500, -1200], [16000, 20000, -20000]]], np.int16)
    d, r, v = quantise.raw_to_physical(raw)
    for _ in range(20):
        u_fix = fix.step_raw(raw)
        u_ref = ref.step(d, r, v)
        assert np.max(np.abs(u_fix - u_ref)) <= 0.5 + 1e-3
    assert u_fix[0, 3] == 1500  # this calibration's limit, not the default's 4000
    assert np.all(fix.status()[0, 3] & abi.STATUS_FORCE_LIMITED)
    assert fix.diagnostics()["kd_n_s_per_m"][0, 0] == 900.0


# --------------------------------------------------------------------------- controller behaviour


@pytest.mark.firmware
def test_batch_of_cars_equals_independent_single_cars():
    rng = np.random.default_rng(5)
    n = 3
    batch = FixedFracController(CAL, n)
    singles = [FixedFracController(CAL, 1) for _ in range(n)]
    for _ in range(200):
        d = rng.normal(0, 0.02, (n, 4))
        r = rng.normal(0, 0.3, (n, 4))
        v = rng.normal(0, 0.1, (n, 4))
        u = batch.step(d, r, v)
        for k, s in enumerate(singles):
            np.testing.assert_array_equal(u[k], s.step(d[k : k + 1], r[k : k + 1], v[k : k + 1])[0])
    np.testing.assert_array_equal(batch.raw_states()["rho_hat"][1], singles[1].raw_states()["rho_hat"][0])


@pytest.mark.firmware
def test_modes_reset_and_diagnostics():
    c = FixedFracController(CAL, 2)
    d, r, v = np.full((2, 4), 0.01), np.full((2, 4), 0.1), np.full((2, 4), 0.05)
    for _ in range(50):
        u = c.step(d, r, v)
    assert np.all(u != 0)
    diag = c.diagnostics()
    assert set(diag) >= {"sigma_m_s", "lambda_per_s", "kd_n_s_per_m", "rho_hat", "rho_d_n", "force_unsat_n"}
    assert all(a.shape == (2, 4) for a in diag.values())
    assert np.all(diag["rho_hat"] > 0)
    states = c.states()
    c.reset_adaptation()
    after = c.states()
    assert np.all(after["rho_hat"] == 0) and np.all(after["sigma_integral_m"] == 0)
    np.testing.assert_array_equal(after["q_m_s"], states["q_m_s"])
    c.set_mode("passive")  # the commanded forces ramp to passive's 0 N at OUTPUT_RAMP_N per step (output stage)
    for _ in range(int(np.ceil(np.abs(u).max() / abi.OUTPUT_RAMP_N))):
        nxt = c.step(d, r, v)
        assert np.all(np.abs(nxt - u) <= abi.OUTPUT_RAMP_N) and np.all(np.abs(nxt) <= np.abs(u))
        u = nxt
    assert np.all(c.step(d, r, v) == 0)
    with pytest.raises(ControllerError, match="unknown FRAC mode"):
        c.set_mode("sport")
    c.reset()
    assert np.all(c.states()["q_m_s"] == 0)
    with pytest.raises(ControllerError, match="shape"):
        c.step(np.zeros((1, 4)), np.zeros((1, 4)), np.zeros((1, 4)))


def test_missing_library_and_failing_build_give_one_line_errors(monkeypatch, tmp_path):
    monkeypatch.setenv(library.LIBRARY_ENV_VAR, str(tmp_path / "nope.so"))
    with pytest.raises(library.SilError, match="FRAC_SIL_LIBRARY") as info:
        library.find_library()
    assert "\n" not in str(info.value)
    monkeypatch.setattr(library.shutil, "which", lambda name: None)
    with pytest.raises(library.SilError, match="cmake not found"):
        library.build_library(tmp_path / "b")
    monkeypatch.setattr(library.shutil, "which", lambda name: "/usr/bin/cmake")

    def failing(cmd, **kwargs):
        err = "CMake Error at x.cmake:3:\n  boom\n"
        return subprocess.CompletedProcess(cmd, 1, stdout="-- configuring\n", stderr=err)

    monkeypatch.setattr(library.subprocess, "run", failing)
    with pytest.raises(library.SilError, match="CMake Error") as info:
        library.build_library(tmp_path / "b")
    assert "\n" not in str(info.value)


@pytest.mark.firmware
def test_frac_simulate_cli_runs_the_c_law_in_the_loop(tmp_path, capsys):
    from frac.cli import main
    from frac.road import make_road
    from frac.simulate import simulate

    rc = main(["simulate", "--controller", "frac-fixed", "--duration", "0.5", "--road-option", "start_m=1",
               "--out", str(tmp_path), "--no-plots", "--quiet"])  # fmt: skip
    capsys.readouterr()
    assert rc == 0
    with np.load(tmp_path / "timeseries_frac-fixed.npz") as ts:
        forces = ts["force_commanded_n"]
    direct = simulate(CAL, "frac-fixed", make_road("ramp", CAL.vehicle, start_m=1.0), 0.5)
    np.testing.assert_array_equal(forces, direct.signals["force_commanded_n"])
    # the actuator frame's integer newtons, inside the DBC range, and the law acts on the ramp
    assert np.array_equal(forces, np.rint(forces)) and np.max(np.abs(forces)) <= abs_limit_n()
    assert np.max(np.abs(forces)) > 50.0
    metrics = json.loads((tmp_path / "metrics.json").read_text())["controllers"]["frac-fixed"]
    assert metrics["force_peak_n_max"] == pytest.approx(np.max(np.abs(direct.signals["force_applied_n"])))


def abs_limit_n() -> float:
    return float(law_constants(CAL).force_limit) / 2**16


# --------------------------------------------------------------------------- properties over raw inputs

Q_MAX = 3.2768 * 2 ** F["FRAC_F_QV"]  # |q| <= full-scale velocity
R_MAX = 0.16384 * 2 ** F["FRAC_F_DELTA"]  # |r| <= full-scale deflection
IN_RANGE = st.tuples(st.integers(-32000, 32000), st.integers(-25000, 25000), st.integers(-25000, 25000))
ANY = st.tuples(INT16, INT16, INT16)
EXTREME = st.tuples(*(st.sampled_from([-32768, 32767, 0, -1]) for _ in range(3)))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    steps=st.lists(st.lists(st.one_of(IN_RANGE, ANY, EXTREME), min_size=4, max_size=4), min_size=1, max_size=80),
    repeat=st.integers(1, 400),
    mode=st.sampled_from(["fuzzy", "constant-gains", "passive"]),
)
@pytest.mark.firmware
def test_property_any_raw_inputs_give_bounded_force_and_states_in_range(steps, repeat, mode):
    c = FixedFracController(CAL, 1, mode=mode)
    limits = law_constants(CAL)
    for k in range(len(steps) * 3):
        raw = np.array([steps[k % len(steps)]], dtype=np.int16)
        for _ in range(repeat if k == len(steps) else 1):  # hold one frame for a while
            u = c.step_raw(raw)
            assert np.all(np.abs(u) <= 4000)
            if mode == "passive":
                assert np.all(u == 0)
    s = c.raw_states()
    assert np.all(np.abs(s["q"]) <= Q_MAX) and np.all(np.abs(s["r"]) <= R_MAX)
    assert np.all((s["rho_hat"] >= 0) & (s["rho_hat"] <= limits.rho_hat_max))
    assert np.all((s["s_int"] >= 0) & (s["s_int"] <= limits.s_max))
    assert np.all(np.abs(s["z"]) <= 2**30)
    assert np.all((c.status() & (abi.STATUS_SATURATED | abi.STATUS_DIV_BY_ZERO | abi.STATUS_DOMAIN)) == 0)
    assert all(np.all(np.isfinite(a)) for a in c.diagnostics().values())


@settings(max_examples=40, deadline=None)
@given(
    values=st.lists(st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False), min_size=12, max_size=12),
    scale=st.sampled_from([1e-3, 1e-1, 1.0, 1e3]),
)
@pytest.mark.firmware
def test_property_float_inputs_far_outside_the_ranges_are_saturated_not_crashed(values, scale):
    c = FixedFracController(CAL, 1)
    a = np.array(values).reshape(3, 1, 4) * scale
    for _ in range(30):
        u = c.step(a[0], a[1], a[2])
        assert np.all(np.abs(u) <= 4000) and np.all(u == np.rint(u))


def test_binding_constants_match_the_c_header():
    text = (REPO_ROOT / "firmware/include/frac_law.h").read_text(encoding="utf-8")
    for name, bits in F.items():
        assert re.search(rf"#define {name} {bits}u\b", text), name
    for name, value in quantise.raw_conversion().items():
        assert re.search(rf"#define {name} {value}u?\b", text), name
