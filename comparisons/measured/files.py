"""Measured-FRF files: UFF 58 records (the format of vibration test software) and CSV.

Writing (:func:`write_uff58`): one universal-file dataset 58 per FRF, ASCII,
function type 4 (frequency response function), complex double ordinate
(``ord_data_type = 6``), abscissa in Hz (specific data type 18), ordinate
displacement (8) per excitation force (13) in SI units (m per N), uniform
abscissa when the frequencies are evenly spaced (``abscissa_spacing = 1``), else
the frequency of every point (``abscissa_spacing = 0``).  Nodes: 1 = the force
point, 2 = the sensor; directions 1, 2, 3 = global X, Y, Z (the screw axis is Z).
The library is pyuff (the Python implementation of the universal file format used
by vibration test software, also read by MATLAB/LabVIEW tools).

Reading (:func:`read_frf_file`): UFF files (``.uff``, ``.unv``) through pyuff —
every dataset 58 with function type 4 (FRF) or 1 (a general function) is read;
ordinate units in m, mm or µm per N (from the axis-unit labels; no label = SI) —
or CSV files with a header row and the columns

* ``frequency_hz`` and either ``real_m_per_n`` and ``imag_m_per_n``, or
  ``magnitude_m_per_n`` and ``phase_deg``;
* optionally ``channel`` (``axial`` or ``lateral``, default ``axial``) and
  ``name`` (to hold several FRFs in one file; default one FRF).
"""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, Sequence

import numpy as np

Channel = Literal["axial", "lateral"]

#: UFF direction code of a channel (lateral = global X, as the FRF runs excite it).
DIRECTION_CODE = {"lateral": 1, "axial": 3}
_UNIT_SCALE = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "micron": 1e-6}


class MeasuredFileError(ValueError):
    """A measured-FRF file cannot be used (names the file and what is wrong)."""


@dataclass(frozen=True, eq=False)
class MeasuredFRF:
    """One FRF: receptance [m/N] on frequencies [Hz] for a force and a sensor direction."""

    name: str
    frequency_hz: np.ndarray
    response_per_force: np.ndarray
    channel: Channel = "axial"

    def __post_init__(self) -> None:
        f = np.asarray(self.frequency_hz, dtype=float)
        h = np.asarray(self.response_per_force, dtype=complex)
        if f.ndim != 1 or f.size < 3 or h.shape != f.shape:
            raise MeasuredFileError(f"FRF {self.name!r}: needs at least 3 points with one value per frequency")
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(h))):
            raise MeasuredFileError(f"FRF {self.name!r}: holds non-finite values")
        if np.any(f < 0.0) or np.any(np.diff(f) <= 0.0):
            raise MeasuredFileError(f"FRF {self.name!r}: frequencies must be >= 0 Hz and strictly increasing")
        if self.channel not in DIRECTION_CODE:
            raise MeasuredFileError(f"FRF {self.name!r}: channel must be axial or lateral, got {self.channel!r}")
        object.__setattr__(self, "frequency_hz", f)
        object.__setattr__(self, "response_per_force", h)


def _evenly_spaced(f: np.ndarray) -> bool:
    steps = np.diff(f)
    return bool(np.allclose(steps, steps[0], rtol=1e-9, atol=0.0))


def write_uff58(path: str | Path, frfs: Sequence[MeasuredFRF]) -> Path:
    """Write ``frfs`` as UFF 58 datasets (module docstring); returns the path."""
    import pyuff

    path = Path(path)
    if not frfs:
        raise ValueError("write_uff58 needs at least one FRF")
    sets = []
    for frf in frfs:
        f = frf.frequency_hz
        even = _evenly_spaced(f)
        direction = DIRECTION_CODE[frf.channel]
        sets.append(
            pyuff.prepare_58(
                binary=0,
                id1=frf.name[:80],
                id2="prsa-dynamics receptance",
                id3=f"channel {frf.channel}",
                func_type=4,
                rsp_node=2,
                rsp_dir=direction,
                ref_node=1,
                ref_dir=direction,
                ord_data_type=6,
                data=frf.response_per_force,
                x=f,
                abscissa_spacing=1 if even else 0,
                abscissa_min=float(f[0]),
                abscissa_inc=float(f[1] - f[0]) if even else 0.0,
                abscissa_spec_data_type=18,
                abscissa_axis_units_lab="Hz",
                ordinate_spec_data_type=8,
                ordinate_len_unit_exp=1,
                ordinate_axis_units_lab="m",
                orddenom_spec_data_type=13,
                orddenom_force_unit_exp=1,
                orddenom_axis_units_lab="N",
            )
        )
    tmp = path.with_name(f".{path.name}.tmp")
    if tmp.exists():
        tmp.unlink()
    pyuff.UFF(str(tmp)).write_sets(sets, mode="overwrite")
    tmp.replace(path)
    return path


#: Largest measured-FRF file read (a 64 MiB CSV holds about a million points).
MAX_MEASURED_BYTES = 64 * 2**20


def read_frf_file(path: str | Path) -> list[MeasuredFRF]:
    """The FRFs of a UFF (58) or CSV file; :class:`MeasuredFileError` says what is wrong
    (every message names ``--measured`` and the file)."""
    from mbs_models.design_files import not_a_regular_file

    path = Path(path)
    if path.is_dir():
        raise MeasuredFileError(f"--measured {path}: is a directory, not a file")
    problem = not_a_regular_file(path)  # a FIFO that nobody writes would block the read for ever
    if problem is not None:
        raise MeasuredFileError(f"--measured {path}: {problem}")
    if not path.is_file():
        raise MeasuredFileError(f"--measured {path}: no such file")
    size = path.stat().st_size
    if size > MAX_MEASURED_BYTES:
        raise MeasuredFileError(f"--measured {path}: {size / 2**20:.0f} MiB is too large; allowed up to "
                                f"{MAX_MEASURED_BYTES // 2**20} MiB")
    suffix = path.suffix.lower()
    try:
        if suffix in (".uff", ".unv"):
            return _read_uff(path)
        if suffix == ".csv":
            return _read_csv(path)
    except MeasuredFileError as error:
        text = str(error)
        raise MeasuredFileError(text if text.startswith("--measured") else f"--measured {path}: {text}") from None
    raise MeasuredFileError(f"--measured {path}: unknown file type {path.suffix!r}; allowed .uff, .unv (UFF 58) or .csv")


def _read_uff(path: Path) -> list[MeasuredFRF]:
    import pyuff

    try:
        uff = pyuff.UFF(str(path))
        types = list(uff.get_set_types())
        sets = [uff.read_sets(i) for i, t in enumerate(types) if int(t) == 58]
    except Exception as error:  # pyuff raises bare Exceptions on malformed files
        raise MeasuredFileError(f"--measured {path}: not a readable universal file ({type(error).__name__}: {error})") from None
    out = []
    for k, data in enumerate(sets):
        if int(data.get("func_type", 0)) not in (1, 4):
            continue
        label = str(data.get("ordinate_axis_units_lab", "")).strip().lower()
        scale = 1.0
        for unit, factor in _UNIT_SCALE.items():
            if label.startswith(unit):
                scale = factor
        channel: Channel = "axial" if int(data.get("rsp_dir", 3)) in (3, -3) else "lateral"
        name = str(data.get("id1", "")).strip() or f"dataset {k + 1}"
        h = np.asarray(data["data"], dtype=complex) * scale
        f = np.asarray(data["x"], dtype=float)
        out.append(MeasuredFRF(name, f, h, channel))
    if not out:
        raise MeasuredFileError(f"--measured {path}: holds no dataset 58 FRF (function type 4)")
    return out


def _read_csv(path: Path) -> list[MeasuredFRF]:
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise MeasuredFileError(f"--measured {path}: not a readable UTF-8 CSV file ({type(error).__name__})") from None
    if not rows:
        raise MeasuredFileError(f"--measured {path}: no data rows")
    columns = set(rows[0])
    complex_form = {"real_m_per_n", "imag_m_per_n"} <= columns
    polar_form = {"magnitude_m_per_n", "phase_deg"} <= columns
    if "frequency_hz" not in columns or not (complex_form or polar_form):
        raise MeasuredFileError(
            f"--measured {path}: needs the columns frequency_hz and real_m_per_n, imag_m_per_n "
            "(or magnitude_m_per_n, phase_deg); docs/frf.md"
        )
    groups: dict[tuple[str, str], list[tuple[float, complex]]] = defaultdict(list)
    lines: dict[tuple[str, str], list[int]] = defaultdict(list)  # the file line of every point
    for line, row in enumerate(rows, start=2):
        try:
            f = float(row["frequency_hz"])
            if complex_form:
                h = complex(float(row["real_m_per_n"]), float(row["imag_m_per_n"]))
            else:
                h = float(row["magnitude_m_per_n"]) * complex(math.cos(math.radians(float(row["phase_deg"]))),
                                                               math.sin(math.radians(float(row["phase_deg"]))))
        except (TypeError, ValueError):
            raise MeasuredFileError(f"--measured {path}: line {line} holds a value that is not a number") from None
        group = (row.get("name") or "measured", (row.get("channel") or "axial").strip())
        groups[group].append((f, h))
        lines[group].append(line)
    out = []
    for (name, channel), points in groups.items():
        if channel not in DIRECTION_CODE:
            raise MeasuredFileError(f"--measured {path}: channel {channel!r} is unknown; allowed axial or lateral")
        _refuse_repeated_frequencies(path, name, channel, points, lines[(name, channel)])
        order = sorted(range(len(points)), key=lambda i: points[i][0])  # rows in any order (by frequency only)
        f = np.array([points[i][0] for i in order])
        h = np.array([points[i][1] for i in order])
        out.append(MeasuredFRF(name, f, h, channel))  # type: ignore[arg-type]
    return out


def _refuse_repeated_frequencies(path: Path, name: str, channel: str, points: list[tuple[float, complex]],
                                 lines: list[int]) -> None:
    """Two rows of one FRF at the same frequency are refused, not merged: a receptance
    has one value per frequency, and which of two differing values (or their mean) is
    the measurement only the person who made the file knows."""
    first_line: dict[float, int] = {}
    for (f, _), line in zip(points, lines):
        if f in first_line:
            raise MeasuredFileError(
                f"--measured {path}: lines {first_line[f]} and {line} both hold frequency_hz = {f!r} for the FRF "
                f"{name!r} ({channel}); the frequencies of an FRF must be distinct (the rows are read in any order "
                "and sorted by frequency): remove or average the repeated row"
            )
        first_line[f] = line


def write_frf_csv(path: str | Path, frfs: Sequence[MeasuredFRF]) -> Path:
    """Write FRFs in the CSV format :func:`read_frf_file` reads (complex form)."""
    path = Path(path)
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["name", "channel", "frequency_hz", "real_m_per_n", "imag_m_per_n"])
        for frf in frfs:
            for f, h in zip(frf.frequency_hz, frf.response_per_force):
                writer.writerow([frf.name, frf.channel, repr(float(f)), repr(float(h.real)), repr(float(h.imag))])
    return path
