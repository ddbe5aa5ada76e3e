"""Figures without pyplot: a :class:`matplotlib.figure.Figure` on its own Agg canvas.

Nothing here touches matplotlib's global state (no ``matplotlib.use``, no pyplot figure
manager), so a notebook or GUI user who imports :mod:`frac` keeps their backend, and figures
are freed when the last reference goes. Every plot function of FRAC returns such a Figure;
:func:`save_figure` writes it.
"""

from __future__ import annotations

import base64
import io
from pathlib import Path
from typing import Any

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import Colormap
from matplotlib.figure import Figure

from frac.results_dir import atomic_output

#: resolution of every PNG FRAC writes
DPI = 110


def new_figure(figsize: tuple[float, float] = (11.0, 6.0), **kwargs: Any) -> Figure:
    """An empty Figure of ``figsize`` inches with an Agg canvas (``fig.subplots(...)`` adds the axes)."""
    fig = Figure(figsize=figsize, **kwargs)
    FigureCanvasAgg(fig)
    return fig


def colormap(name: str) -> Colormap:
    """A registered colormap by name (``viridis``, ``tab10``), without pyplot."""
    return matplotlib.colormaps[name]


def finish(fig: Figure, title: str | None = None) -> Figure:
    """Title, and tight layout unless the figure has a layout engine of its own (constrained)."""
    if title:
        fig.suptitle(title)
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    return fig


def save_figure(fig: Figure, title: str | None, path: Path, *, formats: tuple[str, ...] = ("png",)) -> Path:
    """Title, tight layout, write ``path`` (PNG at :data:`DPI`) and one file per extra format beside it.

    ``formats`` are file suffixes without the dot; the first names ``path`` itself when it has no suffix.
    Each file is written atomically (:func:`frac.results_dir.atomic_output`). Returns ``path``.
    """
    finish(fig, title)
    for i, fmt in enumerate(formats):
        target = path if i == 0 and path.suffix.lstrip(".") == fmt else path.with_suffix(f".{fmt}")
        with atomic_output(target) as tmp:
            fig.savefig(tmp, dpi=DPI, format=fmt)
    return path


def figure_bytes(fig: Figure, fmt: str = "png") -> bytes:
    """The figure as PNG (or SVG) bytes, laid out as :func:`save_figure` would write it."""
    buf = io.BytesIO()
    fig.savefig(buf, dpi=DPI, format=fmt)
    return buf.getvalue()


def data_uri(png: bytes) -> str:
    """``data:image/png;base64,...`` for an ``<img src>`` that needs no file and no network."""
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")
