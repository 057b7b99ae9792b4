"""Manufacturing errors read along each contact's path during a driven rotation.

A driven rotation (:func:`mbs_models.exudyn.driven.driven_rotation`) turns the screw by
``phi(t)``; with ideal rolling the carrier (the rollers' orbit) turns by
``phi_c = r_c phi``, ``r_c = w_c / w_s = r_s / (2 R)`` (:func:`carrier_ratio`, from
:func:`contact_laws.friction.roller_screw_kinematics`; ``R = r_s + r_r``), the nut held.
Roller i then sits at the azimuth

* ``psi_n,i(t) = theta_i + phi_c(t)`` in the nut's frame, and
* ``psi_s,i(t) = theta_i + phi_c(t) - phi(t)`` in the screw's frame

(``theta_i`` the design's roller angles, every angle about +z, the axis about which the
lead coupling turns the bodies, docs/actuator.md).  Every error that depends on the
azimuth in a body's own frame is evaluated there (:meth:`TravellingErrors.gaps_m`):

* the eccentricities: radial closure ``e_s cos(psi_s,i - a_s) - e_n cos(psi_n,i - a_n)``
  at roller i, which closes both sides by ``cos(beta) c / 2``
  (:func:`mbs_models.manufacturing_errors.axial_deviation_gaps`);
* the start offsets of multi-start threads: roller i meets start
  ``(j - floor(N psi / 2 pi + 1/2)) mod N`` at its thread j
  (:func:`mbs_models.manufacturing_errors.start_index`) at ``psi = psi_s,i`` (screw) and
  ``psi_n,i`` (nut) -- a piecewise-constant function of time: the start under a fixed
  contact point changes in a step when the helix phase wraps;
* :class:`LocalDefect`: a raised-cosine bump of given height on one body's flank at one
  azimuth (in that body's frame), on every engaged thread there.

The rest travels with the rollers or does not depend on the azimuth and keeps its static
value: lead errors and measured lead tables (along the axis; the engaged zone does not
travel along the screw here), the rollers' pitch errors, flank offsets and index errors
(fixed to each roller; the eccentricity is read at the nominal ``theta_i``, as the static
mapping does).

**A moving-load (Eulerian) reading.**  The model's contact points stay fixed in space
(its kinematics): the errors travel past them, the points do not orbit.  So the approach
of contact c is ``delta_c = g0_c - g_c(t) + G q`` with ``g_c(t)`` the gap of the errors
at the contact's current azimuths (``> 0`` clearance, the sign of
:func:`mbs_models.manufacturing_errors.contact_gaps_m`).  At ``phi = 0`` the gaps are the
static mapping (:func:`mbs_models.error_equilibrium.contact_row_gaps_m`; tested).  Not
modelled: threads entering or leaving the engaged length, the contacts travelling along
the screw, friction.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from contact_laws.assembly import roller_angles_rad
from contact_laws.friction import roller_screw_kinematics

from ..drive import thread_leads_m
from ..error_equilibrium import contact_row_gaps_m
from ..manufacturing_errors import ManufacturingErrors, start_index
from ..mesh import thread_groups
from ..parameters import PRSADesign
from .types import ExudynModel

__all__ = ["LocalDefect", "TravellingErrors", "carrier_ratio", "pass_frequencies_hz", "travelling_errors"]

DefectBody = Literal["nut", "screw"]


@dataclass(frozen=True)
class LocalDefect:
    """A local bump on the flanks of the nut or the screw, fixed in that body's frame.

    Attributes
    ----------
    body : {"nut", "screw"}
    height_m : float
        Material added normal to the flank at the bump's centre [m], in (0, 2e-4]: it
        closes the contact (an interference); the same on every engaged thread of the body
        at that azimuth, and on both flanks of the ridge.
    angle_rad : float
        Azimuth of the bump's centre in the body's frame [rad].
    width_rad : float
        Full angular width of the raised cosine ``h (1 + cos(2 pi d / w)) / 2``,
        ``|d| < w / 2`` [rad], in (0, pi].
    """

    body: DefectBody = "nut"
    height_m: float = 1e-6
    angle_rad: float = 0.0
    width_rad: float = 0.3

    def __post_init__(self) -> None:
        if self.body not in ("nut", "screw"):
            raise ValueError(f"defect body = {self.body!r} is unknown; allowed nut, screw")
        if not (math.isfinite(self.height_m) and 0.0 < self.height_m <= 2e-4):
            raise ValueError(f"defect height_m = {self.height_m!r} is out of range; allowed (0, 2e-4] m")
        if not math.isfinite(self.angle_rad):
            raise ValueError(f"defect angle_rad = {self.angle_rad!r} is out of range; allowed a finite angle in rad")
        if not (math.isfinite(self.width_rad) and 0.0 < self.width_rad <= math.pi):
            raise ValueError(f"defect width_rad = {self.width_rad!r} is out of range; allowed (0, pi] rad")

    def profile_m(self, azimuth_rad: np.ndarray) -> np.ndarray:
        """The bump's height at body-frame azimuths [m] (0 outside the bump)."""
        d = np.remainder(np.asarray(azimuth_rad, dtype=float) - self.angle_rad + math.pi, 2.0 * math.pi) - math.pi
        inside = np.abs(d) < 0.5 * self.width_rad
        return np.where(inside, 0.5 * self.height_m * (1.0 + np.cos(2.0 * math.pi * d / self.width_rad)), 0.0)


def carrier_ratio(design: PRSADesign) -> float:
    """``w_c / w_s``: the carrier's rate per screw rate with the nut held, ideal rolling
    (:func:`contact_laws.friction.roller_screw_kinematics`, ``r_s / (2 (r_s + r_r))``)."""
    return float(roller_screw_kinematics(design.thread_geometry(), thread_leads_m(design), 1.0).carrier_rate_rad_s)


def pass_frequencies_hz(design: PRSADesign, screw_speed_hz: float) -> dict[str, float]:
    """The kinematic frequencies of a screw turning at ``screw_speed_hz`` with the nut held [Hz].

    ``carrier``: ``f_c = r_c f_s``, the rate at which a roller passes a point of the nut;
    ``screw_relative``: ``f_s - f_c``, the rate at which a roller passes a point of the
    screw; ``nut_pass`` = ``n f_c`` and ``screw_pass`` = ``n (f_s - f_c)``: the rate at which
    the n rollers pass that point (the roller pass frequencies)."""
    f_c = carrier_ratio(design) * float(screw_speed_hz)
    n = design.roller_count
    relative = float(screw_speed_hz) - f_c
    return {"carrier": f_c, "screw_relative": relative, "nut_pass": n * f_c, "screw_pass": n * relative}


@dataclass(frozen=True, eq=False)
class TravellingErrors:
    """The errors' gap of every contact row as a function of the screw angle (module docstring).

    Rows in the vectorized contacts' order: roller form the screw sides, then the nut
    sides; study form one series row (the sum of both sides).  Built by
    :func:`travelling_errors`.
    """

    errors: ManufacturingErrors
    defects: tuple[LocalDefect, ...]
    static_gaps_m: np.ndarray  # (rows,): everything that does not depend on the azimuth
    roller_angles_rad: np.ndarray  # (n,)
    ratio: float  # w_c / w_s
    row_roller: np.ndarray  # (rows,) roller of each row
    row_sign: np.ndarray  # (rows,) flank sign sigma (+1 loaded, -1 opposed)
    row_side: np.ndarray  # (rows,) 0 screw side, 1 nut side, 2 series
    row_threads: np.ndarray  # (rows, m) averaging weights over each row's threads
    contact_angle_rad: float
    screw_starts: int
    nut_starts: int

    @property
    def is_zero(self) -> bool:
        return self.errors.is_zero and not self.defects

    def azimuths_rad(self, screw_angle_rad: float) -> tuple[np.ndarray, np.ndarray]:
        """(nut-frame, screw-frame) azimuths of the rollers at the screw angle ``phi`` [rad]."""
        carrier = self.ratio * float(screw_angle_rad)
        nut = self.roller_angles_rad + carrier
        return nut, nut - float(screw_angle_rad)

    def gaps_m(self, screw_angle_rad: float) -> np.ndarray:
        """The errors' gap of every row at screw angle ``phi`` [m] (> 0 clearance)."""
        psi_n, psi_s = self.azimuths_rad(screw_angle_rad)
        e = self.errors
        s, c = math.sin(self.contact_angle_rad), math.cos(self.contact_angle_rad)
        screw_rows, nut_rows = self.row_side != 1, self.row_side != 0  # series rows take both
        gaps = self.static_gaps_m.copy()
        if e.screw_eccentricity_um or e.nut_eccentricity_um:
            closure = 1e-6 * (e.screw_eccentricity_um * np.cos(psi_s - math.radians(e.screw_eccentricity_angle_deg))
                              - e.nut_eccentricity_um * np.cos(psi_n - math.radians(e.nut_eccentricity_angle_deg)))
            per_side = 0.5 * c * closure[self.row_roller]
            gaps -= per_side * screw_rows + per_side * nut_rows
        m = self.row_threads.shape[1]
        if e.screw_start_offsets_um:
            a_s = 1e-6 * np.asarray(e.screw_start_offsets_um)[start_index(m, psi_s, self.screw_starts)]
            gaps -= screw_rows * self.row_sign * s * np.einsum("rj,rj->r", self.row_threads, a_s[self.row_roller])
        if e.nut_start_offsets_um:
            a_n = 1e-6 * np.asarray(e.nut_start_offsets_um)[start_index(m, psi_n, self.nut_starts)]
            gaps += nut_rows * self.row_sign * s * np.einsum("rj,rj->r", self.row_threads, a_n[self.row_roller])
        for defect in self.defects:
            if defect.body == "nut":
                gaps -= nut_rows * defect.profile_m(psi_n)[self.row_roller]
            else:
                gaps -= screw_rows * defect.profile_m(psi_s)[self.row_roller]
        return gaps


def _static_errors(errors: ManufacturingErrors) -> ManufacturingErrors:
    """The errors without their azimuth-dependent parts (eccentricities, start offsets)."""
    return dataclasses.replace(errors, screw_eccentricity_um=0.0, nut_eccentricity_um=0.0,
                               screw_start_offsets_um=(), nut_start_offsets_um=())


def travelling_errors(model: ExudynModel, errors: ManufacturingErrors | None = None,
                      defects: tuple[LocalDefect, ...] | list[LocalDefect] = ()) -> TravellingErrors:
    """The travelling errors of ``errors`` and ``defects`` on ``model``'s contact rows.

    ``model`` is built on the nominal design (the Exudyn model takes no design with
    errors, :data:`mbs_models.contacts.THREE_BODY_NONLINEAR_REFUSAL`); ``errors`` are
    checked against its design (:meth:`ManufacturingErrors.check_fits`)."""
    design, contacts, options = model.design, model.contacts, model.options
    if design is None or contacts is None or options is None:
        raise ValueError("travelling errors need a PRSA model (design, contacts and options)")
    errors = ManufacturingErrors() if errors is None else errors
    if not isinstance(errors, ManufacturingErrors):
        raise ValueError(f"errors must be ManufacturingErrors, got {type(errors).__name__}")
    defects = tuple(defects)
    for defect in defects:
        if not isinstance(defect, LocalDefect):
            raise ValueError(f"defects must be LocalDefect, got {type(defect).__name__}")
    errors.check_fits(design.roller_count, design.threads_per_roller, design.screw_starts, design.nut_starts)
    static = contact_row_gaps_m(dataclasses.replace(design, errors=_static_errors(errors)), model)  # type: ignore[arg-type]
    count = contacts.count
    m = design.threads_per_roller
    groups = thread_groups(m, options.lumped_contacts)
    weights = np.zeros((count, m))
    for k, g in enumerate(np.asarray(contacts.group_index)):
        members = np.asarray(groups[g])
        weights[k, members] = 1.0 / members.size
    flank = np.zeros(count, dtype=int) if contacts.flank_index is None else np.asarray(contacts.flank_index)
    sign = np.where(flank == 0, 1.0, -1.0)
    roller = np.asarray(contacts.roller_index, dtype=int)
    if options.form == "study":
        side = np.full(count, 2)
    else:
        side = np.concatenate([np.zeros(count, dtype=int), np.ones(count, dtype=int)])
        weights, sign, roller = np.vstack([weights, weights]), np.concatenate([sign, sign]), np.concatenate([roller, roller])
    return TravellingErrors(
        errors=errors,
        defects=defects,
        static_gaps_m=np.asarray(static, dtype=float),
        roller_angles_rad=roller_angles_rad(design.roller_count, design.first_roller_angle_rad),
        ratio=carrier_ratio(design),
        row_roller=roller,
        row_sign=sign,
        row_side=side,
        row_threads=weights,
        contact_angle_rad=design.contact_angle_rad,
        screw_starts=design.screw_starts,
        nut_starts=design.nut_starts,
    )
