"""Sliding friction at the thread contacts and the quasi-static efficiency of the roller screw.

Contact positions (the derivation of ``docs/actuator.md``, equivalent to the contact
of two helicoids in Jones & Velinsky 2013, *J. Mech. Des.* 135:051003, to the order
used here).  Every flank is a helicoid: the flank of a body of lead ``l`` is carried
into itself by "turn by phi about the body's axis and advance by h phi", ``h = l / 2
pi``, so at a point ``p`` of it with normal ``n`` and arm ``a`` from the axis::

    n . (e_z x a) + h n_z = 0.                                       (H)

Two touching flanks share ``p`` and ``n``, so (H) holds for both bodies at once.  With
the roller on the x axis, the point on the pitch circle of the screw (or nut), ``p = r
(cos alpha, sin alpha, 0)``, and the contact angle in the local axial plane through it,
the screw's (nut's) condition (H) fixes the normal's circumferential component and the
roller's fixes the point's azimuth ``alpha`` off the line of centres
(:func:`helicoid_contact`, solved exactly).  To first order in h / r, in the frame of
the line of centres::

    n_t = -n_z (h_A - h_r) / R,   alpha = (r n_t + h_A n_z) / (r n_x)

(``h_A`` the screw's or nut's, ``h_r`` the roller's, ``R`` the distance of the axes):
the screw-roller contact sits 0.7 deg off the line of centres for Table 1, the
roller-nut contact on it (equal roller and nut helix angles).

Kinematics (nut fixed; the rollers' orbit and spin set by the ring gears and by
rolling at the pitch points, :func:`roller_screw_kinematics`): the screw turns at
``w_s``, the carrier at ``w_c = w_s r_s / (2 R)``, each roller spins at ``-w_c R /
r_r``; the axial velocities of screw and rollers follow from the two conditions that
no contact opens or closes (``n . v_rel = 0``): the screw advances ``h_s w_s``, the
rollers stay with the nut.  The relative velocity at each contact is then tangent to
both flanks: it is the slip.  Rolling ends and sliding begins by Carter's saturation
creepage ``xi_sat = mu a / R`` (Carter 1926; Johnson 1985, *Contact Mechanics*,
sec. 8.3), with ``a`` the contact ellipse's half-extent and ``R`` the relative radius
of curvature along the rolling direction: ``rolling`` (no slip), ``micro-slip``
(slide-to-roll ratio ``xi < xi_sat``: traction ``mu Q (1 - (1 - xi/xi_sat)^2)``),
``sliding`` (``xi >= xi_sat``: Coulomb ``mu Q`` against the slip).  For Table 1 the
screw-roller contact slides along the flank at ``h_s w_s / cos(b)``
(slide-to-roll 0.043, against ``xi_sat = 0.0015`` at mu = 0.1) and the roller-nut
contact rolls.

Efficiency (:func:`efficiency`): the normal loads from the axial balance of the
screw and of each roller with the friction forces' axial components, and the power
balance ``T w = F v + sum mu Q |v_slip|`` (lossless ring gears and carrier; no
rolling resistance, spin or lubricant losses).  For a single sliding contact this is
exactly the classic screw's ``eta = tan(lambda) / tan(lambda + rho')`` with
``tan(rho') = mu cos(lambda) / n_z`` (``= mu / cos(theta_n)`` for the normal-section
flank angle), which the roller screw reduces to with its rollers locked to the nut
(``arrangement = "locked-rollers"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from .geometry import ThreadGeometry
from .hertz import HertzContact

#: The rollers orbit and spin (the roller screw) or are locked to the nut (a sliding screw).
Arrangement = Literal["planetary", "locked-rollers"]
ARRANGEMENTS: tuple[str, ...] = get_args(Arrangement)
#: Allowed Coulomb friction coefficient.
FRICTION_COEFFICIENT_RANGE = (0.0, 0.5)
#: Allowed regularisation velocities [m/s] of the harmonic balance's regularised Coulomb law
#: (:mod:`mbs_models.steady_state.friction`).
REGULARISATION_VELOCITY_RANGE_M_PER_S = (1e-9, 1.0)
CONTACT_TYPES = ("screw-roller", "roller-nut")


@dataclass(frozen=True)
class ContactPoint:
    """A thread contact of the roller on the +x axis (frame of the screw axis).

    Attributes
    ----------
    point_m : ndarray, shape (3,)
    normal : ndarray, shape (3,)
        Unit normal of the force the inner body exerts on the outer (screw on roller,
        roller on nut).
    offset_rad : float
        Azimuth of the point off the line of centres.
    """

    point_m: np.ndarray
    normal: np.ndarray
    offset_rad: float


def helicoid_contact(radius_m: float, lead_m: float, roller_radius_m: float, roller_lead_m: float,
                     centre_distance_m: float, contact_angle_rad: float) -> ContactPoint:
    """The point on the pitch circle of radius ``radius_m`` (screw or nut) where a flank of
    that body (lead ``lead_m``, contact angle ``contact_angle_rad`` in its axial plane
    through the point) and a roller flank (axis at ``centre_distance_m`` on +x, lead
    ``roller_lead_m``) share their normal.

    The body's flank normal at azimuth alpha is the helicoid's,
    ``(cos b, -sin b h / r, sin b) / N`` in the local (radial, circumferential, axial)
    frame, which satisfies the body's condition (H) exactly; the roller's condition (H)
    fixes alpha (Newton's method, to round-off)."""
    h_a, h_r = lead_m / (2.0 * math.pi), roller_lead_m / (2.0 * math.pi)
    c, s = math.cos(contact_angle_rad), math.sin(contact_angle_rad)
    local = np.array([c, -s * h_a / radius_m, s])
    local /= np.linalg.norm(local)
    centre = np.array([centre_distance_m, 0.0, 0.0])
    ez = np.array([0.0, 0.0, 1.0])

    def geometry(alpha: float) -> tuple[np.ndarray, np.ndarray]:
        ca, sa = math.cos(alpha), math.sin(alpha)
        n = np.array([local[0] * ca - local[1] * sa, local[0] * sa + local[1] * ca, local[2]])
        return radius_m * np.array([ca, sa, 0.0]), n

    def residual(alpha: float) -> float:
        p, n = geometry(alpha)
        return float(n @ np.cross(ez, p - centre) + h_r * n[2])

    # first order: n_t = -n_z (h_A - h_r) / R in the frame of the line of centres
    alpha = (radius_m * (-s * (h_a - h_r) / abs(centre_distance_m)) + h_a * s) / (radius_m * c)
    for _ in range(30):
        r = residual(alpha)
        if abs(r) < 1e-16 * radius_m:
            break
        step = 1e-7
        alpha -= r / ((residual(alpha + step) - residual(alpha - step)) / (2.0 * step))
    point, normal = geometry(alpha)
    return ContactPoint(point, normal, float(alpha))


@dataclass(frozen=True)
class ContactKinematics:
    """Velocities at one contact type (per unit of nothing: SI at the given speed).

    Attributes
    ----------
    name : {"screw-roller", "roller-nut"}
    contact : ContactPoint
    slip_velocity_m_s : ndarray, shape (3,)
        Velocity of the inner body's surface relative to the outer's at the point
        (tangent to both flanks).
    rolling_velocity_m_s : ndarray, shape (3,)
        Entrainment velocity: the mean tangential velocity of the two surfaces
        relative to the contact point, which moves with the carrier (the speed at
        which the contact travels over them).
    """

    name: str
    contact: ContactPoint
    slip_velocity_m_s: np.ndarray
    rolling_velocity_m_s: np.ndarray

    @property
    def slip_speed_m_s(self) -> float:
        return float(np.linalg.norm(self.slip_velocity_m_s))

    @property
    def rolling_speed_m_s(self) -> float:
        return float(np.linalg.norm(self.rolling_velocity_m_s))

    @property
    def slide_roll_ratio(self) -> float:
        """Creepage ``xi = |v_slip| / |v_roll|`` (0 without slip, inf if it slips without rolling)."""
        roll, slip = self.rolling_speed_m_s, self.slip_speed_m_s
        if slip == 0.0:
            return 0.0
        return math.inf if roll == 0.0 else slip / roll

    @property
    def slips(self) -> bool:
        """The contact slips (its slip is not the round-off of pure rolling)."""
        return self.slip_speed_m_s > 0.0


@dataclass(frozen=True)
class RollerScrewKinematics:
    """Rigid-body rates of a roller screw with the nut fixed (SI, rad/s and m/s)."""

    arrangement: str
    screw_rate_rad_s: float
    carrier_rate_rad_s: float
    roller_spin_rad_s: float
    screw_axial_velocity_m_s: float
    roller_axial_velocity_m_s: float
    screw_side: ContactKinematics
    nut_side: ContactKinematics

    @property
    def contacts(self) -> tuple[ContactKinematics, ContactKinematics]:
        return self.screw_side, self.nut_side


def roller_screw_kinematics(geometry: ThreadGeometry, leads_m: tuple[float, float, float], screw_rate_rad_s: float,
                            arrangement: Arrangement = "planetary") -> RollerScrewKinematics:
    """Contact kinematics of the roller screw (module docstring).

    Parameters
    ----------
    geometry : ThreadGeometry
        Pitch radii and contact angle (its helix angles are not used: ``leads_m``).
    leads_m : (screw, roller, nut)
        Leads ``N P`` of the three threads [m].
    screw_rate_rad_s : float
        The screw's angular velocity relative to the nut.
    arrangement : {"planetary", "locked-rollers"}
        ``planetary``: carrier ``w_s r_s / (2 R)``, roller spin ``-w_c R / r_r``
        (rolling at both pitch points, the ring gears); ``locked-rollers``: carrier,
        spin and the rollers' axial motion locked to the nut.
    """
    if arrangement not in ARRANGEMENTS:
        raise ValueError(f"arrangement = {arrangement!r} is unknown; allowed {', '.join(ARRANGEMENTS)}")
    g = geometry
    l_s, l_r, l_n = leads_m
    beta = g.contact_angle_rad
    big_r = g.screw_radius_m + g.roller_radius_m
    screw = helicoid_contact(g.screw_radius_m, l_s, g.roller_radius_m, l_r, big_r, beta)
    nut = helicoid_contact(g.nut_radius_m, l_n, g.roller_radius_m, l_r, big_r, beta)
    ws = float(screw_rate_rad_s)
    if arrangement == "planetary":
        wc = ws * g.screw_radius_m / (2.0 * big_r)
        wr = -wc * big_r / g.roller_radius_m
    else:
        wc = wr = 0.0
    ez = np.array([0.0, 0.0, 1.0])
    centre = np.array([big_r, 0.0, 0.0])

    def roller_velocity(p: np.ndarray, axial: float) -> np.ndarray:
        return wc * np.cross(ez, centre) + wr * np.cross(ez, p - centre) + axial * ez

    def screw_velocity(p: np.ndarray, axial: float) -> np.ndarray:
        return ws * np.cross(ez, p) + axial * ez

    # no contact opens or closes: n . v_rel = 0 at both, linear in (v_screw, v_roller)
    p, n = screw.point_m, screw.normal
    q, m = nut.point_m, nut.normal
    base_s = n @ (screw_velocity(p, 0.0) - roller_velocity(p, 0.0))
    base_n = m @ roller_velocity(q, 0.0)
    if arrangement == "planetary":
        v_s, v_r = np.linalg.solve(np.array([[n[2], -n[2]], [0.0, m[2]]]), -np.array([base_s, base_n]))
    else:
        v_s, v_r = -base_s / n[2], 0.0

    def kinematics(name: str, contact: ContactPoint, inner: np.ndarray, outer: np.ndarray) -> ContactKinematics:
        normal = contact.normal
        slip = inner - outer
        slip = slip - (slip @ normal) * normal  # the normal part is zero to round-off by construction
        point = wc * np.cross(ez, contact.point_m) + v_r * ez  # the contact point moves with the carrier
        mean = 0.5 * (inner + outer) - point
        rolling = mean - (mean @ normal) * normal
        scale = max(float(np.linalg.norm(inner)), float(np.linalg.norm(outer)), float(np.linalg.norm(rolling)))
        if np.linalg.norm(slip) <= 1e-12 * scale:  # round-off of pure rolling
            slip = np.zeros(3)
        return ContactKinematics(name, contact, slip, rolling)

    screw_side = kinematics("screw-roller", screw, screw_velocity(p, v_s), roller_velocity(p, v_r))
    nut_side = kinematics("roller-nut", nut, roller_velocity(q, v_r), np.zeros(3))
    return RollerScrewKinematics(arrangement, ws, wc, wr, float(v_s), float(v_r), screw_side, nut_side)


def saturation_creepage(contact: HertzContact, directions: tuple[np.ndarray, np.ndarray], load_n: float,
                        rolling_direction: np.ndarray, friction_coefficient: float) -> float:
    """Carter's saturation creepage ``mu a / R`` along the rolling direction (module
    docstring): ``a`` the contact ellipse's half-extent and ``1/R = 2 (A c_a^2 + B c_b^2)``
    the relative curvature along it (``c`` its direction cosines with the ellipse's
    axes ``directions``)."""
    a, b = (float(x) for x in contact.semi_axes_m(load_n))
    e = rolling_direction / np.linalg.norm(rolling_direction)
    ca, cb = float(e @ directions[0]), float(e @ directions[1])
    norm = math.hypot(ca, cb)
    ca, cb = ca / norm, cb / norm
    extent = 1.0 / math.sqrt((ca / a) ** 2 + (cb / b) ** 2)
    radius = 1.0 / (2.0 * (contact.a_per_m * ca**2 + contact.b_per_m * cb**2))
    return friction_coefficient * extent / radius


def traction_fraction(creepage: float, saturation: float) -> float:
    """Carter's traction ``F / (mu Q)``: ``1 - (1 - xi/xi_sat)^2`` below saturation, 1 above."""
    if saturation <= 0.0 or creepage >= saturation:
        return 1.0 if creepage > 0.0 else 0.0
    return 1.0 - (1.0 - creepage / saturation) ** 2


def regime(kinematics: ContactKinematics, saturation: float) -> str:
    """``rolling``, ``micro-slip`` or ``sliding`` (module docstring); ``stick`` for a
    contact without any relative motion (the locked rollers' nut side)."""
    if not kinematics.slips:
        return "rolling" if kinematics.rolling_speed_m_s > 0.0 else "stick"
    return "sliding" if kinematics.slide_roll_ratio >= saturation else "micro-slip"


@dataclass(frozen=True)
class ContactFriction:
    """Friction at one contact type in one direction of power flow."""

    kinematics: ContactKinematics
    regime: str
    saturation_creepage: float
    effective_coefficient: float
    normal_load_n: float

    @property
    def friction_force_n(self) -> float:
        return self.effective_coefficient * self.normal_load_n

    @property
    def dissipation_w(self) -> float:
        return self.friction_force_n * self.kinematics.slip_speed_m_s


@dataclass(frozen=True)
class PowerFlow:
    """One direction of power flow (forward: the screw's torque drives the load; back-drive:
    the load drives the screw against a torque)."""

    direction: str
    screw_torque_n_m: float
    efficiency: float
    self_locking: bool
    contacts: tuple[ContactFriction, ContactFriction]
    dissipation_w: float


@dataclass(frozen=True)
class EfficiencyResult:
    """Quasi-static efficiency of a roller screw at one load, speed and friction coefficient."""

    friction_coefficient: float
    axial_load_n: float
    screw_speed_rad_s: float
    lead_m: float
    arrangement: str
    forward: PowerFlow
    backdrive: PowerFlow

    @property
    def forward_efficiency(self) -> float:
        return self.forward.efficiency

    @property
    def backdrive_efficiency(self) -> float:
        """0 when the screw is self-locking (the load cannot drive it)."""
        return self.backdrive.efficiency

    @property
    def ideal_torque_n_m(self) -> float:
        """``F l / 2 pi``: the torque without friction."""
        return self.axial_load_n * self.lead_m / (2.0 * math.pi)

    @property
    def friction_torque_n_m(self) -> float:
        """The forward drive torque beyond the ideal one [N m]."""
        return self.forward.screw_torque_n_m - self.ideal_torque_n_m


def efficiency(
    geometry: ThreadGeometry,
    leads_m: tuple[float, float, float],
    screw_side: HertzContact,
    nut_side: HertzContact,
    directions: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
    contacts_count: int,
    axial_load_n: float,
    friction_coefficient: float,
    screw_speed_rad_s: float,
    arrangement: Arrangement = "planetary",
) -> EfficiencyResult:
    """Forward and back-drive efficiency, drive torque and contact friction (module docstring).

    Parameters
    ----------
    screw_side, nut_side : HertzContact
        The two Hertz contacts of a thread (contact size for the saturation creepage).
    directions : ((d_a, d_b) screw side, (d_a, d_b) nut side)
        Principal directions of each contact ellipse (``RelativeCurvature.direction_a/b``).
    contacts_count : int
        Loaded thread contacts per side (``n m``), sharing the load uniformly.
    axial_load_n : float
        The axial load the nut carries, > 0.
    friction_coefficient : float
        Coulomb coefficient mu in [0, 0.5] (the same at every contact).
    screw_speed_rad_s : float
        Screw speed relative to the nut, > 0 (Coulomb friction: the efficiencies do not
        depend on it; the slip velocities scale with it).
    """
    low, high = FRICTION_COEFFICIENT_RANGE
    mu = float(friction_coefficient)
    if not (low <= mu <= high):
        raise ValueError(f"friction_coefficient = {friction_coefficient!r} is out of range; allowed [{low:g}, {high:g}]")
    if not (axial_load_n > 0.0 and math.isfinite(axial_load_n)):
        raise ValueError(f"axial_load_n = {axial_load_n!r} is out of range; allowed (0, inf) N")
    if not (screw_speed_rad_s > 0.0 and math.isfinite(screw_speed_rad_s)):
        raise ValueError(f"screw_speed_rad_s = {screw_speed_rad_s!r} is out of range; allowed (0, inf) rad/s")
    if not (isinstance(contacts_count, int) and contacts_count >= 1):
        raise ValueError(f"contacts_count = {contacts_count!r} is out of range; allowed integers >= 1")
    frictionless_load = axial_load_n / (contacts_count * math.sin(geometry.contact_angle_rad))
    flows = []
    for direction in ("forward", "backdrive"):
        # the loaded flanks (n_z > 0) push the screw towards -z: driven forward it moves to -z,
        # back-driven (the load pushing it) to +z
        rate = -screw_speed_rad_s if direction == "forward" else screw_speed_rad_s
        kin = roller_screw_kinematics(geometry, leads_m, rate, arrangement)
        friction = []
        for k, contact, axes in ((kin.screw_side, screw_side, directions[0]), (kin.nut_side, nut_side, directions[1])):
            if k.slips and mu > 0.0 and k.rolling_speed_m_s > 0.0:
                xi_sat = saturation_creepage(contact, axes, frictionless_load, k.rolling_velocity_m_s, mu)
            else:
                xi_sat = 0.0
            fraction = traction_fraction(k.slide_roll_ratio, xi_sat) if k.slips and mu > 0.0 else 0.0
            friction.append((k, regime(k, xi_sat), xi_sat, mu * fraction))
        # axial balance: screw sum Q_s (n + mu t)_z = F; each roller Q_s (n + mu t)_z = Q_n (m + mu t)_z
        axial = []
        for k, _, _, mu_eff in friction:
            t = k.slip_velocity_m_s / k.slip_speed_m_s if k.slip_speed_m_s > 0.0 else np.zeros(3)
            axial.append(k.contact.normal[2] + mu_eff * t[2])
        q_screw = axial_load_n / (contacts_count * axial[0])
        q_nut = q_screw * axial[0] / axial[1]
        items = tuple(ContactFriction(k, reg, xi, mu_eff, q) for (k, reg, xi, mu_eff), q in zip(friction, (q_screw, q_nut)))
        dissipation = contacts_count * sum(item.dissipation_w for item in items)
        load_power = axial_load_n * abs(kin.screw_axial_velocity_m_s)
        if direction == "forward":
            torque = (load_power + dissipation) / screw_speed_rad_s
            eta, locking = load_power / (load_power + dissipation), False
        else:
            torque = (load_power - dissipation) / screw_speed_rad_s
            eta = (load_power - dissipation) / load_power
            locking = eta <= 0.0
            eta = max(eta, 0.0)
        flows.append(PowerFlow(direction, float(torque), float(eta), bool(locking), items, float(dissipation)))
    return EfficiencyResult(mu, float(axial_load_n), float(screw_speed_rad_s), float(leads_m[0]), arrangement,
                            flows[0], flows[1])


def classic_screw_efficiency(helix_angle_rad: float, friction_coefficient: float, normal_axial_component: float,
                             backdrive: bool = False) -> float:
    """The sliding screw's ``tan(lambda) / tan(lambda + rho')`` (forward) or
    ``tan(lambda - rho') / tan(lambda)`` (back-drive, 0 when self-locking), with
    ``tan(rho') = mu cos(lambda) / n_z``."""
    rho = math.atan(friction_coefficient * math.cos(helix_angle_rad) / normal_axial_component)
    if backdrive:
        return max(math.tan(helix_angle_rad - rho) / math.tan(helix_angle_rad), 0.0)
    return math.tan(helix_angle_rad) / math.tan(helix_angle_rad + rho)
