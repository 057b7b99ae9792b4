"""Thread-contact springs of a modelled PRSA, shared by the linear and Exudyn models.

Every engaged thread of every roller has a screw-side and a nut-side contact.  A
contact is a spring along the fixed normal ``n = cos(b) e_r + sin(b) e_z``:

* screw side: at the screw flank point ``p`` (radius r_s, thread position z);
  approach ``delta_s = n . (u_screw(p) - u_roller(p))``;
* nut side: on the same line of action, at the nut pitch radius,
  ``q = p + (2 r_r / cos b) n``; approach ``delta_n = n . (u_roller(q) - u_nut(q))``.

Placing both on one line (through the centre of the roller's profile arc, which
lies on the roller axis) means a roller carries no couple under a uniform preload,
so the load share stays uniform as in the study and in
:func:`contact_laws.assembly_stiffness`.  For rigid bodies the approach along n does
not depend on where on the line the spring is attached.  (Pairing each screw flank
with the nut flank at the same axial position would instead load each roller with
a couple ``2 Q r_r sin b`` per thread; see ``docs/model.md``.)

With ``lumped_contacts = N`` the threads of each roller are split into N
contiguous groups; a group's spring sits at the group's mean position with the
summed Hertz coefficient and preload (exact for a uniform approach).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contact_laws import ContactLawSet, contact_normals, roller_angles_rad

from .mesh import thread_groups
from .options import ModelOptions
from .parameters import PRSADesign


def hertz_coefficient_from_tangent(tangent_n_per_m: np.ndarray, preload_n: np.ndarray) -> np.ndarray:
    """Coefficient k of ``F = k delta^1.5`` with tangent ``k_t`` at force ``F0``.

    From ``k_t = 1.5 k^(2/3) F0^(1/3)``: ``k = (k_t / (1.5 F0^(1/3)))^1.5``.
    """
    return (np.asarray(tangent_n_per_m) / (1.5 * np.cbrt(np.asarray(preload_n)))) ** 1.5


@dataclass(frozen=True, eq=False)
class ContactSet:
    """All contact springs (per thread or lumped) of a model, SI units.

    Attributes
    ----------
    roller_index : ndarray of int, shape (N,)
    thread_count : ndarray of int, shape (N,)
        Number of engaged threads each spring stands for.
    z_m : ndarray, shape (N,)
        Axial position of the screw-side contact point.
    screw_points_m, nut_points_m, normals : ndarray, shape (N, 3)
    preload_n : ndarray, shape (N,)
        Normal force of each spring at the preload.
    screw_tangent_n_per_m, nut_tangent_n_per_m : ndarray, shape (N,)
        Tangent stiffness of each side at the preload (stiffness scale applied).
    roller_centres_m : ndarray, shape (n, 3)
    roller_angles_rad : ndarray, shape (n,)
    """

    roller_index: np.ndarray
    thread_count: np.ndarray
    z_m: np.ndarray
    screw_points_m: np.ndarray
    nut_points_m: np.ndarray
    normals: np.ndarray
    preload_n: np.ndarray
    screw_tangent_n_per_m: np.ndarray
    nut_tangent_n_per_m: np.ndarray
    roller_centres_m: np.ndarray
    roller_angles_rad: np.ndarray

    @property
    def count(self) -> int:
        return int(self.z_m.size)

    @property
    def series_tangent_n_per_m(self) -> np.ndarray:
        """Series tangent stiffness of each screw-nut pair [N/m]."""
        ks, kn = self.screw_tangent_n_per_m, self.nut_tangent_n_per_m
        return ks * kn / (ks + kn)

    @property
    def screw_coefficient_n_per_m1p5(self) -> np.ndarray:
        return hertz_coefficient_from_tangent(self.screw_tangent_n_per_m, self.preload_n)

    @property
    def nut_coefficient_n_per_m1p5(self) -> np.ndarray:
        return hertz_coefficient_from_tangent(self.nut_tangent_n_per_m, self.preload_n)

    @property
    def series_coefficient_n_per_m1p5(self) -> np.ndarray:
        return hertz_coefficient_from_tangent(self.series_tangent_n_per_m, self.preload_n)

    @property
    def screw_preload_deflection_m(self) -> np.ndarray:
        """``1.5 F0 / k_t`` of the screw side [m]."""
        return 1.5 * self.preload_n / self.screw_tangent_n_per_m

    @property
    def nut_preload_deflection_m(self) -> np.ndarray:
        return 1.5 * self.preload_n / self.nut_tangent_n_per_m


def build_contacts(design: PRSADesign, options: ModelOptions) -> ContactSet:
    """Contact springs of ``design`` as modelled by ``options``."""
    n, m = design.roller_count, design.threads_per_roller
    beta = design.contact_angle_rad
    q = design.thread_normal_preload_n
    meshing = design.thread_meshing()
    ks = float(meshing.screw_side.tangent_stiffness_n_per_m(q))
    kn = float(meshing.nut_side.tangent_stiffness_n_per_m(q))
    if options.thread_stiffness_n_per_m is not None:
        factor = options.thread_stiffness_n_per_m / (ks * kn / (ks + kn))
        ks, kn = ks * factor, kn * factor
    ks *= options.stiffness_scale
    kn *= options.stiffness_scale

    z_threads = design.contact_layout().thread_positions_m
    groups = thread_groups(m, options.lumped_contacts)
    group_z = np.array([z_threads[g].mean() for g in groups])
    group_count = np.array([g.size for g in groups])

    theta = roller_angles_rad(n, design.first_roller_angle_rad)
    roller = np.repeat(np.arange(n), group_z.size)
    z = np.tile(group_z, n)
    count = np.tile(group_count, n)
    th = theta[roller]
    e_r = np.stack([np.cos(th), np.sin(th), np.zeros_like(th)], axis=1)
    normals = contact_normals(th, beta)
    screw_points = design.screw_radius_m * e_r + z[:, None] * np.array([0.0, 0.0, 1.0])
    nut_points = screw_points + (2.0 * design.roller_radius_m / math.cos(beta)) * normals
    centres = np.stack(
        [
            (design.screw_radius_m + design.roller_radius_m) * np.cos(theta),
            (design.screw_radius_m + design.roller_radius_m) * np.sin(theta),
            np.full(n, design.nut_centre_m),
        ],
        axis=1,
    )
    return ContactSet(
        roller_index=roller,
        thread_count=count,
        z_m=z,
        screw_points_m=screw_points,
        nut_points_m=nut_points,
        normals=normals,
        preload_n=q * count,
        screw_tangent_n_per_m=ks * count,
        nut_tangent_n_per_m=kn * count,
        roller_centres_m=centres,
        roller_angles_rad=theta,
    )


def contact_law_set(contacts: ContactSet, options: ModelOptions) -> ContactLawSet:
    """The nonlinear law of every contact spring of a model, in the models' order.

    Roller form: the screw sides of all contacts, then the nut sides; study form:
    one series spring per contact.  Hertz coefficients from the tangent stiffness
    at the preload (:func:`hertz_coefficient_from_tangent`), viscous coefficients
    from ``options.damping`` (``c = 2 zeta k_t / (2 pi f_ref)``), the preload force
    of each spring, and ``options.damping.contact_damping_model``.  The Exudyn
    vectorized contacts and the harmonic balance both evaluate this law.
    """
    spec = options.damping
    if options.form == "study":
        tangent = contacts.series_tangent_n_per_m
        preload = contacts.preload_n
    else:
        tangent = np.concatenate([contacts.screw_tangent_n_per_m, contacts.nut_tangent_n_per_m])
        preload = np.concatenate([contacts.preload_n, contacts.preload_n])
    return ContactLawSet(
        stiffness_coefficient_n_per_m1p5=hertz_coefficient_from_tangent(tangent, preload),
        damping_n_s_per_m=spec.contact_damping_n_s_per_m(tangent),
        preload_n=preload,
        damping_model=spec.contact_damping_model,
    )
