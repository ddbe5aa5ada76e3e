"""frac replay (log -> ECU -> same commands), frac compare pairing frac with frac-fixed, help defaults, progress."""

from __future__ import annotations

import argparse
import io
import json
import re
from pathlib import Path

import pytest

from frac.cli import build_parser
from frac.cli import main as frac_main
from frac.pairing import pair_controllers
from frac.progress import close_open_bars, progress_bar

DEFAULT_TOML = Path(__file__).resolve().parents[2] / "host" / "frac" / "calibration" / "default.toml"


@pytest.fixture(scope="module")
def hil_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("hil") / "hil"
    assert frac_main(["hil", "--road", "bump", "--duration", "0.6", "--no-plots", "--quiet", "--out", str(out)]) == 0
    return out


def test_replay_of_a_hil_log_is_bit_exact(hil_run: Path, tmp_path: Path) -> None:
    assert frac_main(["replay", str(hil_run / "bus.log"), "--out", str(tmp_path)]) == 0
    rep = json.loads((tmp_path / "replay.json").read_text())
    hil = json.loads((hil_run / "hil.json").read_text())
    assert rep["identical"] and rep["mismatched"] == {}
    assert rep["recorded"]["ActuatorCmd"] == rep["replayed"]["ActuatorCmd"] == hil["harness"]["actuator_commands"]
    assert rep["ecu_counters"]["bad_crc"] == 0 and rep["ecu_counters"]["cycle_counter"] == 600


def test_replay_detects_a_calibration_change(hil_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = DEFAULT_TOML.read_text()
    changed = re.sub(r"^SF2_lambda = [0-9.]+ ", "SF2_lambda = 0.08 ", text, count=1, flags=re.M)
    assert changed != text
    cal = tmp_path / "stiffer.toml"
    cal.write_text(changed)
    rc = frac_main(["replay", str(hil_run / "bus.log"), "--calibration", str(cal), "--out", str(tmp_path / "r")])
    rep = json.loads((tmp_path / "r" / "replay.json").read_text())
    assert rc == 1 and not rep["identical"]
    assert rep["mismatched"]["ActuatorCmd"] > 0 and rep["max_force_difference_n"] >= 1.0
    assert "ActuatorCmd #" in rep["first_mismatch"]
    # a tolerance above the measured difference accepts it; exit 0
    tol = str(rep["max_force_difference_n"])
    other = rep["mismatched"].keys() - {"ActuatorCmd"}
    rc = frac_main(["replay", str(hil_run / "bus.log"), "--calibration", str(cal), "--tolerance-n", tol,
                    "--out", str(tmp_path / "r2")])  # fmt: skip
    assert rc == (1 if other else 0)
    capsys.readouterr()


@pytest.mark.parametrize(("args", "message"), [(["nope.log"], "not found"), (["x.txt"], "not found")])
def test_replay_bad_input_is_one_line(args: list[str], message: str, tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    assert frac_main(["replay", *[str(tmp_path / a) for a in args], "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and err[0].startswith("frac: error:")


def test_compare_pairs_frac_with_frac_fixed(hil_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sim = tmp_path / "sim"
    assert frac_main(["simulate", "--controller", "frac", "--road", "bump", "--duration", "0.6", "--no-plots",
                      "--quiet", "--out", str(sim)]) == 0  # fmt: skip
    capsys.readouterr()
    assert frac_main(["compare", str(sim), str(hil_run)]) == 0
    out = capsys.readouterr()
    assert "pairing frac with frac-fixed" in out.err
    assert "frac (sim)" in out.out and "frac-fixed (hil)" in out.out
    worst = float(re.search(r"largest relative difference of a headline metric: ([\d.e+-]+) %", out.out).group(1))
    assert worst < 5.0  # the fixed-point law tracks the float law (docs/fixed-point.md)


def test_pairing_rules() -> None:
    assert pair_controllers(["passive", "frac"], ["frac"]) == ([("frac", "frac")], [])
    pairs, notes = pair_controllers(["passive", "frac"], ["frac-fixed"])
    assert pairs == [("frac", "frac-fixed")] and len(notes) == 1
    assert pair_controllers(["pid"], ["frac-fixed"]) == ([], [])


def _all_parsers(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    out = [parser]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                out += _all_parsers(child)
    return out


def test_help_states_each_default_once() -> None:
    for p in _all_parsers(build_parser()):
        text = p.format_help()
        flat = re.sub(r"\s+", " ", text)
        assert "(default: None)" not in flat, p.prog
        for block in re.split(r"\n  (?=-)", text):  # one option's help
            mentions = re.findall(r"\bdefault\b(?!\.toml)", block, flags=re.I)
            assert len(mentions) <= 1, (p.prog, block)


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_on_a_terminal_shows_eta_and_simulated_seconds() -> None:
    out = _Tty()
    report = progress_bar("frac", simulated_s=2.0, stream=out)
    for i in range(11):
        report(i / 10)
    text = out.getvalue()
    assert "100.0%" in text and "2/2s sim" in text and "<00:00" in text  # remaining time shown
    assert text.endswith("\n")


def test_progress_piped_is_a_few_plain_lines() -> None:
    out = io.StringIO()
    report = progress_bar("frac", simulated_s=2.0, stream=out)
    for i in range(1001):
        report(i / 1000)
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    assert len(lines) == 5 and lines[-1].startswith("  frac: 100% after")


def test_interrupted_bar_is_closed_on_its_own_line() -> None:
    out = _Tty()
    report = progress_bar("frac", simulated_s=2.0, stream=out)
    report(0.3)
    close_open_bars()
    assert out.getvalue().endswith("\n")


def test_quiet_prints_nothing_on_stderr(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert frac_main(["simulate", "--controller", "passive", "--duration", "0.2", "--no-plots", "--quiet",
                      "--out", str(tmp_path)]) == 0  # fmt: skip
    out = capsys.readouterr()
    assert out.err == "" and "wrote" in out.out
