"""Every command block of README.md and docs/ is checked against the program it documents.

The rules (docs/install.md, "Documentation that is tested"):

- every ``frac`` command in a shell block (```` ```sh ````, ```` ```bash ````, ```` ```console ```` or an
  unlabelled fence) must be accepted by the real ``frac`` parser (:func:`frac.cli.build_parser`):
  a renamed command, a removed option or a bad choice in the docs fails here;
- the documented record -> replay -> decode sequence of docs/hil.md runs as written;
- every ```` ```python ```` block is an example and runs as written, in an empty folder; an API synopsis
  that is not Python (signatures, a sketch with ``...``) is fenced ```` ```text ```` instead.

Commands that need a bus, a cluster, root or minutes (``frac hil --interface socketcan``, ``frac tune``,
``frac report``) are parsed, not run; each of them is run by its own test or CI stage.
"""

from __future__ import annotations

import contextlib
import io
import re
import runpy
import shlex
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from frac.cli import build_parser
from frac.cli import main as frac_main

ROOT = Path(__file__).resolve().parents[2]
DOC_FILES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
SHELL_FENCES = {"", "sh", "bash", "console", "shell"}
FRAC_PROGRAMS = {"frac", ".venv/bin/frac", "/tmp/frac-venv/bin/frac"}
SEPARATORS = {"&&", "||", ";", "|", ">", ">>", "<", "&"}
_FENCE = re.compile(r"^\s*```(\w*)\s*$")


@dataclass(frozen=True)
class Block:
    path: Path
    line: int  # first line of the block's body (1-based)
    fence: str
    lines: tuple[str, ...]

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


@dataclass(frozen=True)
class DocCommand:
    where: str
    text: str  # the command as written (continuations joined, comment removed)
    argv: tuple[str, ...]  # the arguments after the program name


def fenced_blocks(path: Path) -> Iterator[Block]:
    """The fenced code blocks of a Markdown file, in order."""
    fence: str | None = None
    start = 0
    body: list[str] = []
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        m = _FENCE.match(line)
        if fence is None:
            if m:
                fence, start, body = m.group(1), number + 1, []
        elif line.strip().startswith("```"):
            yield Block(path, start, fence, tuple(body))
            fence = None
        else:
            body.append(line)


def _logical_lines(block: Block) -> Iterator[tuple[int, str]]:
    """The block's lines with ``\\`` continuations joined, a leading ``$ `` prompt removed."""
    pending, first = "", 0
    for offset, raw in enumerate(block.lines):
        text = raw.strip()
        if not pending:
            first = block.line + offset
        if text.endswith("\\"):
            pending += text[:-1] + " "
            continue
        joined = (pending + text).strip()
        pending = ""
        if joined.startswith("$ "):
            joined = joined[2:]
        if joined:
            yield first, joined


def _segments(tokens: list[str]) -> Iterator[list[str]]:
    """Simple commands of a shell line: split at ``&&``, ``|``, ``;`` and at redirections."""
    current: list[str] = []
    skip_next = False
    for token in tokens:
        if skip_next:  # the file of a redirection
            skip_next = False
            continue
        if token in SEPARATORS:
            if current:
                yield current
            current = []
            skip_next = token in {">", ">>", "<"}
            continue
        current.append(token)
    if current:
        yield current


def frac_commands(path: Path) -> list[DocCommand]:
    """Every ``frac`` invocation in the shell blocks of ``path``."""
    return [c for block in fenced_blocks(path) if block.fence in SHELL_FENCES for c in _commands_in(block)]


def _commands_in(block: Block) -> list[DocCommand]:
    found: list[DocCommand] = []
    for line, text in _logical_lines(block):
        lexer = shlex.shlex(text, posix=True, punctuation_chars=";&|<>")
        lexer.whitespace_split = True
        lexer.commenters = "#"
        try:
            tokens = list(lexer)
        except ValueError:  # not shell (an output listing with a stray quote)
            continue
        for segment in _segments(tokens):
            while segment and re.fullmatch(r"[A-Z_][A-Z0-9_]*=.*", segment[0]):
                segment = segment[1:]  # FOO=1 frac ...
            if segment and segment[0] in FRAC_PROGRAMS:
                where = f"{block.path.relative_to(ROOT)}:{line}"
                found.append(DocCommand(where, shlex.join(segment), tuple(segment[1:])))
    return found


DOC_COMMANDS = [c for p in DOC_FILES for c in frac_commands(p)]
PYTHON_BLOCKS = [b for p in DOC_FILES for b in fenced_blocks(p) if b.fence == "python"]


def test_the_scan_finds_the_documented_commands() -> None:
    # the scanner itself: a change that made it see nothing would make every case below vanish
    assert len(DOC_COMMANDS) >= 20
    wheres = {c.where.split(":")[0] for c in DOC_COMMANDS}
    assert {"docs/hil.md", "docs/tuning.md", "docs/report.md", "docs/montecarlo.md", "docs/install.md"} <= wheres
    texts = {c.text for c in DOC_COMMANDS}
    assert "/tmp/frac-venv/bin/frac simulate --controller frac-fixed --duration 1" in texts  # after "cd /tmp &&"
    assert "frac montecarlo --print-example" in texts  # before "> study.toml"
    assert {b.where.split(":")[0] for b in PYTHON_BLOCKS} >= {"docs/frontier.md", "docs/hil.md", "docs/roads.md"}


def test_the_scanner_splits_shell_lines() -> None:
    block = Block(ROOT / "README.md", 1, "sh", (
        "$ FRAC_X=1 frac simulate \\",
        "    --duration 2   # two seconds",
        "cd /tmp && .venv/bin/frac roads > roads.txt | tee x",
        "echo frac simulate",
    ))  # fmt: skip
    lines = list(_logical_lines(block))
    assert lines[0] == (1, "FRAC_X=1 frac simulate  --duration 2   # two seconds")
    assert lines[1][0] == 3
    assert [(c.where, c.argv) for c in _commands_in(block)] == [
        ("README.md:1", ("simulate", "--duration", "2")),
        ("README.md:3", ("roads",)),
    ]


class _ParserError(Exception):
    pass


def _parse(argv: tuple[str, ...]) -> None:
    parser = build_parser()
    err = io.StringIO()

    def fail(message: str) -> None:
        raise _ParserError(message)

    for action in parser._actions:  # every sub-parser reports instead of exiting
        choices = getattr(action, "choices", None)
        if isinstance(choices, dict):
            for sub in choices.values():
                sub.error = fail  # type: ignore[method-assign]
    parser.error = fail  # type: ignore[method-assign]
    with contextlib.redirect_stderr(err):
        args = parser.parse_args(list(argv))
    assert getattr(args, "func", None) is not None, "no command"


@pytest.mark.parametrize("command", DOC_COMMANDS, ids=[c.where for c in DOC_COMMANDS])
def test_every_documented_frac_command_is_accepted_by_the_parser(command: DocCommand) -> None:
    try:
        _parse(command.argv)
    except _ParserError as exc:
        pytest.fail(f"{command.where}: `{command.text}` is refused by frac: {exc}")


def test_a_wrong_option_in_the_docs_would_be_caught() -> None:
    # the check above can fail: an option that does not exist, a choice that does not exist
    with pytest.raises(_ParserError, match="unrecognized"):
        _parse(("simulate", "--no-such-option"))
    with pytest.raises(_ParserError, match="invalid choice"):
        _parse(("simulte",))


def _documented(prefix: str, where: str) -> DocCommand:
    hits = [c for c in DOC_COMMANDS if c.where.startswith(where) and c.text.startswith(prefix)]
    assert hits, f"{where} no longer documents `{prefix}`: update this test with the docs"
    return hits[0]


def test_record_replay_and_decode_run_as_documented(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    """docs/hil.md: record a HIL run, replay its bus log against the same firmware, decode it with cantools."""
    monkeypatch.chdir(tmp_path)
    record = _documented("frac hil --road bump --duration 1 --out results/hil", "docs/hil.md")
    replay = _documented("frac replay results/hil/bus.log --out results/replay", "docs/hil.md")
    assert frac_main(list(record.argv)) == 0
    assert frac_main(list(replay.argv)) == 0  # "same firmware + calibration: identical, exit 0"
    capsys.readouterr()
    hil_md = (ROOT / "docs" / "hil.md").read_text()
    assert "python -m cantools decode dbc/frac.dbc < results/hil/bus.log" in hil_md
    with (tmp_path / "results" / "hil" / "bus.log").open("rb") as log:
        decoded = subprocess.run([sys.executable, "-m", "cantools", "decode", "dbc/frac.dbc"], cwd=ROOT, stdin=log,
                                 capture_output=True, text=True, timeout=600, check=True)  # fmt: skip
    # every frame of the contract that the run sent is decoded by name, none left as raw bytes
    for name in ("SensorFL(", "SensorRR(", "ActuatorCmd(", "EcuStatus("):
        assert name in decoded.stdout, name
    assert "Unknown frame" not in decoded.stdout


def test_the_documented_study_example_is_a_valid_study(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """docs/montecarlo.md: ``frac montecarlo --print-example > study.toml`` gives a study the command accepts."""
    from frac.montecarlo.spec import EXAMPLE, PARAMETERS, load_spec

    command = _documented("frac montecarlo --print-example", "docs/montecarlo.md")
    assert frac_main(list(command.argv)) == 0
    study = tmp_path / "study.toml"
    study.write_text(capsys.readouterr().out)
    spec = load_spec(study)
    assert spec.cars > 0 and set(spec.distributions) == set(PARAMETERS)  # "every parameter", as the doc says
    assert study.read_text().strip() == EXAMPLE.strip()


@pytest.mark.parametrize("block", PYTHON_BLOCKS, ids=[b.where for b in PYTHON_BLOCKS])
def test_every_python_example_in_the_docs_runs(block: Block, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    script = tmp_path / "example.py"
    script.write_text("\n".join(block.lines) + "\n")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        try:
            runpy.run_path(str(script), run_name="__main__")
        except Exception as exc:  # the docs' example is broken: say where
            pytest.fail(f"{block.where}: the example fails: {type(exc).__name__}: {exc}")
