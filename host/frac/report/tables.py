"""Plain-text tables for the terminal: metrics per controller (with % vs passive), metrics per variant."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from frac.metrics import HEADLINE_KEYS


def fmt(v: float) -> str:
    if not math.isfinite(v):
        return "n/a"
    if v == 0:
        return "0"
    if abs(v) >= 1000 or abs(v) < 0.01:
        return f"{v:.3e}"
    return f"{v:.4g}"


def metrics_table(metrics: Mapping[str, Mapping[str, float]], keys: Sequence[str] = HEADLINE_KEYS) -> str:
    """Plain-text table, one row per metric, one column per controller, plus % change vs passive."""
    names = list(metrics)
    base = "passive" if "passive" in metrics else None
    head = ["metric", *names]
    rows = [head]
    for key in keys:
        row = [key]
        for name in names:
            v = float(metrics[name].get(key, float("nan")))
            cell = fmt(v)
            if base and name != base and key not in ("gap_loss_corners", "chatter_reversals_total"):
                b = float(metrics[base].get(key, float("nan")))
                if math.isfinite(b) and b != 0 and math.isfinite(v):
                    cell += f" ({(v - b) / abs(b) * 100:+.0f}%)"
            row.append(cell)
        rows.append(row)
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def variants_table(metrics: Mapping[str, Mapping[str, float]], keys: Sequence[str]) -> str:
    """Plain-text table with one row per run (e.g. per payload variant) and one column per metric."""
    rows = [["run", *keys]]
    for name, m in metrics.items():
        rows.append([name, *(fmt(float(m.get(k, float("nan")))) for k in keys)])
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
