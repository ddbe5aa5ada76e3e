"""Hostile input to the ``frac`` command: random argv drawn from every sub-command's own options, random
mutations of the default calibration, random bytes as files. Whatever comes in: no traceback, one of the
documented exit codes (frac.cli.EXIT_CODES) and never 70 (an internal error), one ``error:`` line with
exit 2, and a results folder that says whether its run completed.

Every run is held to ``--max-hours`` 0.0005 (1.8 s estimated) and its ECU answer wait to a few
seconds, so an example either runs briefly or is refused by the resource estimate: the default test
takes well under a minute on two cores; ``pytest --slow -m slow`` runs the long version.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any
from unittest import mock

import pytest
from calibration_files import DEFAULT_DATA, toml_text, with_values
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from frac import cli
from frac.calibration.limits import LIMITS
from frac.can_contract import default_dbc_path
from frac.hil.faults import FAULT_KINDS
from frac.results_dir import read_manifest

pytestmark = pytest.mark.firmware  # frac-fixed and frac hil load the C library
TIME_CAP = ["--max-hours", "0.0005"]
NUMBERS = ["0", "-1", "nan", "inf", "-inf", "1e-9", "1e9", "1e300", "0.02", "0.05", "0.3", "1", "3", "x", "", "1,2",
           "0x10", "1e-300", "-0.0"]  # fmt: skip
SHORT = ["0.02", "0.05", "0.1"]
#: options that make a command's run short enough to pass the time cap (drawn options come after and win)
FEASIBLE = {
    "simulate": ["--duration", "0.05", "--controller", "passive,frac-fixed"],
    "sweep": ["--duration", "0.05", "--payload-kg", "0,200"],
    "hil": ["--duration", "0.05"],
    "frf": ["--excitation", "heave", "--controller", "passive", "--f-min", "8", "--f-max", "16", "--per-octave", "1"],
}


#: commands whose real run takes longer than the time cap allows and that have no --max-hours (``frac report``: a
#: minute at least): their options, calibrations, checks and results folder are fuzzed, the work itself is this stub
STUBBED = {"report": "frac.report.build.build_report"}


def _stub_report(cals: Any, names: Any, cfg: Any, out: Any, *rest: Any) -> None:
    out.write_text("index.html", "<!doctype html><title>stub</title>\n")


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = cli.build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(sub.choices)


SUBPARSERS = _subparsers()


class Files:
    """The files an example may point at, made once per session: good, bad and random ones."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.random = root / "random.bin"
        self.random.write_bytes(os.urandom(300))
        self.default = root / "default.toml"
        self.default.write_text(toml_text(DEFAULT_DATA))
        self.run_ok = root / "run_ok"
        assert cli.main(["simulate", "--controller", "passive,frac", "--duration", "0.05", "--quiet", "--no-plots",
                         "--out", str(self.run_ok)]) == 0  # fmt: skip
        self.run_killed = root / "run_killed"  # as SIGKILL leaves it
        self.run_killed.mkdir()
        manifest = json.loads((self.run_ok / "run.json").read_text())
        (self.run_killed / "run.json").write_text(json.dumps({**manifest, "status": "running", "pid": 999999}))
        (self.run_killed / "metrics.json").write_text((self.run_ok / "metrics.json").read_text())
        self.junk_dir = root / "junk"
        self.junk_dir.mkdir()
        for name in ("metrics.json", "run.json", "timeseries_frac.npz"):
            (self.junk_dir / name).write_bytes(os.urandom(200))
        self.n = 0

    def fresh(self) -> Path:
        self.n += 1
        return self.root / f"out{self.n}"


_FILES: list[Files] = []


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> Files:
    f = Files(tmp_path_factory.mktemp("fuzz"))
    _FILES[:] = [f]
    return f


# --------------------------------------------------------------------------- strategies


@st.composite
def calibration_file(draw: st.DrawFn) -> str:
    f = _FILES[0]
    kind = draw(st.sampled_from(["default", "mutated", "mutated", "random", "missing", "dir", "bom"]))
    if kind == "default":
        return str(f.default)
    if kind == "random":
        return str(f.random)
    if kind == "missing":
        return str(f.root / "nope.toml")
    if kind == "dir":
        return str(f.root)
    path = Path(tempfile.mkstemp(suffix=".toml", dir=f.root)[1])
    if kind == "bom":
        path.write_bytes(b"\xef\xbb\xbf" + toml_text(DEFAULT_DATA).encode())
        return str(path)
    key = draw(st.sampled_from([k for k in LIMITS if not k.endswith("*")] + ["flc.rules", "frac.schedule.rules"]))
    value = draw(st.one_of(
        st.floats(allow_nan=True, allow_infinity=True), st.integers(-(10**20), 10**20), st.text(max_size=5),
        st.lists(st.floats(-1e6, 1e6), max_size=5), st.sampled_from([..., True, [["NB"]], {"a": 1}, 10**400]),
    ))  # fmt: skip
    try:
        path.write_text(toml_text(with_values({key: value})))
    except (TypeError, KeyError):
        path.write_text(toml_text(DEFAULT_DATA).replace("= ", "= [", 1))
    return str(path)


def _fault_spec() -> st.SearchStrategy[str]:
    kinds = st.sampled_from([*FAULT_KINDS, "explode"])
    pairs = st.sampled_from(["corner=FL", "corner=all", "corner=XX", "message=TesterCmd", "t=0.01-0.02", "t=0.01-",
                             "t=nan", "t=inf", "t=5-6", "t=0.02-0.01", "cycles=3-9", "cycles=9-", "every=2", "every=0",
                             "by=3", "copies=2", "length=12", "length=8", "signal=Velocity", "value=0.1", "value=9",
                             "value=nan", "per_cycle=50", "ids=0x400-0x4FF", "ids=zz", "oops"])  # fmt: skip
    return st.builds(lambda k, ps: f"{k}:{','.join(ps)}", kinds, st.lists(pairs, max_size=5))


def _value(action: argparse.Action, draw: st.DrawFn) -> list[str]:
    """The argv words of one option (empty: not given)."""
    f = _FILES[0]
    opt = action.option_strings[0] if action.option_strings else ""
    if isinstance(action, argparse._StoreTrueAction):
        return [opt] if opt else []
    if isinstance(action, argparse.BooleanOptionalAction):
        return [draw(st.sampled_from(action.option_strings))]
    dest = action.dest
    if dest == "out":
        word = draw(st.sampled_from(["fresh", "fresh", "fresh", "existing", "file"]))
        path = {"fresh": f.fresh(), "existing": f.run_ok, "file": f.random}[word]
        return [opt, str(path)] + (["--overwrite"] if word == "existing" and draw(st.booleans()) else [])
    if dest == "calibration":
        n = draw(st.integers(1, 2)) if action.nargs == "+" else 1
        return [opt, *(draw(calibration_file()) for _ in range(n))]
    if dest in ("dbc", "ecu"):
        return [opt, draw(st.sampled_from([str(f.random), str(default_dbc_path()), "/nonexistent", "/bin/true"]))]
    if dest in ("a", "b"):
        return [draw(st.sampled_from([str(f.run_ok), str(f.run_killed), str(f.junk_dir), str(f.random), "/nope"]))]
    if dest == "fault":
        return [w for _ in range(draw(st.integers(1, 2))) for w in (opt, draw(_fault_spec()))]
    if dest == "tester":
        spec = draw(st.sampled_from(["0.01:reset", "0.01:mode=passive", "1e9:reset", "nan:reset", "x", "0.02:mode=x"]))
        return [opt, spec]
    if dest == "road_option":
        spec = draw(st.sampled_from(["start_m=0", "height_m=0.08", "height_m=nan", "seed=3", "road_class=Z", "x",
                                     "length_m=1e12", "frequency_hz=1e9", "colour=red"]))  # fmt: skip
        return [opt, spec]
    if dest == "controller":
        names = ["passive", "frac", "frac-fixed", "pid,flc", "nope", "", ",", "frac-fixed-gains"]
        return [opt, draw(st.sampled_from(names))]
    if dest == "duration":
        return [opt, draw(st.sampled_from([*SHORT, *SHORT, *NUMBERS]))]
    if action.choices is not None:
        choice = draw(st.sampled_from([*map(str, action.choices), "bogus"]))
        return [opt, choice] if opt else [choice]
    text = draw(st.one_of(st.sampled_from(NUMBERS), st.floats(allow_nan=True).map(repr), st.text(max_size=8)))
    return [opt, text] if opt else [text]


@st.composite
def argv(draw: st.DrawFn) -> list[str]:
    command = draw(st.sampled_from(sorted(SUBPARSERS)))
    parser = SUBPARSERS[command]
    actions = [a for a in parser._actions if not isinstance(a, argparse._HelpAction)]
    positional = [a for a in actions if not a.option_strings]
    optional = [a for a in actions if a.option_strings and a.dest not in ("max_hours", "max_memory_gb", "overwrite")]
    words: list[str] = [command]
    if command in FEASIBLE and draw(st.integers(0, 3)):
        words += FEASIBLE[command]
    for a in positional:
        words += _value(a, draw)
    for a in draw(st.lists(st.sampled_from(optional), max_size=6, unique_by=lambda a: a.dest)) if optional else []:
        words += _value(a, draw)
    if any(a.dest == "out" for a in optional) and "--out" not in words:
        words += ["--out", str(_FILES[0].fresh())]
    if any(a.dest == "response_timeout" for a in optional):
        words += ["--response-timeout", "0.5"]  # a silent ECU is a timeout, not a long wait
    if any(a.dest == "max_hours" for a in actions):
        words += TIME_CAP
    if any(a.dest == "quiet" for a in actions):
        words.append("--quiet")
    return words


def _check(words: list[str]) -> None:
    out, err = io.StringIO(), io.StringIO()
    stub = mock.patch(STUBBED[words[0]], _stub_report) if words and words[0] in STUBBED else contextlib.nullcontext()
    with stub, contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc: Any = cli.main(words)
        except SystemExit as exc:  # argparse: --help, or an option it refuses
            rc = exc.code
    text = err.getvalue()
    assert "Traceback" not in text and "Traceback" not in out.getvalue(), (words, text)
    assert rc in (0, 1, 2), (words, rc, text)
    assert rc != 1 or words[0] == "compare", (words, text)
    errors = [line for line in text.splitlines() if ": error:" in line]
    if rc == 2:
        assert len(errors) == 1 and errors[0] == text.strip().splitlines()[-1], (words, text)
    if "--out" in words:
        folder = Path(words[words.index("--out") + 1])
        if folder.is_dir() and folder != _FILES[0].run_ok:
            doc = read_manifest(folder)
            if doc is not None:
                assert doc["status"] == ("complete" if rc == 0 else "failed"), (words, doc["status"], text)


@pytest.mark.filterwarnings("ignore")
@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@given(words=argv())
def test_random_command_lines_never_trace_back(files: Files, words: list[str]) -> None:
    _check(words)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore")
@settings(max_examples=1500, deadline=None, suppress_health_check=list(HealthCheck))
@given(words=argv())
def test_random_command_lines_never_trace_back_long(files: Files, words: list[str]) -> None:
    _check(words)


def test_an_internal_error_is_one_line_and_70_and_debug_shows_the_trace(monkeypatch, capsys) -> None:
    monkeypatch.setattr(cli, "_cmd_roads", lambda args: 1 // 0)
    assert cli.main(["roads"]) == cli.EXIT_INTERNAL
    err = capsys.readouterr().err
    assert err.startswith("frac: internal error: ZeroDivisionError: integer division or modulo by zero - this is a bug")
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert cli.main(["--debug", "roads"]) == cli.EXIT_INTERNAL
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and err.strip().splitlines()[-1].startswith("frac: internal")


def test_the_fuzz_draws_from_every_command() -> None:
    names = {a.dest for a in SUBPARSERS["frf"]._actions}
    assert {"simulate", "frf", "sweep", "hil", "frontier", "report", "compare", "calibration"} <= set(SUBPARSERS)
    assert {"payload_kg", "passes", "max_step_db", "overwrite", "max_hours"} <= names
    assert "overwrite" in {a.dest for a in SUBPARSERS["report"]._actions}


def test_argparse_errors_are_one_line(capsys) -> None:
    with pytest.raises(SystemExit) as info:
        cli.main(["simulate", "--duration", "x"])
    assert info.value.code == 2
    assert capsys.readouterr().err == ("frac simulate: error: argument --duration: invalid float value: 'x' "
                                       "(see 'frac simulate --help')\n")  # fmt: skip


@pytest.mark.parametrize(
    "words",
    [
        # found by the long fuzz run: the ramp's default duration at 1e-292 m/s was a 293-digit int (TypeError)
        ["hil", "--speed", "9.965573988622596e-292", "--out", "{out}", "--response-timeout", "0.5", "--quiet"],
        ["simulate", "--road", "bump", "--road-option", "length_m=1e308", "--road-option", "start_m=1e308", "--out",
         "{out}"],
        ["frontier", "--speed", "1e-300", "--out", "{out}"],
        # a run shorter than one control period: the HIL plant node's warm-up indexed an empty recording
        ["hil", "--external-ecu", "--interface", "virtual", "--duration", "1e-9", "--out", "{out}", "--quiet"],
        ["simulate", "--duration", "0.001", "--out", "{out}", "--quiet"],  # metrics of one sample
        # the commands of issues 14-15 under the same rules (frac report's work stubbed: STUBBED)
        ["frf", "--payload-kg", "nan", "--out", "{out}", "--quiet"],
        ["frf", "--payload-kg", "0,1e9", "--excitation", "heave", "--f-min", "8", "--f-max", "16", "--out", "{out}"],
        ["frf", "--passes", "1000", "--out", "{out}", "--quiet"],
        ["frf", "--per-octave", "inf", "--out", "{out}", "--quiet"],
        ["frf", "--f-min", "0.001", "--f-max", "50", "--per-octave", "100", "--out", "{out}", "--quiet"],
        ["report", "--workers", "100000", "--out", "{out}", "--quiet"],
        ["report", "--quick", "--out", "{out}", "--quiet"],
    ],
)  # fmt: skip
def test_what_the_fuzzing_found_stays_fixed(files: Files, words: list[str]) -> None:
    _check([w.replace("{out}", str(files.fresh())) for w in words])
