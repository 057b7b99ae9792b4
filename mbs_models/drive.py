"""The drive train of a roller-screw actuator as design data, and its closed forms.

A :class:`DriveTrain` says which member the motor turns (the screw, or the nut of an
inverted / rotating-nut arrangement), the motor's rotor inertia, the torsional
stiffness of the coupling between motor and driven member, and which screw end is
driven.  It is passed to the models as ``ModelOptions.drive``; with ``drive = None``
(the default) the models are today's: the screw's torsion is locked.

The lead couples axial and rotational motion.  Every thread flank is a helicoid: the
flank of a body with lead ``l`` (right-handed, ``h = l / 2 pi``) is carried into
itself by the screw motion "turn by ``phi`` about the body's axis and advance by
``h phi``".  Hence at any point of the flank, with unit normal ``n`` and arm ``a``
from the body's axis (perpendicular to it), ``n . (e_z x a) = -h n_z``: turning
the body by ``phi`` changes a contact's approach exactly as an axial displacement
``-h phi`` would.  This identity is the lead coupling of the linear model
(:mod:`mbs_models.linear`, ``docs/actuator.md``); the leads are ``starts x pitch``
of each body (:func:`thread_leads_m`).

Closed forms: the mass a rotational inertia has when seen through the lead,
``m_eq = J (2 pi / l)^2`` (:func:`reflected_mass_kg`), and the two-mass system
(:func:`two_mass_frequencies_hz`) that the linear model reproduces in its limit
(``tests/mbs_models/test_drive.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, get_args

import numpy as np

from .checks import check_number

if TYPE_CHECKING:  # pragma: no cover
    from .parameters import PRSADesign

DrivenMember = Literal["screw", "nut"]
DRIVEN_MEMBERS: tuple[str, ...] = get_args(DrivenMember)
#: The screw end at z = 0 ("left", where the design's thrust bearing sits) or z = L_s ("right").
DriveEnd = Literal["left", "right"]
DRIVE_ENDS: tuple[str, ...] = get_args(DriveEnd)

#: Allowed motor rotor inertia [kg m^2] (servo motors: about 1e-6 to 1e-1).
MOTOR_INERTIA_RANGE = (0.0, 1.0)
#: Allowed coupling (and screw lock) torsional stiffness [N m/rad].
TORSIONAL_STIFFNESS_RANGE = (0.0, 1.0e9)
#: Defaults: the issue's example motor (1e-4 kg m^2, a servo motor of about 1 kW) and an
#: assumed coupling of the order of a metal-bellows coupling for a 12-20 mm shaft.  Both
#: are design data the user should give (``--motor-inertia``, ``--coupling-stiffness``).
DEFAULT_MOTOR_INERTIA_KG_M2 = 1.0e-4
DEFAULT_COUPLING_STIFFNESS_N_M_PER_RAD = 1.0e4
#: A screw held against rotation (nut drive) by a stiff lock, as the study's rig holds it.
DEFAULT_SCREW_LOCK_STIFFNESS_N_M_PER_RAD = 1.0e6


@dataclass(frozen=True)
class DriveTrain:
    """The motor, its coupling and the driven member (SI units).

    Attributes
    ----------
    driven : {"screw", "nut"}
        ``screw``: the motor turns the screw at ``end``; the nut is held against
        rotation (by ground, or by its mount's rotational stiffness when it is a body).
        ``nut``: the motor turns the nut (a body: ``nut = "rigid"`` or ``"elastic"``;
        its mount then holds it in every direction but the rotation about the axis),
        and the screw is held against rotation at ``end`` by
        ``screw_lock_stiffness_n_m_per_rad``.
    motor_inertia_kg_m2 : float
        Rotor inertia of the motor (and anything turning rigidly with it) in
        ``MOTOR_INERTIA_RANGE`` (0, 1] kg m^2.
    coupling_stiffness_n_m_per_rad : float
        Torsional stiffness between the rotor and the driven member, in (0, 1e9].
    end : {"left", "right"}
        The screw end z = 0 (left) or z = L_s (right) where the motor acts (screw
        drive) or where the screw is held against rotation (nut drive).
    screw_lock_stiffness_n_m_per_rad : float
        Nut drive only: the torsional stiffness holding the screw, in (0, 1e9].
    """

    driven: DrivenMember = "screw"
    motor_inertia_kg_m2: float = DEFAULT_MOTOR_INERTIA_KG_M2
    coupling_stiffness_n_m_per_rad: float = DEFAULT_COUPLING_STIFFNESS_N_M_PER_RAD
    end: DriveEnd = "left"
    screw_lock_stiffness_n_m_per_rad: float = DEFAULT_SCREW_LOCK_STIFFNESS_N_M_PER_RAD

    def __post_init__(self) -> None:
        if self.driven not in DRIVEN_MEMBERS:
            raise ValueError(f"drive.driven = {self.driven!r} is unknown; allowed {', '.join(DRIVEN_MEMBERS)}")
        if self.end not in DRIVE_ENDS:
            raise ValueError(f"drive.end = {self.end!r} is unknown; allowed {', '.join(DRIVE_ENDS)}")
        check_number("drive.motor_inertia_kg_m2", self.motor_inertia_kg_m2, *MOTOR_INERTIA_RANGE,
                     high_open=False, unit="kg m^2")
        for name in ("coupling_stiffness_n_m_per_rad", "screw_lock_stiffness_n_m_per_rad"):
            check_number(f"drive.{name}", getattr(self, name), *TORSIONAL_STIFFNESS_RANGE, high_open=False,
                         unit="N m/rad")

    def to_dict(self) -> dict[str, object]:
        return {
            "driven": self.driven,
            "motor_inertia_kg_m2": self.motor_inertia_kg_m2,
            "coupling_stiffness_n_m_per_rad": self.coupling_stiffness_n_m_per_rad,
            "end": self.end,
            "screw_lock_stiffness_n_m_per_rad": self.screw_lock_stiffness_n_m_per_rad,
        }


def thread_leads_m(design: "PRSADesign") -> tuple[float, float, float]:
    """Leads ``N P`` of screw, roller and nut threads [m] (2, 0.4, 2 mm for Table 1).

    Starts times pitch, the thread's lead by definition; Table 1's helix angles are
    rounded to 0.01 deg (``2 pi r_s tan(1.74 deg)`` = 2.0046 mm)."""
    pitch = design.thread_pitch_m
    return design.screw_starts * pitch, design.roller_starts * pitch, design.nut_starts * pitch


def lead_parameter_m(lead_m: float) -> float:
    """``h = l / (2 pi)``: axial advance per radian [m/rad]."""
    return lead_m / (2.0 * math.pi)


def reflected_mass_kg(inertia_kg_m2: float, lead_m: float) -> float:
    """The mass a rotational inertia J has when seen axially through the lead:
    ``J (2 pi / l)^2`` [kg] (1e-4 kg m^2 through 5 mm: 158 kg)."""
    return inertia_kg_m2 * (2.0 * math.pi / lead_m) ** 2


def screw_polar_inertia_kg_m2(design: "PRSADesign") -> float:
    """Polar inertia of the screw as the models' solid beam, ``rho pi r_s^4 L_s / 2`` [kg m^2]."""
    return design.screw_material.density_kg_per_m3 * math.pi * design.screw_radius_m**4 * design.screw_length_m / 2.0


def two_mass_frequencies_hz(mass_1: float, mass_2: float, stiffness_12: float, stiffness_2: float = 0.0) -> tuple[float, float]:
    """Natural frequencies of two masses on springs: ``1 --k12-- 2 --k2-- ground`` [Hz].

    The closed form of the axial-torsional mode (``docs/actuator.md``): with masses
    ``m_1 = (J_motor + J_screw) (2 pi / l)^2`` and ``m_2`` the axial mass of screw and
    nut on the thread stiffness ``k12`` (the screw rolling through a held nut, k2 = 0),
    or the motor and screw inertias through the lead on the coupling and the thread
    stiffness (a screw held axially).  Any consistent units (rotational masses and
    stiffnesses are equivalent after division by ``h^2``).  Returns (low, high); a free
    system's rigid mode is 0.
    """
    m = np.diag([mass_1, mass_2])
    k = np.array([[stiffness_12, -stiffness_12], [-stiffness_12, stiffness_12 + stiffness_2]])
    eigenvalues = np.sort(np.linalg.eigvals(np.linalg.solve(m, k)).real)
    eigenvalues = np.where(np.abs(eigenvalues) < 1e-12 * np.max(np.abs(eigenvalues)), 0.0, eigenvalues)
    low, high = (math.sqrt(max(v, 0.0)) / (2.0 * math.pi) for v in eigenvalues)
    return low, high
