"""Design files: a design from a TOML file or a dict (keys in the units of their names,
unknown keys refused with the nearest known one) and back (:func:`load_design`,
:func:`save_design`, :func:`design_from_dict`, :func:`design_to_toml`,
:func:`design_as_dict`; docs/parameters.md).

The manufacturing errors are the ``[errors]`` table (µm and deg, the field names of
:class:`mbs_models.manufacturing_errors.ManufacturingErrors`; docs/tolerance.md); a design
without errors is written without it.
"""

from __future__ import annotations

import dataclasses
import math
import os
import stat
import tomllib
from dataclasses import fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from contact_laws import (
    Material,
)
from mbs_models.manufacturing_errors import ManufacturingErrors, errors_from_table
from mbs_models.parameter_ranges import (
    MATERIAL_RANGES,
    ParameterError,
    _check_value,
    _short,
)
from mbs_models.parameters import PRSADesign

# -- TOML ------------------------------------------------------------------------------
_ALIASES = (("_deg", "_rad", math.radians), ("_mm", "_m", lambda v: v * 1e-3))


def _resolve_keys(table: dict[str, Any], known: set[str], prefix: str,
                  names: dict[str, str] | None = None) -> dict[str, Any]:
    """Field name -> SI value; ``names`` (if given) receives field -> the key as written."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        target, converted = key, value
        if key not in known:
            for suffix, si_suffix, convert in _ALIASES:
                if key.endswith(suffix) and key[: -len(suffix)] + si_suffix in known:
                    target = key[: -len(suffix)] + si_suffix
                    if isinstance(value, bool) or not isinstance(value, (int, float)):
                        raise ParameterError(prefix + key, f"{prefix + key} must be a number, got {_short(value)}", "a number")
                    converted = convert(value)
                    break
            else:
                raise ParameterError(
                    prefix + key,
                    f"unknown parameter {prefix + key!r}; known: {', '.join(sorted(known))}",
                    "a known key",
                )
        if target in out:
            first = (names or {}).get(prefix + target, prefix + target)
            raise ParameterError(prefix + key, f"{prefix + target} given twice (with two units: as {first} and as "
                                 f"{prefix + key})", "one unit")
        out[target] = converted
        if names is not None:
            names[prefix + target] = prefix + key
    return out




def design_from_dict(data: dict[str, Any], base: PRSADesign | None = None) -> PRSADesign:
    """Design from a (TOML-like) mapping; missing keys keep the ``base`` values.

    Errors name the key as written (``roller_radius_mm`` if the file used the
    alias); a derived limit that several fields take part in is stated for the
    field the mapping gave (e.g. the nut radius rather than the roller radius).
    """
    base = PRSADesign() if base is None else base
    if not isinstance(data, dict):
        raise ParameterError("params", f"a design must be a table of parameters, got {type(data).__name__}", "a table")
    names: dict[str, str] = {}
    try:
        return _design_from_dict(data, base, names)
    except ParameterError as error:
        raise _as_given(error, names) from None


def _as_given(error: ParameterError, names: dict[str, str]) -> ParameterError:
    """``error`` restated for a field the user gave, under the key as written."""
    if error.field not in names:
        for other in error.related:
            if other in names:
                restated = error.for_field(other)
                if restated is not None:
                    error = restated
                    break
    name = names.get(error.field)
    if error.value_text is None:  # type and key errors name the key as written already
        return error
    return error.named(name) if name is not None and name != error.key else error


def _design_from_dict(data: dict[str, Any], base: PRSADesign, names: dict[str, str]) -> PRSADesign:
    fields_ = {f.name for f in fields(PRSADesign)}
    resolved = _resolve_keys(data, fields_, "", names)
    changes: dict[str, Any] = {}
    for key, value in resolved.items():
        if key.endswith("_material"):
            if not isinstance(value, dict):
                raise ParameterError(key, f"{key} must be a table of material properties, got {_short(value)}", "a table")
            material_names = {f.name for f in fields(Material)}
            props = _resolve_keys(value, material_names, key + ".", names)
            for mkey, mval in props.items():
                _check_value(f"{key}.{mkey}", mval, float, MATERIAL_RANGES[mkey])
            changes[key] = replace(getattr(base, key), **props)
        elif key == "errors":  # the [errors] table, µm and deg (mbs_models.manufacturing_errors)
            changes[key] = errors_from_table(value, base.errors)
        else:
            changes[key] = value
    return replace(base, **changes)


def load_design(path: str | Path) -> PRSADesign:
    """Read a design from a TOML file (see the module docstring for keys and units).

    Every problem with the file (missing, a directory, unreadable, not UTF-8, not
    TOML, nested too deeply, too large) raises :class:`ParameterError` with the key
    ``params`` and a one-line message.
    """
    if str(path).strip() == "":
        raise ParameterError("params", "the parameter file name is empty", "a TOML file")
    path = Path(path)

    def fail(what: str, allowed: str = "a readable TOML file") -> ParameterError:
        return ParameterError("params", f"{path}: {what}", allowed)

    try:
        if path.is_dir():
            raise fail("is a directory, not a TOML file")
        # opened without blocking and checked before reading: a FIFO that nobody
        # writes (or a device) would block the read for ever
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
                raise fail(not_a_regular_file(path) or "is not a regular file", "a regular TOML file")
            os.set_blocking(fh.fileno(), True)
            raw = fh.read(MAX_DESIGN_FILE_BYTES + 1)
    except FileNotFoundError:
        raise ParameterError("params", f"parameter file not found: {path}", "an existing TOML file") from None
    except PermissionError:
        raise fail("permission denied (cannot read it)") from None
    except OSError as exc:
        raise fail(f"cannot be read ({exc.strerror or type(exc).__name__})") from None
    if len(raw) > MAX_DESIGN_FILE_BYTES:
        raise fail(f"is larger than {MAX_DESIGN_FILE_BYTES // 1024} KiB; a design file is a short list of keys")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise fail(f"is not UTF-8 text (byte {exc.start}); is it a binary file?", "a UTF-8 TOML file") from None
    if "\x00" in text:
        raise fail("holds NUL bytes; is it a binary file?", "a UTF-8 TOML file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise fail(f"is not valid TOML: {' '.join(str(exc).split())}", "valid TOML") from None
    except RecursionError:
        raise fail("is nested too deeply to be a design file", "valid TOML") from None
    return design_from_dict(data)


def not_a_regular_file(path: str | Path) -> str | None:
    """Why ``path`` is no file to read (``"is a FIFO (named pipe), not a regular file"``),
    or None for a regular file (also through a symbolic link) or a path that is not
    there (said when it is opened).  Only ``stat``: nothing is opened, so a FIFO that
    nobody writes cannot block."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return None
    if stat.S_ISREG(mode):
        return None
    for test, kind in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISSOCK, "a socket"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device")):
        if test(mode):
            return f"is {kind}, not a regular file"
    return "is not a regular file"


#: A design file is a few dozen keys; anything much larger is not one.
MAX_DESIGN_FILE_BYTES = 1 << 20


def design_to_toml(design: PRSADesign) -> str:
    """TOML text of a design (SI units, every field; ``None`` fields omitted)."""
    lines = ["# PRSA design parameters, SI units (m, rad, Pa, kg/m^3, N)"]
    tables = []
    for f in fields(design):
        value = getattr(design, f.name)
        if value is None:
            continue
        if isinstance(value, Material):
            body = [f"[{f.name}]"] + [f"{mf.name} = {_toml_value(getattr(value, mf.name))}" for mf in fields(Material)]
            tables.append("\n".join(body))
            continue
        if isinstance(value, ManufacturingErrors):
            # only a design with errors gets the table: a nominal design's text (and every key
            # and fingerprint made from it) stays what it was
            if not value.is_zero:
                body = ["[errors]"] + [f"{k} = {_toml_value(v)}" for k, v in value.nonzero_dict().items()]
                tables.append("\n".join(body))
            continue
        lines.append(f"{f.name} = {_toml_value(value)}")
    return "\n".join(lines) + "\n\n" + "\n\n".join(tables) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return str(int(value))
    return repr(float(value))


def save_design(design: PRSADesign, path: str | Path) -> None:
    """Write a design as TOML."""
    Path(path).write_text(design_to_toml(design))


def design_as_dict(design: PRSADesign) -> dict[str, Any]:
    """Plain-dict view (nested dicts for materials), for JSON output."""
    return dataclasses.asdict(design)
