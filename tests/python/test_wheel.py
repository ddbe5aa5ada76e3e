"""FRAC outside its checkout: sdist -> wheel -> a fresh venv in a temporary folder -> the commands that need C.

The sdist is built from this checkout by scikit-build-core, the wheel from that sdist (so the sdist is
proven complete: firmware sources, generated C, DBC, CMake files), and the wheel installed with pip into a
new venv. The venv gets the checkout's third-party packages through a ``.pth`` line instead of from PyPI
(no network in the test; pip's resolver is not what is tested), never the checkout's ``frac``. Every
command runs from a working directory with no ``dbc/`` and no ``build/`` in it or its parents.

One cold CMake build (~15 s on 2 cores) and one numba compile in the new venv (~25 s): about 40 s of CPU,
so it runs in CI's python stage (not marked slow: an installable package is a requirement, issue 12).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import tarfile
from pathlib import Path

import pytest

from frac.cli import main as frac_main

ROOT = Path(__file__).resolve().parents[2]
ENV_OVERRIDES = ("FRAC_SIL_LIBRARY", "FRAC_ECU", "FRAC_DBC", "PYTHONPATH", "NUMBA_CACHE_DIR")


def _run(cmd: list[str | Path], cwd: Path, timeout: float = 900.0) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ENV_OVERRIDES}
    return subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)  # fmt: skip


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(venv, working directory): a venv with the wheel built from a fresh sdist, and an empty folder."""
    pytest.importorskip("scikit_build_core")
    tmp = tmp_path_factory.mktemp("wheel")
    dist = tmp / "dist"
    r = _run([sys.executable, "-c", f"import scikit_build_core.build as b; print(b.build_sdist({str(dist)!r}))"], ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    sdist = dist / r.stdout.strip().splitlines()[-1]
    with tarfile.open(sdist) as tar:
        names = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    for needed in ("dbc/frac.dbc", "firmware/generated/frac_can.c", "firmware/generated/frac_calibration.c",
                   "firmware/ports/linux/frac_ecu_main.c", "host/frac/calibration/default.toml", "CMakeLists.txt"):
        assert needed in names, f"sdist lacks {needed}"
    r = _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-build-isolation", "--no-deps", "--no-index",
              "-w", dist, sdist], tmp)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    (wheel,) = dist.glob("frac-*.whl")
    venv = tmp / "venv"
    r = _run([sys.executable, "-m", "venv", "--without-pip", venv], tmp)  # the checkout's pip installs into it
    assert r.returncode == 0, r.stderr
    site = Path(_run([venv / "bin" / "python", "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                     tmp).stdout.strip())  # fmt: skip
    (site / "zz_frac_test_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    r = _run([sys.executable, "-m", "pip", "--python", venv / "bin" / "python", "install", "-q", "--no-deps",
              "--no-index", wheel], tmp)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    work = tmp / "elsewhere"
    work.mkdir()
    return venv, work


def test_installed_package_uses_its_own_files(installed: tuple[Path, Path]) -> None:
    venv, work = installed
    code = ("import frac, frac.sil.library as L, frac.hil.ecu_process as E, frac.can_contract as C; "
            "print(frac.__file__); print(L.find_library()); print(E.find_ecu()); print(C.default_dbc_path())")
    r = _run([venv / "bin" / "python", "-c", code], work)
    assert r.returncode == 0, r.stderr
    paths = [Path(p) for p in r.stdout.split()]
    assert len(paths) == 4
    for p in paths:
        assert venv in p.parents, f"{p} is not inside the fresh venv"
        assert ROOT not in p.parents
    # the packaged frac-ecu is executable and is the real ECU application (its argument check)
    r = _run([paths[2], "--channel"], work)
    assert r.returncode == 2 and "unknown or incomplete argument '--channel'" in r.stderr


def test_frac_fixed_from_the_wheel_equals_the_checkout(installed: tuple[Path, Path], tmp_path: Path) -> None:
    """The SIL law the wheel carries is the checkout's C code: the same run gives identical metrics."""
    venv, work = installed
    args = ["simulate", "--controller", "frac-fixed", "--duration", "1.0", "--no-plots", "--quiet"]
    r = _run([venv / "bin" / "frac", *args, "--out", "out"], work)
    assert r.returncode == 0, r.stderr[-2000:]
    wheel_metrics = json.loads((work / "out" / "metrics.json").read_text())["controllers"]["frac-fixed"]
    assert frac_main([*args, "--out", str(tmp_path / "here")]) == 0
    here = json.loads((tmp_path / "here" / "metrics.json").read_text())["controllers"]["frac-fixed"]
    assert wheel_metrics == here
    assert 0.01 < wheel_metrics["bounce_peak_m"] < 0.05  # the car does go over the 5 cm ramp


def test_busload_and_hil_from_the_wheel(installed: tuple[Path, Path]) -> None:
    venv, work = installed
    r = _run([venv / "bin" / "frac", "busload"], work)
    assert r.returncode == 0, r.stderr
    assert "ActuatorCmd" in r.stdout and "total" in r.stdout
    r = _run([venv / "bin" / "frac", "hil", "--duration", "0.3", "--no-plots", "--out", "hil"], work)
    assert r.returncode == 0, r.stderr[-2000:]
    harness = json.loads((work / "hil" / "hil.json").read_text())["harness"]
    assert harness["actuator_commands"] == 300  # one command per 1 ms cycle from the in-process ECU
    assert harness["actuator_rejected"] == 0 and harness["cycles_without_command"] == 0
    assert (work / "hil" / "bus.log").stat().st_size > 0
