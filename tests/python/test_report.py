"""``frac report``: the page builds, opens in a real browser without a broken image or a console error, has every
section and a filled row for every claim; claims are quoted verbatim; two calibrations sit side by side.

The page is built once per module: in the default test set (CI) with :data:`CI_REPORT` — every section,
figure and claim of the real report, with records and grids cut to the bone (about a minute on two
cores); with ``--slow`` with ``frac report --quick``. The browser is Debian's ``chromium`` (installed by
.ci/setup.sh); without it the browser test is skipped, unless CI is set.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import replace
from html.parser import HTMLParser
from pathlib import Path

import matplotlib
import matplotlib.image
import numpy as np
import pytest

from frac.calibration import DEFAULT_CALIBRATION_PATH
from frac.cli import main
from frac.frf.closed_loop import DwellSettings
from frac.frontier.measure import STANDARD_CASES
from frac.report.claims import CLAIMS, FAILS, HOLDS, PARTLY
from frac.report.cli import make_report
from frac.report.config import QUICK
from frac.report.sections import FIGURES

SECTIONS = ("scenario", "ramp", "frf", "mass", "random", "frontier", "claims", "evidence")
VERDICTS = (HOLDS, PARTLY, FAILS)
WINDOW = (1280, 1600)


#: the report of the default test set: QUICK on one road with 4 s records, a 2-per-octave grid, short dwells (the HIL
#: run long enough to reach the ramp, so that SIL = HIL is checked on a loaded actuator)
CI_REPORT = replace(QUICK, name="ci", road_cases=(STANDARD_CASES[0],), random_duration_s=4.0, frf_per_octave=2.0,
                    frf_settings=DwellSettings(settle_s=1.0, periods=2), fixed_random_duration_s=0.5)  # fmt: skip


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory, pytestconfig: pytest.Config) -> Path:
    out = tmp_path_factory.mktemp("report")
    if pytestconfig.getoption("--slow"):
        assert main(["report", "--quick", "--quiet", "--out", str(out)]) == 0
    else:
        make_report([None], out, CI_REPORT, command="frac report")
    return out


#: the second report: smaller still (one road, shorter records), through the Python entry point of ``frac report``
SMALL = replace(QUICK, name="small", road_cases=(STANDARD_CASES[0],), random_duration_s=8.0, frf_per_octave=3.0,
                hil_duration_s=0.6, fixed_random_duration_s=1.0)  # fmt: skip


@pytest.fixture(scope="module")
def two_calibrations(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A small report of the default calibration beside a copy with a 30 % larger K_D output scale."""
    d = tmp_path_factory.mktemp("two")
    stiffer = d / "stiffer.toml"
    text = DEFAULT_CALIBRATION_PATH.read_text(encoding="utf-8")
    stiffer.write_text(re.sub(r"(?m)^SF2_KD = 1\.0", "SF2_KD = 1.3", text), encoding="utf-8")
    assert "SF2_KD = 1.3" in stiffer.read_text()
    out = d / "out"
    make_report([DEFAULT_CALIBRATION_PATH, stiffer], out, SMALL)
    return out, stiffer


class _Page(HTMLParser):
    """Sections, images, links and claim rows of the page, as a browser would see them."""

    def __init__(self) -> None:
        super().__init__()
        self.sections: list[str] = []
        self.images: list[str] = []
        self.urls: list[str] = []
        self.claim_rows: dict[str, list[str]] = {}
        self.body_attrs: dict[str, str | None] = {}
        self._row: str | None = None
        self._cell: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if tag == "body":
            self.body_attrs = a
        if tag == "section" and a.get("data-section"):
            self.sections.append(str(a["data-section"]))
        if tag == "img":
            self.images.append(str(a.get("src")))
        for key in ("src", "href"):
            if a.get(key):
                self.urls.append(str(a[key]))
        if tag == "tr" and a.get("data-claim"):
            self._row = str(a["data-claim"])
            self.claim_rows[self._row] = []
        if tag == "td" and self._row is not None:
            self._cell = []

    def handle_endtag(self, tag: str) -> None:
        if tag == "td" and self._row is not None and self._cell is not None:
            self.claim_rows[self._row].append(" ".join("".join(self._cell).split()))
            self._cell = None
        if tag == "tr":
            self._row = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)


def _parse(html: str) -> _Page:
    p = _Page()
    p.feed(html)
    return p


def _chromium() -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed (.ci/setup.sh installs Debian's chromium)")
        pytest.skip("chromium is not installed (.ci/setup.sh installs it)")
    return exe


def _browser(page: Path, *args: str) -> subprocess.CompletedProcess[str]:
    with tempfile.TemporaryDirectory(prefix="frac-chromium-") as profile:
        return subprocess.run(
            [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={profile}",
             "--enable-logging=stderr", "--v=0", "--virtual-time-budget=10000", "--hide-scrollbars",
             f"--window-size={WINDOW[0]},{WINDOW[1]}", *args, page.resolve().as_uri()],
            capture_output=True, text=True, timeout=180, check=False,
        )  # fmt: skip


# ---------------------------------------------------------------------------------------------- files


def test_every_figure_is_written_as_png_and_svg_and_inline(report: Path) -> None:
    page = _parse((report / "index.html").read_text(encoding="utf-8"))
    assert len(page.images) == len(FIGURES)
    assert all(src.startswith("data:image/png;base64,") for src in page.images)
    for spec in FIGURES:
        pixels = matplotlib.image.imread(report / f"{spec.stem}.png")
        assert pixels.shape[0] > 200 and pixels.shape[1] > 600, spec.stem
        assert float(np.std(pixels[..., :3])) > 0.02, f"{spec.stem} is a blank canvas"
        svg = (report / f"{spec.stem}.svg").read_text(encoding="utf-8")
        assert svg.lstrip().startswith("<?xml") and "<svg" in svg and "</svg>" in svg, spec.stem


def test_page_needs_no_network(report: Path) -> None:
    page = _parse((report / "index.html").read_text(encoding="utf-8"))
    outside = [u for u in page.urls if re.match(r"^[a-z]+://", u) or u.startswith("//")]
    assert outside == []
    local = [u for u in page.urls if not u.startswith(("#", "data:"))]
    assert local and all((report / u).is_file() for u in local), "links beside the page point at its own files"


def test_manifest_says_complete_and_lists_the_files(report: Path) -> None:
    run = json.loads((report / "run.json").read_text())
    assert run["status"] == "complete" and run["command"] == "report"
    assert run["settings"]["configuration"] in {"quick", CI_REPORT.name}
    assert {f["name"] for f in run["files"]} == {p.name for p in report.iterdir() if p.name != "run.json"}
    assert all(f["sha256"] and f["bytes"] == (report / f["name"]).stat().st_size for f in run["files"])
    assert len(run["calibrations"]) == 1 and len(run["calibrations"][0]["sha256"]) == 64


# ---------------------------------------------------------------------------------------------- the browser


def test_page_opens_in_chromium_without_broken_image_or_console_error(report: Path) -> None:
    proc = _browser(report / "index.html", "--dump-dom")
    assert proc.returncode == 0, proc.stderr[-2000:]
    console = [line for line in proc.stderr.splitlines() if "CONSOLE" in line or "Uncaught" in line]
    assert console == [], console
    dom = _parse(proc.stdout)
    assert dom.body_attrs.get("data-broken-images") == "0", "the page's own image check did not pass"
    assert tuple(dom.sections) == SECTIONS
    assert len(dom.images) == len(FIGURES)


def test_screenshot_shows_the_page(report: Path, tmp_path: Path) -> None:
    shot = tmp_path / "report.png"
    proc = _browser(report / "index.html", f"--screenshot={shot}")
    assert proc.returncode == 0 and shot.is_file(), proc.stderr[-2000:]
    pixels = matplotlib.image.imread(shot)
    assert pixels.shape[:2] == (WINDOW[1], WINDOW[0])
    assert float(np.std(pixels[..., :3])) > 0.05, "the screenshot is blank"


# ---------------------------------------------------------------------------------------------- content


def test_every_claim_row_is_filled(report: Path) -> None:
    page = _parse((report / "index.html").read_text(encoding="utf-8"))
    assert sorted(page.claim_rows, key=int) == [str(c.number) for c in CLAIMS]
    for number, cells in page.claim_rows.items():
        claim = CLAIMS[int(number) - 1]
        assert cells[1].strip("“”") == claim.quote
        verdict_cell = cells[4]
        verdict = next((v for v in VERDICTS if verdict_cell.startswith(v + " ")), None)
        assert verdict is not None, (number, verdict_cell)
        measured = verdict_cell[len(verdict) :]
        assert re.search(r"\d", measured), f"claim {number} has no measured figure: {verdict_cell!r}"
    doc = json.loads((report / "report.json").read_text())
    assert len(doc["claims"]) == len(CLAIMS)
    assert all(o["verdict"] in VERDICTS for c in doc["claims"] for o in c["outcomes"])


def test_sil_and_hil_agree_bit_for_bit_in_the_report(report: Path) -> None:
    h = json.loads((report / "report.json").read_text())["sil_vs_hil"]
    assert h["max_force_difference_n"] == 0.0 and h["differing_cycles"] == 0 and h["body_states_equal"]
    assert h["peak_force_n"] > 100.0, "the HIL scenario must load the actuators, else equality says nothing"


def test_fixed_point_law_tracks_the_float_one_in_the_report(report: Path) -> None:
    doc = json.loads((report / "report.json").read_text())
    for runs in doc["fixed_vs_float"].values():
        for r in runs:
            assert r["max_force_difference_n"] <= 2.0 and r["peak_force_n"] > 100.0, r
    for err in doc["fam_table_error"].values():
        assert err["lambda"] <= 1e-4 and err["kd"] <= 1e-4


def test_claims_are_quoted_verbatim_from_the_paper() -> None:
    from frac.codegen import REPO_ROOT

    seeds = [REPO_ROOT.parent / "shared" / "seed", REPO_ROOT.parents[1] / "shared" / "seed", Path("/work/shared/seed")]
    texts = [p.read_text(encoding="utf-8") for d in seeds if d.is_dir() for p in sorted(d.glob("*.txt"))]
    if not texts:
        pytest.skip("the paper's text (shared/seed) is not beside this checkout")
    paper = " ".join(" ".join(texts).split())
    missing = [c.number for c in CLAIMS if " ".join(c.quote.split()) not in paper]
    assert missing == [], f"claims not found verbatim in the paper: {missing}"


@pytest.mark.slow
def test_two_calibrations_side_by_side(two_calibrations: tuple[Path, Path]) -> None:
    out, _stiffer = two_calibrations
    html = (out / "index.html").read_text(encoding="utf-8")
    page = _parse(html)
    assert tuple(page.sections) == SECTIONS
    for cells in page.claim_rows.values():
        assert len(cells) == 4 + 2 + 1, "one verdict column per calibration"
        assert all(any(c.startswith(v) for v in VERDICTS) for c in cells[4:6])
    doc = json.loads((out / "report.json").read_text())
    assert doc["series"][3:5] == ["FRAC (default)", "FRAC (stiffer)"]
    per_cal = [c["outcomes"] for c in doc["claims"] if len(c["outcomes"]) == 2]
    assert per_cal and any(a["measured"] != b["measured"] for a, b in per_cal), "the two FRACs measure the same"
    run = json.loads((out / "run.json").read_text())
    assert len({c["sha256"] for c in run["calibrations"]}) == 2
    # the paper's table flags the changed scale factor in the second calibration only
    row = re.search(r"<tr><td class=\"text\">App\. B</td><td class=\"text\">SF2_KD</td>.*?</tr>", html)
    assert row is not None and row.group(0).count('class="differs"') == 1 and row.group(0).endswith(
        '<td class="differs">1.3</td></tr>'
    )


# ---------------------------------------------------------------------------------------------- errors


def test_bad_calibration_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["report", "--quick", "--out", str(tmp_path / "o"), "--calibration", str(tmp_path / "nope.toml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("frac: error: calibration file not found")
    other = tmp_path / "other.toml"
    other.write_text(DEFAULT_CALIBRATION_PATH.read_text().replace("sprung_mass_kg = 1000.0", "sprung_mass_kg = 900.0"))
    assert main(["report", "--quick", "--out", str(tmp_path / "o"), "--calibration", str(DEFAULT_CALIBRATION_PATH),
                 "--calibration", str(other)]) == 2  # fmt: skip
    assert "another vehicle" in capsys.readouterr().err


def test_report_figures_leave_the_global_backend_alone() -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from frac.report.canvas import new_figure

    before = matplotlib.get_backend()
    fig = new_figure((4, 3))
    fig.subplots().plot([0, 1], [0, 1])
    assert isinstance(fig.canvas, FigureCanvasAgg)
    assert matplotlib.get_backend() == before


def test_a_folder_with_a_report_is_refused_without_overwrite(report: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = {p.name: p.stat().st_mtime_ns for p in report.iterdir()}
    assert main(["report", "--quick", "--quiet", "--out", str(report)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is not empty" in err[0] and "--overwrite" in err[0]
    assert {p.name: p.stat().st_mtime_ns for p in report.iterdir()} == before, "the refused run touched the folder"
