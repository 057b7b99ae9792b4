"""Thread meshing stiffness: screw side, nut side, series, projections, assembly totals.

Load path: screw flank -> roller -> nut flank.  At equal normal load Q the two
contacts of one roller thread act in series, so their approaches add
(``delta = delta_s + delta_n``) and the tangent stiffnesses combine as
``1/k = 1/k_s + 1/k_n`` (the study's ``K_H``).  A spring of stiffness k along the
unit normal ``n = cos(b) e_r + sin(b) e_z`` has the stiffness matrix ``k n n^T``:
its axial stiffness is ``k sin^2 b`` and its radial stiffness ``k cos^2 b``.

Assembly totals sum ``k g g^T`` over all ``n x m`` thread contacts with the
wrench vector ``g = [n; (p - c) x n]`` of a contact at point p about the
reference point c on the screw axis: the 6 x 6 support stiffness matrix of a
rigid screw on its threads (DOF ``ux, uy, uz, rx, ry, rz``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from .geometry import RelativeCurvature, ThreadGeometry, roller_nut_contact, screw_roller_contact
from .hertz import HertzContact, HertzMethod
from .laws import series_stiffness_coefficient

#: Default limit of the Hertz peak pressure [Pa]: the static-capacity contact stress
#: of through-hardened bearing steel for ball contacts, ISO 76:2006 (4200 MPa).
DEFAULT_PRESSURE_LIMIT_PA = 4.2e9


#: Axial positions of the contacts: all rollers at the same positions, or shifted
#: with the roller azimuth by the screw's multi-start helix (:func:`thread_phase_shift_m`).
Phasing = Literal["off", "helical"]
PHASINGS: tuple[str, ...] = get_args(Phasing)
#: One loaded flank per thread (preloaded by a dead load), or both flanks of every
#: thread, preloaded against each other.
PreloadArrangement = Literal["single-flank", "opposed-flanks"]
PRELOAD_ARRANGEMENTS: tuple[str, ...] = get_args(PreloadArrangement)


class ContactValidityWarning(UserWarning):
    """Half-space Hertz theory is outside its range (ellipse off the flank, overload)."""


@dataclass(frozen=True)
class ThreadMeshing:
    """The two Hertz contacts of one roller thread.

    Attributes
    ----------
    screw_side, nut_side : HertzContact
        Screw/roller and roller/nut contacts.
    screw_curvature, nut_curvature : RelativeCurvature
        Their relative curvatures (principal directions for the flank-fit check).
    contact_angle_rad : float
        beta, from the radial plane.
    """

    screw_side: HertzContact
    nut_side: HertzContact
    screw_curvature: RelativeCurvature
    nut_curvature: RelativeCurvature
    contact_angle_rad: float

    @classmethod
    def from_geometry(
        cls,
        geometry: ThreadGeometry,
        screw_roller_modulus_pa: float,
        roller_nut_modulus_pa: float,
        method: HertzMethod = "exact",
    ) -> "ThreadMeshing":
        """Hertz contacts from the flank geometry (:mod:`contact_laws.geometry`)."""
        *_, screw_curv = screw_roller_contact(geometry)
        *_, nut_curv = roller_nut_contact(geometry)
        return cls(
            screw_side=HertzContact.from_curvature(screw_curv, screw_roller_modulus_pa, method),
            nut_side=HertzContact.from_curvature(nut_curv, roller_nut_modulus_pa, method),
            screw_curvature=screw_curv,
            nut_curvature=nut_curv,
            contact_angle_rad=geometry.contact_angle_rad,
        )

    @property
    def series_coefficient_n_per_m1p5(self) -> float:
        """k of the series pair in ``Q = k delta^1.5`` [N/m^1.5]."""
        return float(
            series_stiffness_coefficient(
                self.screw_side.stiffness_coefficient_n_per_m1p5,
                self.nut_side.stiffness_coefficient_n_per_m1p5,
            )
        )

    def series_deflection_m(self, load_n: np.ndarray | float) -> np.ndarray:
        """Normal approach of the pair, ``delta_s + delta_n`` [m]."""
        return self.screw_side.deflection_m(load_n) + self.nut_side.deflection_m(load_n)

    def series_secant_stiffness_n_per_m(self, load_n: np.ndarray | float) -> np.ndarray:
        """``Q / (delta_s + delta_n)`` [N/m]."""
        return np.asarray(load_n, dtype=float) / self.series_deflection_m(load_n)

    def series_tangent_stiffness_n_per_m(self, load_n: np.ndarray | float) -> np.ndarray:
        """``(1/k_s + 1/k_n)^-1`` of the tangent stiffnesses [N/m]."""
        ks = self.screw_side.tangent_stiffness_n_per_m(load_n)
        kn = self.nut_side.tangent_stiffness_n_per_m(load_n)
        return ks * kn / (ks + kn)

    def axial_tangent_stiffness_n_per_m(self, load_n: np.ndarray | float) -> np.ndarray:
        """Series tangent stiffness projected on the axis, ``k sin^2 b`` [N/m]."""
        return self.series_tangent_stiffness_n_per_m(load_n) * np.sin(self.contact_angle_rad) ** 2

    def radial_tangent_stiffness_n_per_m(self, load_n: np.ndarray | float) -> np.ndarray:
        """Series tangent stiffness projected on the radius, ``k cos^2 b`` [N/m]."""
        return self.series_tangent_stiffness_n_per_m(load_n) * np.cos(self.contact_angle_rad) ** 2

    def normal_load_from_axial_n(self, axial_load_per_thread_n: np.ndarray | float) -> np.ndarray:
        """Normal load of a thread carrying the axial load ``F_a``: ``F_a / sin b`` [N]."""
        return np.asarray(axial_load_per_thread_n, dtype=float) / np.sin(self.contact_angle_rad)

    def validity_messages(
        self,
        load_n: float,
        flank_length_m: float,
        pressure_limit_pa: float = DEFAULT_PRESSURE_LIMIT_PA,
    ) -> list[str]:
        """Reasons why half-space Hertz theory does not hold at ``load_n``.

        Checks, per side, that the extent of the contact ellipse along the flank
        profile (``2 sqrt(a^2 (t.d_a)^2 + b^2 (t.d_b)^2)`` with t the profile
        tangent) fits within ``flank_length_m``, and that the peak pressure is
        below ``pressure_limit_pa``.
        """
        beta = self.contact_angle_rad
        tangent = np.array([-np.sin(beta), 0.0, np.cos(beta)])  # flank profile at theta = 0
        out = []
        for side, contact, curvature in (
            ("screw", self.screw_side, self.screw_curvature),
            ("nut", self.nut_side, self.nut_curvature),
        ):
            a, b = contact.semi_axes_m(load_n)
            extent = 2.0 * np.sqrt(
                (a * (tangent @ curvature.direction_a)) ** 2 + (b * (tangent @ curvature.direction_b)) ** 2
            )
            if extent > flank_length_m:
                out.append(
                    f"{side}-side contact ellipse spans {extent * 1e6:.0f} µm along the flank, "
                    f"more than the flank length {flank_length_m * 1e6:.0f} µm at Q = {load_n:.3g} N: "
                    "the ellipse is truncated and half-space Hertz theory does not hold"
                )
            p0 = float(contact.max_pressure_pa(load_n))
            if p0 > pressure_limit_pa:
                out.append(
                    f"{side}-side peak pressure {p0 / 1e6:.0f} MPa exceeds the limit "
                    f"{pressure_limit_pa / 1e6:.0f} MPa at Q = {load_n:.3g} N"
                )
        return out

    def warn_if_invalid(
        self,
        load_n: float,
        flank_length_m: float,
        pressure_limit_pa: float = DEFAULT_PRESSURE_LIMIT_PA,
    ) -> list[str]:
        """Issue a :class:`ContactValidityWarning` per message; return the messages."""
        messages = self.validity_messages(load_n, flank_length_m, pressure_limit_pa)
        for message in messages:
            warnings.warn(message, ContactValidityWarning, stacklevel=2)
        return messages


def flank_length_m(pitch_m: float, contact_angle_rad: float) -> float:
    """Flank length of a sharp-V thread, ``P / (2 cos b)`` [m] (an upper bound)."""
    return pitch_m / (2.0 * np.cos(contact_angle_rad))


@dataclass(frozen=True, eq=False)
class ContactLayout:
    """Positions and normals of the screw-side thread contacts.

    The project's one source of contact geometry (every model derives its contact
    positions from it).  Order: flank family (0, then 1 for opposed flanks), then
    roller, then thread.

    Attributes
    ----------
    points_m : ndarray, shape (N, 3)
        Contact points on the screw flank (radius r_s) [m]; ``N = n m`` (single
        flank) or ``2 n m`` (opposed flanks).
    normals : ndarray, shape (N, 3)
        Unit normal of the force the screw exerts on the roller:
        ``cos b e_r + sin b e_z`` (flank 0) or ``cos b e_r - sin b e_z`` (flank 1,
        mirrored in z).
    roller_index, thread_index, flank_index : ndarray of int, shape (N,)
    roller_angles_rad : ndarray, shape (n,)
    thread_positions_m : ndarray, shape (m,)
        Axial positions of the engaged threads without phasing [m].
    screw_shift_m, nut_shift_m : ndarray, shape (n,)
        Axial phase shift of each roller's screw-side contacts (applied to
        ``points_m``) and the nut helix's phase at the roller (see
        :func:`contact_layout`) [m].
    phasing, arrangement : str
    """

    points_m: np.ndarray
    normals: np.ndarray
    roller_index: np.ndarray
    thread_index: np.ndarray
    roller_angles_rad: np.ndarray
    thread_positions_m: np.ndarray
    flank_index: np.ndarray | None = None
    screw_shift_m: np.ndarray | None = None
    nut_shift_m: np.ndarray | None = None
    phasing: str = "off"
    arrangement: str = "single-flank"

    @property
    def flank_families(self) -> int:
        """1 (single flank) or 2 (opposed flanks)."""
        return 2 if self.arrangement == "opposed-flanks" else 1


def roller_angles_rad(roller_count: int, first_roller_angle_rad: float = 0.0) -> np.ndarray:
    """Equally spaced roller azimuths ``theta_i = theta_0 + 2 pi i / n``."""
    return first_roller_angle_rad + 2.0 * np.pi * np.arange(roller_count) / roller_count


def thread_positions_m(threads_per_roller: int, pitch_m: float, centre_m: float) -> np.ndarray:
    """Axial positions of the engaged threads, one pitch apart, centred on ``centre_m``."""
    return centre_m + pitch_m * (np.arange(threads_per_roller) - 0.5 * (threads_per_roller - 1))


def thread_phase_shift_m(roller_angle_rad: np.ndarray, starts: int, pitch_m: float) -> np.ndarray:
    """Axial phase of an ``N``-start helix of pitch P at the azimuths theta [m].

    The flank of a right-hand thread with N starts (lead ``N P``) passes the
    azimuth theta at ``z0 + N P theta / (2 pi)`` modulo P.  Returned wrapped into
    ``[-P/2, P/2)``: ``P (x - floor(x + 1/2))`` with ``x = N theta / (2 pi)``.
    For Table 1 (N_s = 5, n = 11 rollers) roller i is shifted by
    ``P wrap(5 i / 11)``: every multiple of P/11 once.
    """
    x = starts * np.asarray(roller_angle_rad, dtype=float) / (2.0 * np.pi)
    return pitch_m * (x - np.floor(x + 0.5))


def contact_layout(
    roller_count: int,
    threads_per_roller: int,
    pitch_m: float,
    centre_m: float,
    screw_radius_m: float,
    contact_angle_rad: float,
    first_roller_angle_rad: float = 0.0,
    *,
    phasing: Phasing = "off",
    screw_starts: int = 1,
    nut_starts: int | None = None,
    arrangement: PreloadArrangement = "single-flank",
) -> ContactLayout:
    """Screw-side contact points and normals of all thread contacts.

    Parameters
    ----------
    phasing : {"off", "helical"}
        ``off``: roller i's threads sit at ``z_j`` (the study's model, every roller
        at the same positions).  ``helical``: at ``z_j + s_i`` with the screw
        helix's phase at the roller, ``s_i = thread_phase_shift_m(theta_i, N_s, P)``:
        the screw's N_s-start flank reaches the azimuth theta_i at that height,
        and the roller (held axially by the carrier at the nut centre, free to
        spin) meshes with it there.  The nut side meets the nut helix, whose phase
        at theta_i is ``thread_phase_shift_m(theta_i, N_n, P)`` (``nut_shift_m``):
        for N_n = N_s (Table 1) the same shift as the screw side, so a roller
        meshes with both at one spin angle.  The models put the nut-side contact
        on the line of action of the screw-side one (``mbs_models.contacts``), so
        it carries the screw-side shift plus a roller-independent offset, which
        equals the nut helix's phase whenever ``N_n - N_s`` is a multiple of n
        (otherwise the rollers cannot all mesh; ``geometry_inconsistencies``).
    screw_starts, nut_starts : int
        N_s and N_n (``helical`` only; ``nut_starts`` defaults to ``screw_starts``).
    arrangement : {"single-flank", "opposed-flanks"}
        ``opposed-flanks`` adds, for every contact, one at the same point on the
        opposite flank with the normal mirrored in z (``cos b e_r - sin b e_z``).
    """
    if phasing not in PHASINGS:
        raise ValueError(f"phasing = {phasing!r} is unknown; allowed {', '.join(PHASINGS)}")
    if arrangement not in PRELOAD_ARRANGEMENTS:
        raise ValueError(f"arrangement = {arrangement!r} is unknown; allowed {', '.join(PRELOAD_ARRANGEMENTS)}")
    theta = roller_angles_rad(roller_count, first_roller_angle_rad)
    z = thread_positions_m(threads_per_roller, pitch_m, centre_m)
    if phasing == "helical":
        screw_shift = thread_phase_shift_m(theta, screw_starts, pitch_m)
        nut_shift = thread_phase_shift_m(theta, screw_starts if nut_starts is None else nut_starts, pitch_m)
    else:
        screw_shift = np.zeros(roller_count)
        nut_shift = np.zeros(roller_count)
    families = 2 if arrangement == "opposed-flanks" else 1
    roller = np.tile(np.repeat(np.arange(roller_count), threads_per_roller), families)
    thread = np.tile(np.arange(threads_per_roller), roller_count * families)
    flank = np.repeat(np.arange(families), roller_count * threads_per_roller)
    th = theta[roller]
    points = np.stack(
        [screw_radius_m * np.cos(th), screw_radius_m * np.sin(th), z[thread] + screw_shift[roller]], axis=1
    )
    normals = contact_normals(th, contact_angle_rad)
    normals[flank == 1, 2] *= -1.0
    return ContactLayout(
        points, normals, roller, thread, theta, z, flank, screw_shift, nut_shift, phasing, arrangement
    )


def contact_normals(roller_angle_rad: np.ndarray, contact_angle_rad: float) -> np.ndarray:
    """Unit normals ``n = cos(b) e_r + sin(b) e_z`` of screw-on-roller contacts, shape (N, 3).

    The project's one definition of the contact normal: beta measured from the
    radial plane, ``e_r`` the radial unit vector at the roller azimuth theta
    (docs/contact.md).  The force of the screw on a roller acts along +n; its
    axial component is ``Q sin(b)``.  (The opposed flank of
    :func:`contact_layout` mirrors it in z.)
    """
    th = np.asarray(roller_angle_rad, dtype=float)
    c, s = np.cos(contact_angle_rad), np.sin(contact_angle_rad)
    return np.stack([c * np.cos(th), c * np.sin(th), np.full_like(th, s)], axis=1)


def support_stiffness_matrix(
    points_m: np.ndarray,
    normals: np.ndarray,
    stiffness_n_per_m: np.ndarray | float,
    reference_point_m: np.ndarray,
) -> np.ndarray:
    """6 x 6 stiffness of a rigid body on normal springs: ``sum k g g^T``.

    ``g = [n; (p - c) x n]`` maps the rigid-body motion
    ``(u, phi)`` about c to the spring elongation ``n . (u + phi x (p - c))``.
    DOF order: ``ux, uy, uz, rx, ry, rz`` [N/m, N, N m/rad].
    """
    arm = np.asarray(points_m) - np.asarray(reference_point_m)
    g = np.hstack([normals, np.cross(arm, normals)])
    k = np.broadcast_to(np.asarray(stiffness_n_per_m, dtype=float), (g.shape[0],))
    return (g * k[:, None]).T @ g


@dataclass(frozen=True, eq=False)
class AssemblyStiffness:
    """Support stiffness of the screw on all thread contacts at one load.

    Attributes
    ----------
    axial_load_n : float
        Total axial load carried by the threads [N].
    thread_normal_loads_n : ndarray, shape (n*m,)
        Normal load of each thread contact [N].
    contact_stiffness_n_per_m : ndarray, shape (n*m,)
        Series tangent stiffness of each thread contact [N/m].
    matrix : ndarray, shape (6, 6)
        :func:`support_stiffness_matrix` about the centre of the engaged zone.
    """

    axial_load_n: float
    thread_normal_loads_n: np.ndarray
    contact_stiffness_n_per_m: np.ndarray
    matrix: np.ndarray

    @property
    def axial_stiffness_n_per_m(self) -> float:
        """K_zz [N/m]."""
        return float(self.matrix[2, 2])

    @property
    def radial_stiffness_n_per_m(self) -> float:
        """Lateral K_xx (= K_yy for n >= 3 equally spaced rollers) [N/m]."""
        return float(self.matrix[0, 0])

    @property
    def tilting_stiffness_n_m_per_rad(self) -> float:
        """K for rotation about x through the zone centre [N m/rad]."""
        return float(self.matrix[3, 3])


def assembly_stiffness(
    meshing: ThreadMeshing,
    layout: ContactLayout,
    axial_load_n: float,
    load_share: np.ndarray | None = None,
    nut_side_load_share: np.ndarray | None = None,
) -> AssemblyStiffness:
    """Assembly totals for ``n`` rollers x ``m`` threads under a total axial load.

    Parameters
    ----------
    meshing : ThreadMeshing
    layout : ContactLayout
    axial_load_n : float
        Total axial load [N], > 0.
    load_share : ndarray, shape (N,), optional
        Relative load of each contact (normalised to mean 1); uniform by default,
        so that each thread carries ``Q = F_a / (n m sin b)``.  With opposed
        flanks (``2 n m`` contacts) every flank family carries the preload
        ``F_a`` against the other: the same Q on each flank.
    nut_side_load_share : ndarray, shape (N,), optional
        The nut side's relative loads where they differ from the screw side's
        (the three-body share), in the same normalisation (the screw side's mean);
        the pair's tangent is then ``(1/k_s(Q_s) + 1/k_n(Q_n))^-1``.
    """
    if axial_load_n <= 0.0:
        raise ValueError(f"axial_load_n must be > 0, got {axial_load_n}")
    count = layout.points_m.shape[0]
    share = np.ones(count) if load_share is None else np.asarray(load_share, dtype=float)
    if share.shape != (count,) or np.any(share < 0.0) or share.sum() <= 0.0:
        raise ValueError(f"load_share must be {count} non-negative weights")
    total = share.sum()
    share = share * count / total
    per_family = count // layout.flank_families
    q = meshing.normal_load_from_axial_n(axial_load_n / per_family) * share
    if nut_side_load_share is None:
        k = meshing.series_tangent_stiffness_n_per_m(q)
    else:
        nut_share = np.asarray(nut_side_load_share, dtype=float)
        if nut_share.shape != (count,) or np.any(nut_share < 0.0):
            raise ValueError(f"nut_side_load_share must be {count} non-negative weights")
        q_n = meshing.normal_load_from_axial_n(axial_load_n / per_family) * nut_share * count / total
        k_s = np.asarray(meshing.screw_side.tangent_stiffness_n_per_m(q), dtype=float)
        k_n = np.asarray(meshing.nut_side.tangent_stiffness_n_per_m(q_n), dtype=float)
        k = k_s * k_n / (k_s + k_n)
    centre = np.array([0.0, 0.0, float(np.mean(layout.thread_positions_m))])
    matrix = support_stiffness_matrix(layout.points_m, layout.normals, k, centre)
    return AssemblyStiffness(axial_load_n, q, k, matrix)
