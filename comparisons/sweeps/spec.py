"""The spec of a design-space sweep (``prsa sweep``) and its points.

A sweep spec (TOML, docs/sweeps.md) names a job (``stiffness``, ``modes``, ``frf``;
:mod:`comparisons.sweeps.jobs`), a modelling preset, a base design, and the swept design
parameters with their values, combined as a full grid or as zipped lists.
:func:`load_sweep_spec` parses and validates it, and builds the design of every point,
before anything runs: bad input raises :class:`~comparisons.sweeps.jobs.SweepSpecError`
naming the key and its allowed range.

Swept values are in the units of their names, as in a design file (``contact_angle_deg``,
``roller_radius_mm``, ``axial_preload_n``, ``roller_count``); the table's columns carry the
same names and units.  A roller radius goes through :meth:`PRSADesign.with_roller_radius`
(the nut radius and the helix angles follow), as in the parameter studies.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass, fields
from functools import cached_property
from pathlib import Path
from typing import Any, Iterator, Literal, Mapping

from comparisons.sweeps.jobs import (
    JOBS,
    JobKind,
    SweepSpecError,
    get_job,
    options_as_dict,
    value_list,
    with_roller_radius_first,
)
from comparisons.sweeps.store import (
    MANIFEST_FORMAT,
    canonical_json,
    sha256_text,
)
from mbs_models.parameter_ranges import RANGES, ParameterError
from mbs_models.parameters import PRSADesign
from mbs_models.design_files import design_from_dict, design_to_toml, load_design
from mbs_models.presets import PRESETS, get_preset

Combine = Literal["grid", "zip"]


#: Most points of one sweep.
MAX_POINTS = 100_000


#: Deepest nesting of tables and arrays in a spec (``[frf.damping]`` and range tables use 2).
MAX_NESTING = 8


#: Longest sweep ``name`` [characters]; it names the directory ``sweeps/<name>``.
MAX_NAME_CHARS = 100


NAME_RULE = (f"a safe single path component: 1 to {MAX_NAME_CHARS} printable characters, "
             "no '/', '\\' or control characters, not '.' or '..', no leading or trailing spaces")


_TOP_KEYS = ("name", "job", "preset", "params", "combine", "design", "sweep")


_INT_FIELDS = {f.name for f in fields(PRSADesign) if f.type in ("int", int)}


_SI_UNITS = {"_m": "m", "_rad": "rad", "_n": "N"}


# -- spec -------------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepAxis:
    """One swept design parameter.

    Attributes
    ----------
    name : str
        The key in the spec and the table column (``contact_angle_deg``).
    field : str
        The :class:`PRSADesign` field (``contact_angle_rad``).
    values : tuple
        Values in the units of ``name``.
    si_values : tuple
        The same in SI (the field's units).
    """

    name: str
    field: str
    values: tuple[float | int, ...]
    si_values: tuple[float | int, ...]


@dataclass(frozen=True)
class SweepPoint:
    """One point: its index, swept values (spec units), design, and key (fingerprint of what it computes)."""

    index: int
    values: tuple[tuple[str, float | int], ...]
    design: PRSADesign
    key: str

    @property
    def values_dict(self) -> dict[str, float | int]:
        return dict(self.values)

    def describe(self) -> str:
        return ", ".join(f"{k} = {v:g}" for k, v in self.values)


@dataclass(frozen=True)
class SweepSpec:
    """A parsed, validated sweep spec (see the module docstring and docs/sweeps.md).

    Attributes
    ----------
    name : str
        Label (default: the spec file's stem).
    job : str
        Job kind (:data:`comparisons.sweeps.jobs.JOBS`).
    preset : str or None
        Modelling preset of the job (None for ``stiffness``).
    options : object
        The job's options (a frozen dataclass of :mod:`comparisons.sweeps.jobs`).
    base : PRSADesign
        The base design (``params`` file and ``[design]`` changes applied).
    base_source : str
        Where the base design came from (a path or ``"default"``), for information.
    axes : tuple of SweepAxis
    combine : {"grid", "zip"}
    """

    name: str
    job: str
    preset: str | None
    options: Any
    base: PRSADesign
    base_source: str
    axes: tuple[SweepAxis, ...]
    combine: Combine = "grid"

    @property
    def kind(self) -> JobKind:
        return JOBS[self.job]

    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape (one entry per axis) or ``(n,)`` for zipped lists."""
        if self.combine == "zip":
            return (len(self.axes[0].values),)
        return tuple(len(a.values) for a in self.axes)

    @property
    def point_count(self) -> int:
        return math.prod(self.shape)

    @cached_property
    def points(self) -> tuple[SweepPoint, ...]:
        """Every point with its design (constructed, hence validated) and key."""
        return tuple(_expand(self))

    @property
    def base_design_sha256(self) -> str:
        return sha256_text(design_to_toml(self.base))

    def columns(self) -> tuple[str, ...]:
        """Columns of the result table."""
        return ("point", *(a.name for a in self.axes), *self.kind.columns(self.options), "warnings", "status", "error")

    def to_dict(self) -> dict[str, Any]:
        """JSON view (the manifest's ``spec``)."""
        return {
            "name": self.name,
            "job": self.job,
            "preset": self.preset,
            "options": options_as_dict(self.options),
            "combine": self.combine,
            "sweep": {a.name: list(a.values) for a in self.axes},
            "base": self.base_source,
            "base_design_sha256": self.base_design_sha256,
        }

    def fingerprint(self) -> str:
        """SHA-256 of what the sweep computes (not its name or where the base design came from)."""
        data = self.to_dict()
        data.pop("name")
        data.pop("base")
        return sha256_text(canonical_json(data))


def load_sweep_spec(path: str | Path, params: str | Path | None = None) -> SweepSpec:
    """Read and validate a sweep spec; build every point's design.

    Parameters
    ----------
    path : path
        The spec (TOML).
    params : path, optional
        A base design file instead of the spec's ``params`` (relative to the
        current directory; the spec's own ``params`` is relative to the spec).

    Raises
    ------
    SweepSpecError
        Naming the key and its allowed range or values.
    """
    path = Path(path)
    if path.is_dir():
        raise SweepSpecError("spec", f"sweep spec {path} is a directory", "a TOML file")
    try:
        if path.stat().st_size > 2**20:
            raise SweepSpecError("spec", f"sweep spec {path} is larger than 1 MiB", "a TOML file up to 1 MiB")
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SweepSpecError("spec", f"sweep spec not found: {path}", "an existing TOML file") from None
    except OSError as exc:
        raise SweepSpecError("spec", f"sweep spec {path} cannot be read ({exc.strerror})", "a readable TOML file") from None
    except UnicodeDecodeError:
        raise SweepSpecError("spec", f"sweep spec {path} is not UTF-8 text", "a UTF-8 TOML file") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SweepSpecError("spec", f"{path} is not valid TOML: {exc}", "valid TOML") from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise SweepSpecError("spec", f"{path} nests arrays or tables too deep to read; allowed at most {MAX_NESTING} levels",
                             f"at most {MAX_NESTING} levels") from None
    return parse_sweep_spec(data, path.parent, path.stem, params)


def parse_sweep_spec(
    data: Mapping[str, Any], base_dir: str | Path = ".", name: str = "sweep", params: str | Path | None = None
) -> SweepSpec:
    """A :class:`SweepSpec` from a TOML mapping (see :func:`load_sweep_spec`)."""
    _check_nesting(data)
    known = set(_TOP_KEYS) | set(JOBS)
    for key in data:
        if key not in known:
            raise SweepSpecError(key, f"unknown key {key!r} in the sweep spec; known: {', '.join(_TOP_KEYS + tuple(JOBS))}", "a known key")
    if "job" not in data:
        raise SweepSpecError("job", f"the sweep spec needs job = one of {', '.join(JOBS)}", ", ".join(JOBS))
    kind = get_job(data["job"])
    for other in JOBS:
        if other != kind.name and other in data:
            raise SweepSpecError(other, f"[{other}] options given, but job = {kind.name!r}; only [{kind.name}] applies", f"[{kind.name}]")
    label = check_name(data.get("name", name), "name" if "name" in data else "name (the spec file's stem)")
    preset = data.get("preset", kind.default_preset)
    if kind.default_preset is None and "preset" in data:
        raise SweepSpecError("preset", f"preset has no meaning for job = {kind.name!r}; allowed: no preset", "no preset")
    if preset is not None and (not isinstance(preset, str) or preset not in PRESETS):
        raise SweepSpecError("preset", f"preset = {preset!r} is not known; allowed: {', '.join(PRESETS)}", ", ".join(PRESETS))
    combine = data.get("combine", "grid")
    if combine not in ("grid", "zip"):
        raise SweepSpecError("combine", f"combine = {combine!r} is not allowed; allowed: 'grid', 'zip'", "'grid', 'zip'")
    base, source = _base_design(data, Path(base_dir), params)
    options = kind.parse_options(data.get(kind.name, {}), preset)
    axes = _axes(data.get("sweep"))
    spec = SweepSpec(label, kind.name, preset, options, base, source, axes, combine)  # type: ignore[arg-type]
    _check_shape(spec)
    spec.points  # build and validate every point's design now
    return spec


def check_name(label: Any, key: str = "name") -> str:
    """``label`` if it is a safe single path component (:data:`NAME_RULE`), else
    :class:`SweepSpecError` naming ``name`` and the rule.

    The name is the directory of the sweep (``sweeps/<name>``): ``..`` would put the sweep
    into the current directory, ``a/b`` elsewhere, and a 300-character name or a NUL
    character fail only when the directory is made.
    """
    text = repr(label) if len(repr(label)) <= 40 else repr(label)[:37] + "..."
    problem = None
    if not isinstance(label, str) or not label:
        problem = "is not a non-empty string"
    elif len(label) > MAX_NAME_CHARS or len(label.encode("utf-8", "surrogatepass")) > 255:
        problem = f"has {len(label)} characters"
    elif label in (".", ".."):
        problem = "is a relative directory, not a name"
    elif any(c in "/\\" for c in label):
        problem = "holds a path separator"
    elif not label.isprintable():
        problem = "holds a control character"
    elif label != label.strip():
        problem = "has leading or trailing spaces"
    if problem is not None:
        raise SweepSpecError("name", f"{key} = {text} {problem}; allowed {NAME_RULE}", NAME_RULE)
    return label


def _check_nesting(data: Any) -> None:
    """Refuse tables and arrays nested deeper than :data:`MAX_NESTING` (without recursion)."""
    stack: list[tuple[Any, int, str]] = [(data, 0, "")]
    while stack:
        value, depth, where = stack.pop()
        if isinstance(value, Mapping):
            children: Any = ((f"{where}.{k}" if where else str(k), v) for k, v in value.items())
        elif isinstance(value, list):
            children = ((f"{where}[{i}]", v) for i, v in enumerate(value))
        else:
            continue
        if depth >= MAX_NESTING:
            key = where.split(".")[0].split("[")[0] or "spec"
            raise SweepSpecError(key, f"{key} nests tables or arrays more than {MAX_NESTING} levels deep; allowed at most "
                                 f"{MAX_NESTING} levels", f"at most {MAX_NESTING} levels")
        stack.extend((v, depth + 1, k) for k, v in children)


def _base_design(data: Mapping[str, Any], base_dir: Path, params: str | Path | None) -> tuple[PRSADesign, str]:
    if params is not None:
        path: Path | None = Path(params)
    elif "params" in data:
        if not isinstance(data["params"], str):
            raise SweepSpecError("params", f"params must be the path of a design file, got {data['params']!r}", "a path")
        path = base_dir / data["params"]
    else:
        path = None
    base = load_design(path) if path is not None else PRSADesign()
    changes = data.get("design", {})
    if not isinstance(changes, Mapping):
        raise SweepSpecError("design", f"[design] must be a table of design parameters, got {changes!r}", "a table")
    if changes:
        try:
            base = design_from_dict(dict(changes), base)
        except ParameterError as exc:
            raise SweepSpecError(f"design.{exc.key}", f"[design]: {exc}", exc.allowed) from None
    return base, str(path) if path is not None else "default"


def _field_of(key: str) -> tuple[str, float]:
    """(design field, factor to SI) of a spec key; SweepSpecError for unknown keys."""
    if key in RANGES:
        return key, 1.0
    if key.endswith("_deg") and key[:-4] + "_rad" in RANGES:
        return key[:-4] + "_rad", math.pi / 180.0
    if key.endswith("_mm") and key[:-3] + "_m" in RANGES:
        return key[:-3] + "_m", 1e-3
    names = sorted(
        k[:-4] + "_deg" if k.endswith("_rad") else k[:-2] + "_mm" if k.endswith("_m") else k for k in RANGES
    )
    raise SweepSpecError(
        f"sweep.{key}",
        f"unknown design parameter sweep.{key!r}; allowed: {', '.join(names)} (or their SI names)",
        "a design parameter",
    )


def _range_text(key: str, field_name: str) -> str:
    allowed = RANGES[field_name]
    if key != field_name or allowed.scale == 1.0:
        return allowed.text()  # alias keys are in the range's display unit (deg, mm)
    unit = next((u for suffix, u in _SI_UNITS.items() if key.endswith(suffix)), "")
    lo, hi = "(" if allowed.low_open else "[", ")" if allowed.high_open else "]"
    return f"{lo}{allowed.low:.6g}, {allowed.high:.6g}{hi} {unit}".rstrip()


def _axes(raw: Any) -> tuple[SweepAxis, ...]:
    if not isinstance(raw, Mapping) or not raw:
        raise SweepSpecError("sweep", "the sweep spec needs a [sweep] table with at least one design parameter", "a table of lists or ranges")
    axes = []
    seen: dict[str, str] = {}
    for key, spec in raw.items():
        field_name, factor = _field_of(key)
        if field_name in seen:
            raise SweepSpecError(f"sweep.{key}", f"sweep.{key} and sweep.{seen[field_name]} are the same parameter", "one of them")
        seen[field_name] = key
        values = value_list(f"sweep.{key}", spec)
        allowed = RANGES[field_name]
        checked = []
        for value in values:
            if field_name in _INT_FIELDS:
                if value != round(value):
                    raise SweepSpecError(f"sweep.{key}", f"sweep.{key} = {value!r} must be an integer; allowed integers {_range_text(key, field_name)}", _range_text(key, field_name))
                value = int(round(value))
            if not allowed.contains(value * factor):
                text = _range_text(key, field_name)
                raise SweepSpecError(f"sweep.{key}", f"sweep.{key} = {value:g} is out of range; allowed {text}", text)
            checked.append(value)
        si = tuple(v * factor if factor != 1.0 else v for v in checked)
        axes.append(SweepAxis(key, field_name, tuple(checked), si))
    return tuple(axes)


def _check_shape(spec: SweepSpec) -> None:
    if spec.combine == "zip":
        lengths = {a.name: len(a.values) for a in spec.axes}
        first = spec.axes[0]
        for axis in spec.axes[1:]:
            if len(axis.values) != len(first.values):
                raise SweepSpecError(
                    f"sweep.{axis.name}",
                    f"sweep.{axis.name} has {len(axis.values)} values but sweep.{first.name} has {len(first.values)}; "
                    f"combine = 'zip' needs lists of one length (got {lengths})",
                    f"{len(first.values)} values",
                )
    if spec.point_count > MAX_POINTS:
        raise SweepSpecError("sweep", f"the sweep has {spec.point_count} points, out of range; allowed [1, {MAX_POINTS}] points", f"[1, {MAX_POINTS}]")


def _expand(spec: SweepSpec) -> Iterator[SweepPoint]:
    names = [a.name for a in spec.axes]
    if spec.combine == "zip":
        combos: Any = zip(*(zip(a.values, a.si_values) for a in spec.axes))
    else:
        combos = itertools.product(*(tuple(zip(a.values, a.si_values)) for a in spec.axes))
    # the preset's modelling options themselves, not only its name (a re-calibrated preset)
    preset_options = None if spec.preset is None else repr(get_preset(spec.preset).options)
    job = canonical_json({"job": spec.job, "preset": spec.preset, "options": options_as_dict(spec.options),
                          "preset_options": preset_options})
    for index, combo in enumerate(combos):
        values = tuple((name, v) for name, (v, _) in zip(names, combo))
        changes = {axis.field: si for axis, (_, si) in zip(spec.axes, combo)}
        try:
            design = with_roller_radius_first(spec.base, changes)
        except ParameterError as exc:
            described = ", ".join(f"{k} = {v:g}" for k, v in values)
            raise SweepSpecError(exc.key, f"point {index} ({described}): {exc}", exc.allowed) from None
        yield SweepPoint(index, values, design, sha256_text(job + design_to_toml(design))[:16])


def default_out_dir(spec: SweepSpec) -> Path:
    """``sweeps/<name>``: where a sweep goes without ``--out``."""
    return Path("sweeps") / spec.name


# -- run --------------------------------------------------------------------------------
def manifest_of(spec: SweepSpec) -> dict[str, Any]:
    """The manifest of a sweep directory: spec, its fingerprint, the base design, every point."""
    return {
        "format": MANIFEST_FORMAT,
        "spec_sha256": spec.fingerprint(),
        "spec": spec.to_dict(),
        "base_design_toml": design_to_toml(spec.base),
        "points": [{"index": p.index, "key": p.key, "values": p.values_dict} for p in spec.points],
    }
