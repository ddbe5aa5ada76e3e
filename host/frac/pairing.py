"""Which controller of one results folder ``frac compare`` sets against which of another.

Same name first. Then the float law and its fixed-point C implementation stand for each other:
``frac`` (Python, float) pairs with ``frac-fixed`` (the C law through the SIL library, which is also
what ``frac hil`` runs), so ``frac compare results/simulate results/hil`` compares the law with the
ECU that carries it. Every such pairing is announced, so no one reads it as a like-for-like run.
"""

from __future__ import annotations

from collections.abc import Iterable

#: controllers that are one law in two implementations (float reference, fixed-point C)
EQUIVALENT = {"frac": "frac-fixed", "frac-fixed": "frac"}


def pair_controllers(left: Iterable[str], right: Iterable[str]) -> tuple[list[tuple[str, str]], list[str]]:
    """(pairs (left name, right name), notes): same names, then ``frac`` with ``frac-fixed`` where unmatched."""
    left_names, right_names = list(left), list(right)
    pairs = [(n, n) for n in left_names if n in right_names]
    notes: list[str] = []
    done_left = {a for a, _ in pairs}
    done_right = {b for _, b in pairs}
    for name in left_names:
        other = EQUIVALENT.get(name)
        if name in done_left or other is None or other not in right_names or other in done_right:
            continue
        pairs.append((name, other))
        done_left.add(name)
        done_right.add(other)
        notes.append(f"pairing {name} with {other}: the same law, float against fixed-point C "
                     "(not a like-for-like run)")  # fmt: skip
    return pairs, notes
