"""Find, build and load ``libfrac_sil.so``, and check its ABI layout against :mod:`frac.sil.abi`.

The library is found in this order:

1. the environment variable ``FRAC_SIL_LIBRARY`` (path of a built ``libfrac_sil.so``);
2. in a source checkout, ``build/sil/libfrac_sil.so`` in the repository, (re)built on demand with
   CMake (``cmake -S . -B build/sil -DFRAC_BUILD_TESTS=OFF``, target ``frac_sil``) when it is missing
   or older than a firmware source;
3. in an installed wheel, ``frac/_native/libfrac_sil.so`` (package data, :mod:`frac._resources`).

At load the library's exported layout table (``frac_abi_*``) is compared with
:func:`~frac.sil.abi.expected_abi`; any difference raises :class:`SilLayoutError`.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from frac._resources import in_source_checkout, packaged_file
from frac.codegen import REPO_ROOT
from frac.codegen.calibration_header import ABI_VERSION
from frac.sil.abi import expected_abi

LIBRARY_ENV_VAR = "FRAC_SIL_LIBRARY"
DEFAULT_BUILD_DIR = REPO_ROOT / "build" / "sil"
LIBRARY_NAME = "libfrac_sil.so"

#: what libfrac_sil.so is built from (a newer file here makes build/sil stale)
SOURCE_DIRS = ("firmware/src", "firmware/include", "firmware/generated", "firmware/cmake", "firmware/ports/sil")

CSignatures = Mapping[str, tuple[object, list[object]]]


class SilError(ValueError):
    """The C library cannot be found, built or used; the message is one line."""


class SilLayoutError(SilError):
    """The loaded library's structure layout or constants differ from what this binding assumes."""


def newest_source_mtime(dirs: Iterable[str], suffixes: frozenset[str] = frozenset({".c", ".h", ".cmake"})) -> float:
    """Newest modification time of CMakeLists.txt and the ``suffixes`` files under ``dirs`` (repository-relative)."""
    newest = (REPO_ROOT / "CMakeLists.txt").stat().st_mtime
    for d in dirs:
        for p in (REPO_ROOT / d).rglob("*"):
            if p.is_file() and p.suffix in suffixes:
                newest = max(newest, p.stat().st_mtime)
    return newest


def cmake_build_target(
    build_dir: Path, target: str, configure_args: list[str], error: type[Exception], hint: str
) -> None:
    """Configure the repository with CMake into ``build_dir`` and build ``target``.

    Failures raise ``error`` with one line: the first compiler/CMake line mentioning an error.
    ``hint`` tells the user what to do instead when cmake itself is missing.
    """
    cmake = shutil.which("cmake")
    if cmake is None:
        raise error(f"cmake not found: install it, or {hint}")
    steps = [
        [cmake, "-S", str(REPO_ROOT), "-B", str(build_dir), *configure_args],
        [cmake, "--build", str(build_dir), "--target", target, "-j2"],
    ]
    for cmd in steps:
        result = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if result.returncode != 0:
            lines = [ln.strip() for ln in (result.stderr + result.stdout).splitlines() if ln.strip()]
            errors = [ln for ln in lines if "error" in ln.lower()] or lines or ["no output"]
            raise error(f"building {target} failed ({' '.join(cmd[1:3])}): {errors[0]}")


def build_library(build_dir: Path = DEFAULT_BUILD_DIR) -> Path:
    """Configure and build the ``frac_sil`` target with CMake into ``build_dir``; return the library path."""
    cmake_build_target(
        build_dir, "frac_sil", ["-DFRAC_BUILD_TESTS=OFF", "-DCMAKE_BUILD_TYPE=Release"], SilError,
        f"set {LIBRARY_ENV_VAR} to a built {LIBRARY_NAME}",
    )  # fmt: skip
    path = build_dir / LIBRARY_NAME
    if not path.is_file():
        raise SilError(f"cmake built target frac_sil but {path} does not exist")
    return path


def find_library(build: bool = True) -> Path:
    """Path of libfrac_sil.so: ``$FRAC_SIL_LIBRARY``, else build/sil (built or rebuilt if stale and ``build``)
    in a source checkout, else the copy an installed wheel carries."""
    env = os.environ.get(LIBRARY_ENV_VAR)
    if env:
        path = Path(env)
        if not path.is_file():
            raise SilError(f"{LIBRARY_ENV_VAR}={env} is not a file")
        return path
    if not in_source_checkout():
        packaged = packaged_file(LIBRARY_NAME)
        if packaged is None:
            raise SilError(
                f"this frac installation carries no {LIBRARY_NAME}: reinstall it from a wheel or sdist "
                f"(pip install frac builds it) or set {LIBRARY_ENV_VAR}"
            )
        return packaged
    path = DEFAULT_BUILD_DIR / LIBRARY_NAME
    if build and (not path.is_file() or path.stat().st_mtime < newest_source_mtime(SOURCE_DIRS)):
        return build_library(DEFAULT_BUILD_DIR)
    if not path.is_file():
        raise SilError(
            f"{path} not found; build it (cmake --build build/sil --target frac_sil) or set {LIBRARY_ENV_VAR}"
        )
    return path


@dataclass
class SilLibrary:
    """The loaded library with typed entry points."""

    path: Path
    cdll: ctypes.CDLL

    def abi(self) -> dict[str, int]:
        """The layout table the library exports (``frac_abi_*``)."""
        n = self.cdll.frac_abi_count()
        out = {}
        for i in range(n):
            name = self.cdll.frac_abi_name(i)
            out[name.decode("ascii")] = int(self.cdll.frac_abi_value(i))
        return out


def declare_functions(cdll: ctypes.CDLL, signatures: CSignatures, missing: Callable[[str], Exception]) -> None:
    """Set restype/argtypes of every function in ``signatures``; a missing export raises ``missing(name)``."""
    for name, (restype, argtypes) in signatures.items():
        try:
            fn = getattr(cdll, name)
        except AttributeError:
            raise missing(name) from None
        fn.restype = restype
        fn.argtypes = argtypes


_ABI_SIGNATURES: CSignatures = {
    "frac_abi_version": (ctypes.c_uint32, []),
    "frac_abi_count": (ctypes.c_uint32, []),
    "frac_abi_name": (ctypes.c_char_p, [ctypes.c_uint32]),
    "frac_abi_value": (ctypes.c_int64, [ctypes.c_uint32]),
}


def check_layout(lib: SilLibrary, expected: Mapping[str, int] | None = None) -> None:
    """Raise :class:`SilLayoutError` unless the library's ABI table equals ``expected``."""
    want = dict(expected_abi() if expected is None else expected)
    have = lib.abi()
    version = int(lib.cdll.frac_abi_version())
    if version != want.get("FRAC_LAW_ABI_VERSION", ABI_VERSION):
        wanted = want.get("FRAC_LAW_ABI_VERSION")
        raise SilLayoutError(f"{lib.path}: ABI version {version}, binding expects {wanted}")
    diffs = [f"{k}: C {have.get(k, 'missing')} != Python {v}" for k, v in want.items() if have.get(k) != v]
    extra = sorted(set(have) - set(want))
    if extra:
        diffs.append(f"{extra[0]} exported by C but unknown to the binding")
    if diffs:
        more = f" (+{len(diffs) - 1} more)" if len(diffs) > 1 else ""
        raise SilLayoutError(f"{lib.path.name} layout differs from host/frac/sil/abi.py: {diffs[0]}{more}")


_CACHE: dict[Path, SilLibrary] = {}


def load_library(path: Path | None = None) -> SilLibrary:
    """Load (once per path) and layout-check the SIL library."""
    p = (path if path is not None else find_library()).resolve()
    if p in _CACHE:
        return _CACHE[p]
    try:
        cdll = ctypes.CDLL(str(p))
    except OSError as exc:
        raise SilError(f"cannot load {p}: {exc}") from None
    declare_functions(
        cdll, _ABI_SIGNATURES, lambda name: SilLayoutError(f"{p.name} does not export {name}(); rebuild it")
    )
    lib = SilLibrary(p, cdll)
    check_layout(lib)
    _CACHE[p] = lib
    return lib
