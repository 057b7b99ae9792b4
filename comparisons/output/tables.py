"""Formatting at the edges: Markdown tables, CSV files, numbers with units and signs.

One place for how the report and the command line show numbers: ``-0.0`` never
appears (a signed zero is shown as ``0``), booleans are ``yes``/``no``, missing
values ``–``, percentages carry a sign, units use their symbols (µm, N/µm, ±).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any, Sequence

MISSING = "–"


def number(x: float | None, digits: int = 4) -> str:
    """``x`` with ``digits`` significant digits (``g`` format), no negative zero."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return MISSING
    text = f"{x:.{digits}g}"
    return "0" if text in ("-0", "-0.0") else text


def fixed(x: float | None, decimals: int = 1) -> str:
    """``x`` with a fixed number of decimals, no negative zero."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return MISSING
    text = f"{x:.{decimals}f}"
    if text.startswith("-") and float(text) == 0.0:
        text = text[1:]
    return text


def percent(ratio: float | None, decimals: int = 2) -> str:
    """A relative difference ``ratio`` (0.0123 -> ``+1.23 %``), signed, no ``-0.00 %``."""
    if ratio is None or (isinstance(ratio, float) and math.isnan(ratio)):
        return MISSING
    value = 100.0 * ratio
    text = f"{value:+.{decimals}f}"
    if float(text) == 0.0:
        text = f"{0.0:.{decimals}f}"
    return f"{text} %"


def scientific_percent(ratio: float | None) -> str:
    """A tiny relative difference as ``+1.2e-06 %``."""
    if ratio is None or (isinstance(ratio, float) and math.isnan(ratio)):
        return MISSING
    return f"{100.0 * ratio:+.1e} %"


def yes_no(flag: bool | None) -> str:
    return MISSING if flag is None else ("yes" if flag else "no")


def cell(x: Any) -> str:
    """Default cell text: floats with 4 significant digits, booleans yes/no."""
    if x is None:
        return MISSING
    if isinstance(x, bool):
        return yes_no(x)
    if isinstance(x, float):
        return number(x)
    return str(x)


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub-flavoured Markdown table."""
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    out += ["| " + " | ".join(cell(x) for x in row) + " |" for row in rows]
    return "\n".join(out)


def write_csv(path: str | Path, headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> Path:
    """CSV with a header row (raw values: numbers unformatted, None empty)."""
    path = Path(path)
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(headers)
        writer.writerows([["" if x is None else x for x in row] for row in rows])
    return path
