"""Terminal tables of ``kac-bench``: at most 100 columns, no ``nan``, compact numbers.

:func:`fit_table` prints a DataFrame of text cells in as many column groups
as it takes to stay within :data:`WIDTH` characters a line, each group
repeating the first (key) column; a missing value prints as ``-``.
:func:`compact` writes a number with 3 significant digits and a ``k`` / ``M``
suffix from 10 000 on (``21.9k``, not ``2.19e+04``). :func:`wrap` folds a
heading to the same width. Every CSV keeps the full-precision values.
"""

from __future__ import annotations

import math
import textwrap

#: the widest line a terminal table or heading prints
WIDTH = 100
MISSING = "-"


def is_missing(value) -> bool:
    """None, NaN or infinite."""
    if value is None:
        return True
    try:
        return not math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def compact(value, digits: int = 3) -> str:
    """``value`` with ``digits`` significant digits; k / M from 1e4 / 1e6; ``-`` if missing."""
    if is_missing(value):
        return MISSING
    x = float(value)
    if abs(x) >= 1e6:
        return f"{x / 1e6:.{digits}g}M"
    if abs(x) >= 1e4:
        return f"{x / 1e3:.{digits}g}k"
    if abs(x) >= 10 ** digits:  # 1000 .. 9999: the integer (4 digits, no exponent)
        return f"{x:.0f}"
    if x != 0 and abs(x) < 1e-4:
        return f"{x:.1e}"
    return f"{x:.{digits}g}"


def cell_text(value) -> str:
    """A table cell: text as it is, a missing number as ``-``."""
    if isinstance(value, str):
        return value
    if is_missing(value):
        return MISSING
    return str(value)


def _render(columns: list[str], rows: list[list[str]], widths: dict[str, int]) -> str:
    """Right-aligned columns separated by one space."""
    lines = [" ".join(c.rjust(widths[c]) for c in columns)]
    for row in rows:
        lines.append(" ".join(row[i].rjust(widths[c]) for i, c in enumerate(columns)))
    return "\n".join(lines)


def fit_table(frame, width: int = WIDTH) -> str:
    """``frame`` as text, split into column groups of at most ``width`` characters a line.

    The first column (the key, e.g. ``algo``) starts every group. Groups are
    filled greedily in column order and separated by a blank line.
    """
    columns = [str(c) for c in frame.columns]
    body = [[cell_text(v) for v in row] for row in frame.itertuples(index=False, name=None)]
    widths = {c: max([len(c), *(len(r[i]) for r in body)]) for i, c in enumerate(columns)}
    key, rest = columns[0], columns[1:]
    groups, current, used = [], [], widths[key]
    for c in rest:
        if current and used + 1 + widths[c] > width:
            groups.append(current)
            current, used = [], widths[key]
        current.append(c)
        used += 1 + widths[c]
    if current or not groups:
        groups.append(current)
    index = {c: i for i, c in enumerate(columns)}
    parts = []
    for group in groups:
        cols = [key, *group]
        parts.append(_render(cols, [[r[index[c]] for c in cols] for r in body], widths))
    return "\n\n".join(parts)


def wrap(text: str, width: int = WIDTH) -> str:
    """A heading folded to ``width`` characters a line (each line of ``text`` on its own)."""
    return "\n".join(textwrap.fill(line, width, break_on_hyphens=False) if line else line
                     for line in text.split("\n"))
