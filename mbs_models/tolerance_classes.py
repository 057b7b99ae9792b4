"""Tolerance classes: random manufacturing errors of a roller screw by lead-accuracy class.

There is no standard for the accuracy of planetary roller screws.  Their makers state the
lead accuracy of screw and nut in the classes of the ball-screw standard ISO 3408-3
(Ball screws -- Part 3: Acceptance conditions and acceptance tests, 2006; the SKF roller
screw catalogue, PUB MT/P1 14489 EN, 2014, does so for its ground roller screws), and
this module adopts them.  ISO 3408-3 bounds, per tolerance grade, the travel deviation of
a positioning screw by

* ``e_p``: the mean travel deviation over the useful travel (here: up to 315 mm);
* ``v_300p``: the travel variation within any 300 mm;
* ``v_2pi_p``: the travel variation within one revolution.

The values below are those of the standard's tables for useful travels up to 315 mm as
ball-screw catalogues reproduce them (grades 0, 1, 3, 5; the transport grades 7 and 10
bound only ``v_300p`` and are not offered).  They could not be checked against the
standard's text here: take them as the adopted mapping, to be confirmed against ISO
3408-3 before a design decision rests on the last micrometre.

| class | ISO 3408-3 grade | ``e_p`` [µm] | ``v_300p`` [µm] | ``v_2pi_p`` [µm] |
|---|---|---|---|---|
| G0 | 0 | 4 | 3.5 | 3 |
| G1 | 1 | 6 | 6 | 4 |
| G3 | 3 | 12 | 12 | 6 |
| G5 | 5 | 23 | 23 | 8 |

What a class gives a roller screw (:func:`sample_errors`)
----------------------------------------------------------
The engaged length ``L_e = m P`` (30 mm for Table 1) is far below 300 mm, so:

* **lead deviation over the nut length** (``screw_lead_error_um``, ``nut_lead_error_um``,
  and ``roller_pitch_error_um``, one per roller): the 300-mm variation scaled to the
  engaged length, limit ``v_300p L_e / 300 mm`` (2.3 µm for G5 and Table 1);
* **per revolution** (``screw_start_offsets_um``, ``nut_start_offsets_um``, one per start):
  the axial position errors of the starts of the multi-start screw and nut, which the
  rollers at their azimuths meet in turn along the threads; limit ``v_2pi_p / 2`` each, so
  that the spread of the starts stays within ``v_2pi_p``.  (The rollers are single-start.)

Every value is drawn from a normal distribution with ``sigma = limit / 3``, truncated at the
limit (accepted parts lie within the tolerance), independently for the screw, the nut, each
roller and each start.  The same class grades screw, nut and rollers (the standard grades
the screw; the adoption for the nut and the rollers is ours).

Not sampled, with the reason:

* ``roller_flank_offset_um`` and, for ``N_s = N_n``, ``roller_index_error_deg``: rigid
  translations of a floating roller, which move no load in the three-body model;
* ``screw_eccentricity_um``, ``nut_eccentricity_um``: a pure eccentricity is a lateral
  rigid translation of the screw, which the screw (laterally far softer than its thread
  set) takes up; the axial model can only read it held coaxial, an upper bound.  Give
  them in the design's ``[errors]`` table to study that bound.

A design's own ``[errors]`` are kept and the sampled errors added to them.

Seeded sampling: sample ``k`` of seed ``S`` draws from ``numpy.random.default_rng`` of
``SeedSequence(S, spawn_key=(k,))`` in a fixed order, so a sample is the same whatever the
number of samples, the order in which they run and the worker that runs them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .manufacturing_errors import ManufacturingErrors
from .parameter_ranges import ParameterError

__all__ = [
    "LIMIT_IN_SIGMA",
    "SOURCE",
    "TOLERANCE_CLASSES",
    "ToleranceClass",
    "class_table",
    "get_tolerance_class",
    "sample_errors",
    "sampled_fields",
]

#: Where the class values come from (reported with every result).
SOURCE = ("ISO 3408-3:2006 (ball screws), tolerance grades 0/1/3/5 for useful travel <= 315 mm, as stated for "
          "roller screws by their makers (e.g. SKF roller screws, PUB MT/P1 14489 EN, 2014); values as reproduced "
          "in ball-screw catalogues, not checked against the standard's text (mbs_models/tolerance_classes.py)")
#: The limit of every sampled error is this many standard deviations.
LIMIT_IN_SIGMA = 3.0
#: Reference length of ``v_300p`` [m].
V300_LENGTH_M = 0.3


@dataclass(frozen=True)
class ToleranceClass:
    """One lead-accuracy class (module docstring).

    Attributes
    ----------
    name : str
    iso_grade : int
        ISO 3408-3 tolerance grade.
    e_p_um, v_300p_um, v_2pi_p_um : float
        Mean travel deviation (useful travel up to 315 mm), variation within 300 mm and
        within one revolution [µm].
    """

    name: str
    iso_grade: int
    e_p_um: float
    v_300p_um: float
    v_2pi_p_um: float

    def lead_limit_um(self, engaged_length_m: float) -> float:
        """Limit of the cumulative lead (pitch) deviation over the engaged length [µm]."""
        return self.v_300p_um * engaged_length_m / V300_LENGTH_M

    @property
    def start_offset_limit_um(self) -> float:
        """Limit of the axial position error of one thread start [µm]."""
        return 0.5 * self.v_2pi_p_um

    def to_dict(self, engaged_length_m: float | None = None) -> dict[str, Any]:
        """JSON view: the class, its ISO values and the limits and sigmas it samples with."""
        out: dict[str, Any] = {
            "name": self.name,
            "iso_3408_3_grade": self.iso_grade,
            "e_p_um": self.e_p_um,
            "v_300p_um": self.v_300p_um,
            "v_2pi_p_um": self.v_2pi_p_um,
            "start_offset_limit_um": self.start_offset_limit_um,
            "start_offset_sigma_um": self.start_offset_limit_um / LIMIT_IN_SIGMA,
            "distribution": f"normal, truncated at the limit = {LIMIT_IN_SIGMA:g} sigma",
        }
        if engaged_length_m is not None:
            limit = self.lead_limit_um(engaged_length_m)
            out["engaged_length_mm"] = engaged_length_m * 1e3
            out["lead_deviation_limit_um"] = limit
            out["lead_deviation_sigma_um"] = limit / LIMIT_IN_SIGMA
        return out


#: The classes by name (module docstring).
TOLERANCE_CLASSES: dict[str, ToleranceClass] = {
    c.name: c
    for c in (
        ToleranceClass("G0", 0, 4.0, 3.5, 3.0),
        ToleranceClass("G1", 1, 6.0, 6.0, 4.0),
        ToleranceClass("G3", 3, 12.0, 12.0, 6.0),
        ToleranceClass("G5", 5, 23.0, 23.0, 8.0),
    )
}


def get_tolerance_class(name: Any, key: str = "class") -> ToleranceClass:
    """The class called ``name``; :class:`ParameterError` naming ``key`` and the classes otherwise."""
    if not isinstance(name, str) or name not in TOLERANCE_CLASSES:
        allowed = ", ".join(TOLERANCE_CLASSES)
        raise ParameterError(key, f"{key} {name!r} is not a tolerance class; allowed: {allowed}", allowed)
    return TOLERANCE_CLASSES[name]


def _truncated_normal(rng: np.random.Generator, size: int, limit: float) -> np.ndarray:
    """``size`` draws of N(0, (limit/3)^2) truncated at +-limit (rejection, fixed draw order)."""
    out = np.empty(size)
    sigma = limit / LIMIT_IN_SIGMA
    for k in range(size):
        x = rng.normal(0.0, sigma) if sigma > 0.0 else 0.0
        while abs(x) > limit:
            x = rng.normal(0.0, sigma)
        out[k] = x
    return out


def sample_errors(tolerance_class: ToleranceClass, *, seed: int, index: int, roller_count: int,
                  thread_count: int, pitch_m: float, screw_starts: int, nut_starts: int) -> ManufacturingErrors:
    """The random errors of sample ``index`` of ``seed`` in ``tolerance_class`` (module docstring).

    Draw order: screw lead, nut lead, the roller pitch errors (roller 0 first), the screw
    starts, the nut starts.  Values are rounded to 1e-9 µm (they print the same on every
    platform); the design's own errors are added by the caller.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError("seed", f"seed = {seed!r} is out of range; allowed integers >= 0", "integers >= 0")
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 0:
        raise ParameterError("sample", f"sample index {index!r} is out of range; allowed integers >= 0", "integers >= 0")
    rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(index),)))
    lead = tolerance_class.lead_limit_um(thread_count * pitch_m)
    start = tolerance_class.start_offset_limit_um
    screw_lead, nut_lead = _truncated_normal(rng, 2, lead)
    roller_pitch = _truncated_normal(rng, roller_count, lead)
    screw_starts_um = _truncated_normal(rng, screw_starts, start)
    nut_starts_um = _truncated_normal(rng, nut_starts, start)

    def clean(values: np.ndarray) -> tuple[float, ...]:
        return tuple(round(float(v), 9) + 0.0 for v in values)

    return ManufacturingErrors(
        screw_lead_error_um=clean(np.array([screw_lead]))[0],
        nut_lead_error_um=clean(np.array([nut_lead]))[0],
        roller_pitch_error_um=clean(roller_pitch),
        screw_start_offsets_um=clean(screw_starts_um) if screw_starts > 1 else (),
        nut_start_offsets_um=clean(nut_starts_um) if nut_starts > 1 else (),
    )


def class_table(engaged_length_m: float | None = None) -> list[dict[str, Any]]:
    """Every class as :meth:`ToleranceClass.to_dict` (``prsa tolerance --classes``)."""
    return [c.to_dict(engaged_length_m) for c in TOLERANCE_CLASSES.values()]


def sampled_fields() -> tuple[str, ...]:
    """The :class:`ManufacturingErrors` fields a class samples."""
    return ("screw_lead_error_um", "nut_lead_error_um", "roller_pitch_error_um", "screw_start_offsets_um",
            "nut_start_offsets_um")

