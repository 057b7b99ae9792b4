"""Thread-tooth compliance of the screw, roller and nut teeth (linear, SI units).

Every roller thread contact is, besides the Hertz contact of the two flanks, a
chain of *linear* elastic deformations: the loaded tooth bends, shears and tilts
and shifts on its root, and the radial component of the thread load expands the
nut and compresses the screw.  This module gives these compliances in closed form
from the design's thread profile, as linear springs to be put in series with each
Hertz contact (the ``series_stiffness_n_per_m`` of
:class:`contact_laws.laws.ContactLawSet`).

Conventions
-----------
* ``beta`` (``contact_angle_rad``) is the project's contact angle, measured from the
  *radial plane* (:mod:`contact_laws.geometry`): the normal thread load ``Q`` has
  the axial component ``W = Q sin(beta)`` and the radial component
  ``Q cos(beta) = W cot(beta)``.
* The tooth formulas are written, like Yamamoto's, with the *flank half-angle*
  ``phi`` -- the angle between a straight flank and the radial direction, i.e. the
  angle of the flank normal from the screw axis: ``phi = pi/2 - beta``.  The
  study's ``beta = 45 deg`` gives ``phi = 45 deg``, a 90 deg included thread angle
  (the usual roller-screw profile).  The ratio radial/axial load is
  ``tan(phi) = cot(beta)``.
* Tooth compliances are first computed *per unit circumferential length* of
  thread, as axial deflection [m] per axial line load [N/m], i.e. in m^2/N
  (``..._m2_per_n``); one contact's compliance [m/N] is that divided by the
  effective circumferential width of the contact (:func:`effective_width_m`).
* "Axial" compliances are Yamamoto's: the axial displacement of the load point
  per axial load ``W``.  A linear spring along the contact normal in series with
  the Hertz contact must have the *normal* compliance ``c_n = c_a sin^2(beta)``:
  an axial relative displacement ``w`` of the two bodies approaches the flanks by
  ``w sin(beta)`` and a normal spring ``k_n`` carries the axial force
  ``k_n sin^2(beta) w`` (:mod:`contact_laws.assembly`).

Tooth profile (the study is silent; :func:`tooth_profiles`)
----------------------------------------------------------
Symmetric trapezoidal tooth of flank half-angle ``phi`` on a flat root, the same
for screw, roller and nut (all three share the pitch ``P = L_r / m``), with three
named fractions of the pitch:

* tooth thickness at the contact line (the pitch line, where the project puts
  the contact points) ``b = P / 2`` (``pitch_line_thickness_fraction``): tooth
  and gap equal, the symmetric profile of a thread that meshes with an equal
  thread;
* crest flat ``t_c = P / 8`` (``crest_flat_fraction``), the crest truncation of
  the ISO 68-1 basic profile (flat ``P/8`` on the major diameter);
* root gap (flat between two teeth at the root) ``g = P / 16``
  (``root_gap_fraction``), so the root thickness is ``a = P - g`` and the radial
  clearance between a crest and the mating root is ``(t_c - g) / (2 tan phi)``
  (12.5 um for Table 1).  Root corners are sharp: a real root fillet is modelled
  neither here nor in the FE check (:mod:`contact_laws.tooth_fe`); it would add
  material at the root and stiffen the tooth.

The roller's flank is a circular arc of radius ``r_r / cos(beta)`` (4.95 mm for
Table 1, :mod:`contact_laws.geometry`); over the 0.23 mm flank it deviates from its
tangent by less than ``(0.12 mm)^2 / (2 * 4.95 mm) = 1.5 um``, 0.7 % of the
tooth thickness, so its tooth is treated as straight-flanked too.

Closed forms
------------
Yamamoto, A. (1980), *The Theory and Computation of Threads Connection*, Yokendo,
Tokyo (in Japanese) -- the tooth terms of the classical threaded-joint load
distribution (after Sopwith, D. G. (1948), "The distribution of load in screw
threads", *Proc. IMechE* 159), used for planetary roller screws by e.g. Zhang,
Liu, Tong & Ma (2016), "Load distribution of planetary roller screw mechanism and
its improvement approach", *Proc. IMechE C* 230.  With the root thickness ``a``,
the thickness ``b`` at the load line, the load height above the root
``c = (a - b) / (2 tan phi)``, the pitch ``P``, Young's modulus E and Poisson's
ratio nu, the axial deflection of the load point per axial line load ``W`` [N/m]
(plane strain) is the sum of

* bending (Euler-Bernoulli, tapered cantilever from the root to the load line,
  loaded by ``W`` and by the radial component ``W tan(phi)`` acting at the
  flank, ``b/2`` off the centre line)::

      d1 / W = (1 - nu^2) 3 / (4 E) { [1 - (2 - b/a)^2 + 2 ln(a/b)] cot^3(phi)
                                      - 4 (c/a)^2 tan(phi) }

* shear (shear correction 6/5 of the rectangular section)::

      d2 / W = (1 + nu) 6 / (5 E) cot(phi) ln(a/b)

* root rotation (the elastic half-plane under the root moment
  ``M = W (c - (b/2) tan(phi))``)::

      d3 / W = (1 - nu^2) 12 c / (pi E a^2) (c - (b/2) tan(phi))

* root translation (the half-plane under the uniform root shear ``W / a``, the
  root centre relative to the surface point one pitch away)::

      d4 / W = (1 - nu^2) 2 / (pi E) [ (P/a) ln((P + a/2) / (P - a/2))
                                        + (1/2) ln(4 P^2 / a^2 - 1) ]

Terms 1, 2 and 4 are re-derived in the functions below (the tests check them
against quadratures of their defining integrals); term 3 takes Yamamoto's root
compliance ``12 (1 - nu^2) / (pi E a^2)`` as given.  The 2-D FE of
:mod:`contact_laws.tooth_fe` checks the sum: for Table 1's stubby 90 deg tooth the
closed form is 9 % above the FE under a line load (docs/teeth.md).

Radial terms (Yamamoto's radial expansion of the nut and contraction of the
bolt): the thread loads of all ``n`` rollers at one thread position are
smeared into a uniform pressure ``p = n W_c cot(beta) / (2 pi r P)`` on the
cylinder of the pitch radius r and axial length P (``W_c`` the axial load of one
contact); the radial displacement ``u`` of that cylinder (Lamé, plane stress)
opens the flanks axially by ``u cot(beta)``:

* nut (thick cylinder ``r_n .. r_n,o`` under internal pressure)::

      u = p r_n / E [ (r_no^2 + r_n^2) / (r_no^2 - r_n^2) + nu ]

* screw (solid cylinder under external pressure)::

      u = p r_s (1 - nu) / E

so that one contact's axial compliance is ``n cot^2(beta) (u / (p r)) / (2 pi P)``
(``r`` cancels).  The smeared pressure holds when all rollers carry the same load
(the uniform share and the axial modes); it is not the compliance of a single
roller's load.

Effective width
---------------
The closed forms are per unit length of thread; a roller contact loads the thread
over its Hertz ellipse (about 0.13 mm for Table 1) and the tooth spreads the load
along the thread.  One contact's compliance is the per-length one divided by the
effective width ``w = kappa P`` (``effective_width_pitches``, capped at the thread
length per contact, :func:`effective_width_m`).  The default ``kappa`` is the value
for which the closed form reproduces the 3-D compliance that the tooth adds to the
Hertz approach: the Fourier (2.5-D) FE of the straight tooth under the Hertz
pressure at the preload, minus the same for the flat half-space that Hertz theory
assumes (:func:`contact_laws.tooth_fe.tooth_contact_fe`; docs/teeth.md).  A
smaller width, e.g. the ratio of 2-D to 3-D compliance in Yamamoto's own measure
(0.75 P), would count the contact's half-space near field twice.

Why this module is long: the closed forms are written out in full above, with their
conventions and sources, next to the functions that implement each term; the design-level
profiles and springs are :mod:`mbs_models.tooth_springs`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from .materials import Material


#: The three toothed bodies.
Body = Literal["screw", "roller", "nut"]
BODIES: tuple[str, ...] = get_args(Body)
#: Tooth compliance models of :func:`tooth_series_stiffness`.
ToothModel = Literal["off", "closed-form"]
TOOTH_MODELS: tuple[str, ...] = get_args(ToothModel)

#: Default profile fractions of the pitch (module docstring).
DEFAULT_PITCH_LINE_THICKNESS_FRACTION = 0.5
DEFAULT_CREST_FLAT_FRACTION = 1.0 / 8.0
DEFAULT_ROOT_GAP_FRACTION = 1.0 / 16.0
#: Default effective circumferential width of one contact, in pitches
#: (:func:`effective_width_m`): the width for which the closed form reproduces the
#: tooth's 3-D excess compliance over the half-space for Table 1's screw contact at the
#: preload (Fourier FE: 5.54, 5.37, 5.29 P on meshes r = 0, 1, 2; 5.24 P extrapolated;
#: docs/teeth.md).
DEFAULT_EFFECTIVE_WIDTH_PITCHES = 5.25


def _range_error(name: str, value: float, allowed: str, reason: str = "") -> ValueError:
    text = f"{name} = {value:.6g} is out of range; allowed {allowed}"
    return ValueError(text + (f": {reason}" if reason else ""))


def _check_positive(name: str, value: float, unit: str = "m") -> None:
    if not (isinstance(value, (int, float, np.integer, np.floating)) and math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} = {value!r} is out of range; allowed (0, inf) {unit}")


@dataclass(frozen=True)
class ToothProfile:
    """Axial-plane profile of one body's thread tooth (symmetric trapezoid, SI units).

    The tooth is a trapezoid standing on the flat root line: axial thickness
    ``a`` at the root, ``b`` at the contact (load) line, ``t_c`` at the crest;
    both flanks straight at the half-angle ``phi = pi/2 - beta`` from the radial
    direction.  Heights follow: the load height ``c = (a - b) / (2 tan phi)``
    above the root, the tooth height ``(a - t_c) / (2 tan phi)``.

    Attributes
    ----------
    body : {"screw", "roller", "nut"}
        Which body the tooth belongs to (the nut's is an internal thread: its
        tooth points inwards; the plane tooth problem is the same).
    pitch_m : float
        Axial pitch P [m].
    contact_angle_rad : float
        The project's contact angle beta from the radial plane, in (0, pi/2).
    root_thickness_m : float
        a: tooth thickness at the root line [m], in (b, P].
    load_thickness_m : float
        b: tooth thickness at the contact line [m], in (t_c, a).
    crest_thickness_m : float
        t_c: crest flat [m], in (0, b).
    pitch_radius_m : float
        Radius of the contact line (the body's pitch radius) [m].
    effective_width_m : float
        Circumferential length of thread over which one contact's load is taken
        to be carried, dividing the per-unit-length compliances
        (:func:`effective_width_m`) [m].
    contacts_per_turn : int
        Loaded contacts per turn of this tooth's flank (n for screw and nut, 1
        for a roller flank): ``2 pi r / contacts_per_turn`` caps the width.
    load_patch_length_m : float
        Extent of the Hertz contact ellipse along the flank profile at the design's
        preload [m] (used by the FE models; the closed forms take a line load).
    load_patch_width_m : float
        Extent of the Hertz contact ellipse along the thread at the preload [m]
        (used by the effective-width FE).
    """

    body: str
    pitch_m: float
    contact_angle_rad: float
    root_thickness_m: float
    load_thickness_m: float
    crest_thickness_m: float
    pitch_radius_m: float
    effective_width_m: float
    contacts_per_turn: int = 1
    load_patch_length_m: float = 0.0
    load_patch_width_m: float = 0.0

    def __post_init__(self) -> None:
        if self.body not in BODIES:
            raise ValueError(f"body = {self.body!r} is unknown; allowed {', '.join(BODIES)}")
        for name in ("pitch_m", "root_thickness_m", "load_thickness_m", "crest_thickness_m",
                     "pitch_radius_m", "effective_width_m"):
            _check_positive(name, getattr(self, name))
        beta = self.contact_angle_rad
        if not (math.isfinite(beta) and 0.0 < beta < 0.5 * math.pi):
            raise _range_error("contact_angle_rad", beta, "(0, 1.5708) rad", "measured from the radial plane")
        p, a, b, t = self.pitch_m, self.root_thickness_m, self.load_thickness_m, self.crest_thickness_m
        if not a <= p:
            raise _range_error("root_thickness_m", a, f"(load_thickness_m, pitch_m] = ({b:.6g}, {p:.6g}] m",
                               "the tooth must fit in one pitch")
        if not b < a:
            raise _range_error("load_thickness_m", b, f"(crest_thickness_m, root_thickness_m) = ({t:.6g}, {a:.6g}) m",
                               "the tooth must widen from the contact line to the root")
        if not t < b:
            raise _range_error("crest_thickness_m", t, f"(0, load_thickness_m) = (0, {b:.6g}) m",
                               "the tooth must narrow from the contact line to the crest")
        if isinstance(self.contacts_per_turn, bool) or not isinstance(self.contacts_per_turn, (int, np.integer)) \
                or self.contacts_per_turn < 1:
            raise ValueError(f"contacts_per_turn = {self.contacts_per_turn!r} is out of range; allowed integers >= 1")
        if not (math.isfinite(self.load_patch_length_m) and 0.0 <= self.load_patch_length_m):
            raise _range_error("load_patch_length_m", self.load_patch_length_m, "[0, inf) m")
        if not (math.isfinite(self.load_patch_width_m) and 0.0 <= self.load_patch_width_m):
            raise _range_error("load_patch_width_m", self.load_patch_width_m, "[0, inf) m")
        if self.load_patch_length_m > 2.0 * self.flank_length_m:
            raise _range_error("load_patch_length_m", self.load_patch_length_m,
                               f"[0, {2.0 * self.flank_length_m:.6g}] m", "the patch must fit on the flank")
        if self.tooth_height_m >= self.pitch_radius_m:
            raise _range_error("pitch_radius_m", self.pitch_radius_m, f"({self.tooth_height_m:.6g}, inf) m",
                               "the tooth must be lower than its pitch radius")
        cap = self.circumferential_length_per_contact_m
        if self.effective_width_m > cap * (1.0 + 1e-12):
            raise _range_error("effective_width_m", self.effective_width_m, f"(0, {cap:.6g}] m",
                               f"at most the thread length per contact, 2 pi r / {self.contacts_per_turn}")

    # -- derived geometry -------------------------------------------------------------
    @property
    def flank_half_angle_rad(self) -> float:
        """phi = pi/2 - beta: flank angle from the radial direction [rad]."""
        return 0.5 * math.pi - self.contact_angle_rad

    @property
    def load_height_m(self) -> float:
        """c = (a - b) / (2 tan phi): height of the contact line above the root [m]."""
        return (self.root_thickness_m - self.load_thickness_m) / (2.0 * math.tan(self.flank_half_angle_rad))

    @property
    def tooth_height_m(self) -> float:
        """(a - t_c) / (2 tan phi): root-to-crest height [m]."""
        return (self.root_thickness_m - self.crest_thickness_m) / (2.0 * math.tan(self.flank_half_angle_rad))

    @property
    def addendum_m(self) -> float:
        """Height of the crest above the contact line [m]."""
        return self.tooth_height_m - self.load_height_m

    @property
    def root_gap_m(self) -> float:
        """P - a: root flat between two neighbouring teeth [m]."""
        return self.pitch_m - self.root_thickness_m

    @property
    def flank_length_m(self) -> float:
        """Straight flank length from root to crest, ``height / cos(phi)`` [m]."""
        return self.tooth_height_m / math.cos(self.flank_half_angle_rad)

    @property
    def root_radius_m(self) -> float:
        """Radius of the root line: pitch radius minus (screw, roller) or plus (nut) c [m]."""
        sign = 1.0 if self.body == "nut" else -1.0
        return self.pitch_radius_m + sign * self.load_height_m

    @property
    def circumferential_length_per_contact_m(self) -> float:
        """Thread length per loaded contact on this flank, ``2 pi r / contacts`` [m]."""
        return 2.0 * math.pi * self.pitch_radius_m / self.contacts_per_turn


@dataclass(frozen=True)
class ToothCompliance:
    """Yamamoto's axial compliance of one tooth, term by term.

    Per-unit-length terms are the axial deflection of the load point [m] per axial
    line load [N/m] (m^2/N); dividing by ``effective_width_m`` gives one contact's
    axial compliance [m/N].

    Attributes
    ----------
    bending_m2_per_n, shear_m2_per_n, root_rotation_m2_per_n, root_translation_m2_per_n : float
        Yamamoto's terms d1..d4 per unit axial line load (bending can be negative
        for a stubby tooth whose load line passes near the root centre).
    effective_width_m : float
    contact_angle_rad : float
    """

    bending_m2_per_n: float
    shear_m2_per_n: float
    root_rotation_m2_per_n: float
    root_translation_m2_per_n: float
    effective_width_m: float
    contact_angle_rad: float

    @property
    def total_m2_per_n(self) -> float:
        """d1 + d2 + d3 + d4 per unit axial line load [m^2/N]."""
        return self.bending_m2_per_n + self.shear_m2_per_n + self.root_rotation_m2_per_n + self.root_translation_m2_per_n

    @property
    def axial_compliance_m_per_n(self) -> float:
        """One contact's axial compliance, ``total / effective_width`` [m/N]."""
        return self.total_m2_per_n / self.effective_width_m

    @property
    def normal_compliance_m_per_n(self) -> float:
        """Compliance along the contact normal, ``axial sin^2(beta)`` [m/N]."""
        return self.axial_compliance_m_per_n * math.sin(self.contact_angle_rad) ** 2

    @property
    def axial_stiffness_n_per_m(self) -> float:
        """1 / axial compliance [N/m]."""
        return 1.0 / self.axial_compliance_m_per_n

    def terms_m_per_n(self) -> dict[str, float]:
        """Each term as one contact's axial compliance [m/N]."""
        w = self.effective_width_m
        return {
            "bending": self.bending_m2_per_n / w,
            "shear": self.shear_m2_per_n / w,
            "root_rotation": self.root_rotation_m2_per_n / w,
            "root_translation": self.root_translation_m2_per_n / w,
        }


def _check_material(material: Material) -> tuple[float, float]:
    e, nu = material.youngs_modulus_pa, material.poisson_ratio
    _check_positive("youngs_modulus_pa", e, "Pa")
    if not (math.isfinite(nu) and -1.0 < nu < 0.5):
        raise _range_error("poisson_ratio", nu, "(-1, 0.5)")
    return e, nu


def bending_compliance_m2_per_n(
    root_thickness_m: float,
    load_thickness_m: float,
    flank_half_angle_rad: float,
    youngs_modulus_pa: float,
    poisson_ratio: float,
) -> float:
    """Yamamoto's bending term d1 / W [m^2/N] (plane strain).

    Euler-Bernoulli bending of the tapered cantilever of thickness
    ``t(y) = a - 2 y tan(phi)`` from the root (y = 0) to the load line
    (y = c, t = b), under the axial line load W and the radial line load
    ``W tan(phi)`` at ``x = b/2``; the axial deflection of the load point by the
    unit-load method, ``int_0^c M(y) (c - y) / (E' I(y)) dy`` with
    ``M = W (c - y - (b/2) tan phi)``, ``I = t^3 / 12``, ``E' = E / (1 - nu^2)``,
    integrates to::

        d1 / W = (1 - nu^2) 3 / (4 E) { [1 - (2 - b/a)^2 + 2 ln(a/b)] cot^3(phi)
                                        - 4 (c/a)^2 tan(phi) }

    (Yamamoto 1980).
    """
    a, b, phi = root_thickness_m, load_thickness_m, flank_half_angle_rad
    c = (a - b) / (2.0 * math.tan(phi))
    # 1 - (2 - b/a)^2 + 2 ln(a/b) with eps = 1 - b/a, written so that the O(eps^3)
    # result of a slender tooth survives rounding: -2 eps - eps^2 - 2 log1p(-eps)
    eps = (a - b) / a
    taper = -2.0 * eps - eps**2 - 2.0 * math.log1p(-eps)
    bracket = taper / math.tan(phi) ** 3 - 4.0 * (c / a) ** 2 * math.tan(phi)
    return (1.0 - poisson_ratio**2) * 3.0 / (4.0 * youngs_modulus_pa) * bracket


def shear_compliance_m2_per_n(
    root_thickness_m: float,
    load_thickness_m: float,
    flank_half_angle_rad: float,
    youngs_modulus_pa: float,
    poisson_ratio: float,
) -> float:
    """Yamamoto's shear term d2 / W [m^2/N].

    ``int_0^c (6/5) W / (G t(y)) dy`` with ``G = E / (2 (1 + nu))`` and the taper
    of :func:`bending_compliance_m2_per_n`::

        d2 / W = (1 + nu) 6 / (5 E) cot(phi) ln(a/b)
    """
    a, b, phi = root_thickness_m, load_thickness_m, flank_half_angle_rad
    return (1.0 + poisson_ratio) * 6.0 / (5.0 * youngs_modulus_pa) * -math.log1p(-(a - b) / a) / math.tan(phi)


def root_rotation_compliance_m2_per_n(
    root_thickness_m: float,
    load_thickness_m: float,
    flank_half_angle_rad: float,
    youngs_modulus_pa: float,
    poisson_ratio: float,
) -> float:
    """Yamamoto's root-rotation term d3 / W [m^2/N].

    The root of width a turns on the elastic half-plane by
    ``theta = 12 (1 - nu^2) M / (pi E a^2)`` under the root moment
    ``M = W (c - (b/2) tan(phi))``, moving the load line axially by ``theta c``::

        d3 / W = (1 - nu^2) 12 c / (pi E a^2) (c - (b/2) tan(phi))

    (Yamamoto 1980).  Negative when the load line passes the root on the
    far side of its centre (``c < (b/2) tan(phi)``).
    """
    a, b, phi = root_thickness_m, load_thickness_m, flank_half_angle_rad
    c = (a - b) / (2.0 * math.tan(phi))
    return (1.0 - poisson_ratio**2) * 12.0 * c / (math.pi * youngs_modulus_pa * a**2) * (c - 0.5 * b * math.tan(phi))


def root_translation_compliance_m2_per_n(
    root_thickness_m: float,
    pitch_m: float,
    youngs_modulus_pa: float,
    poisson_ratio: float,
) -> float:
    """Yamamoto's root-translation (root shear) term d4 / W [m^2/N].

    The tangential surface displacement of an elastic half-plane (plane strain)
    under the uniform shear traction ``W / a`` on ``|x| < a/2`` is
    ``u(x) = -(2 (1 - nu^2) / (pi E)) (W / a) int ln|x - s| ds`` (Johnson,
    *Contact Mechanics*, 1985, ch. 2); the root centre relative to the surface point one pitch away,
    ``u(0) - u(P)``, is::

        d4 / W = (1 - nu^2) 2 / (pi E) [ (P/a) ln((P + a/2) / (P - a/2))
                                          + (1/2) ln(4 P^2 / a^2 - 1) ]

    (Yamamoto 1980).  Needs ``a < 2 P``.
    """
    a, p = root_thickness_m, pitch_m
    if not a < 2.0 * p:
        raise _range_error("root_thickness_m", a, f"(0, 2 pitch_m) = (0, {2.0 * p:.6g}) m")
    bracket = (p / a) * math.log((p + 0.5 * a) / (p - 0.5 * a)) + 0.5 * math.log(4.0 * p**2 / a**2 - 1.0)
    return (1.0 - poisson_ratio**2) * 2.0 / (math.pi * youngs_modulus_pa) * bracket


def yamamoto_tooth_compliance(profile: ToothProfile, material: Material) -> ToothCompliance:
    """Yamamoto's closed-form axial compliance of one tooth (module docstring).

    Parameters
    ----------
    profile : ToothProfile
    material : Material
        The tooth's body material (E, nu; plane strain).

    Returns
    -------
    ToothCompliance
        The four terms per unit circumferential length and the effective width.
    """
    e, nu = _check_material(material)
    a, b, phi = profile.root_thickness_m, profile.load_thickness_m, profile.flank_half_angle_rad
    return ToothCompliance(
        bending_m2_per_n=bending_compliance_m2_per_n(a, b, phi, e, nu),
        shear_m2_per_n=shear_compliance_m2_per_n(a, b, phi, e, nu),
        root_rotation_m2_per_n=root_rotation_compliance_m2_per_n(a, b, phi, e, nu),
        root_translation_m2_per_n=root_translation_compliance_m2_per_n(a, profile.pitch_m, e, nu),
        effective_width_m=profile.effective_width_m,
        contact_angle_rad=profile.contact_angle_rad,
    )


# ------------------------------------------------------------------------------ radial (Lamé) terms
def lame_bore_displacement_m(pressure_pa: float, inner_radius_m: float, outer_radius_m: float,
                             material: Material) -> float:
    """Radial displacement of the bore of a thick cylinder under internal pressure [m].

    Lamé, plane stress (open ends, sigma_z = 0)::

        u(r_i) = p r_i / E [ (r_o^2 + r_i^2) / (r_o^2 - r_i^2) + nu ]

    (Timoshenko & Goodier, *Theory of Elasticity*, 3rd ed. 1970, ch. 4).
    Positive outwards.
    """
    e, nu = _check_material(material)
    _check_positive("inner_radius_m", inner_radius_m)
    if not (math.isfinite(outer_radius_m) and outer_radius_m > inner_radius_m):
        raise _range_error("outer_radius_m", outer_radius_m, f"({inner_radius_m:.6g}, inf) m",
                           "the cylinder wall must have a thickness")
    ri2, ro2 = inner_radius_m**2, outer_radius_m**2
    return pressure_pa * inner_radius_m / e * ((ro2 + ri2) / (ro2 - ri2) + nu)


def solid_cylinder_displacement_m(pressure_pa: float, radius_m: float, material: Material) -> float:
    """Radial displacement of a solid cylinder under external pressure [m] (negative:
    inwards).  Plane stress: ``sigma_r = sigma_theta = -p``, ``u = -p r (1 - nu) / E``."""
    e, nu = _check_material(material)
    _check_positive("radius_m", radius_m)
    return -pressure_pa * radius_m * (1.0 - nu) / e


@dataclass(frozen=True)
class RingCompliance:
    """Radial expansion of the nut or contraction of the screw, as one contact's axial compliance.

    Attributes
    ----------
    body : {"screw", "nut"}
    radius_m : float
        Radius of the loaded cylinder (the pitch radius) [m].
    radial_displacement_per_pressure_m_per_pa : float
        ``|u| / p`` of the Lamé solution [m/Pa].
    pressure_per_contact_axial_load_pa_per_n : float
        Smeared pressure per axial load of one contact, ``n cot(beta) / (2 pi r P)``
        [Pa/N] (all n rollers of one thread position loaded alike).
    contact_angle_rad : float
    """

    body: str
    radius_m: float
    radial_displacement_per_pressure_m_per_pa: float
    pressure_per_contact_axial_load_pa_per_n: float
    contact_angle_rad: float

    @property
    def axial_compliance_m_per_n(self) -> float:
        """``(|u| / p) (p / W_c) cot(beta)``: the radial displacement opens the flanks
        axially by ``u cot(beta)`` [m/N]."""
        return (self.radial_displacement_per_pressure_m_per_pa * self.pressure_per_contact_axial_load_pa_per_n
                / math.tan(self.contact_angle_rad))

    @property
    def radial_compliance_m_per_n(self) -> float:
        """Radial displacement per radial load of one contact, ``|u| / (W_c cot beta)`` [m/N]."""
        return self.radial_displacement_per_pressure_m_per_pa * self.pressure_per_contact_axial_load_pa_per_n \
            / (1.0 / math.tan(self.contact_angle_rad))


def effective_width_m(pitch_m: float, pitch_radius_m: float, contacts_per_turn: int,
                      effective_width_pitches: float = DEFAULT_EFFECTIVE_WIDTH_PITCHES) -> float:
    """Circumferential length over which one contact's load is taken to act [m].

    ``w = min(kappa P, 2 pi r / contacts_per_turn)``: ``kappa`` pitches of thread
    (module docstring, "Effective width"), at most the thread length per contact.
    """
    _check_positive("pitch_m", pitch_m)
    _check_positive("pitch_radius_m", pitch_radius_m)
    if not (math.isfinite(effective_width_pitches) and effective_width_pitches > 0.0):
        raise _range_error("effective_width_pitches", effective_width_pitches, "(0, inf)")
    if isinstance(contacts_per_turn, bool) or not isinstance(contacts_per_turn, (int, np.integer)) or contacts_per_turn < 1:
        raise ValueError(f"contacts_per_turn = {contacts_per_turn!r} is out of range; allowed integers >= 1")
    return min(effective_width_pitches * pitch_m, 2.0 * math.pi * pitch_radius_m / contacts_per_turn)


# ------------------------------------------------------------------------------ series stiffness
@dataclass(frozen=True)
class ToothStiffness:
    """Linear compliances in series with one roller thread's two Hertz contacts.

    Screw side: screw tooth + roller tooth + screw contraction; nut side: nut tooth
    + roller tooth + nut expansion.  Axial compliances are Yamamoto's (axial
    displacement per axial contact load); the stiffnesses along the contact normal
    (``..._stiffness_n_per_m``, to put in series with the Hertz law, e.g. the
    ``series_stiffness_n_per_m`` of :class:`~contact_laws.laws.ContactLawSet`) are
    ``1 / (c_axial sin^2 beta)``.  With ``tooth = "off"`` every compliance is 0 and
    every stiffness infinite.

    Attributes
    ----------
    tooth : {"off", "closed-form"}
    contact_angle_rad : float
    screw_tooth, roller_tooth, nut_tooth : ToothCompliance or None
    screw_ring, nut_ring : RingCompliance or None
    """

    tooth: str
    contact_angle_rad: float
    screw_tooth: ToothCompliance | None = None
    roller_tooth: ToothCompliance | None = None
    nut_tooth: ToothCompliance | None = None
    screw_ring: RingCompliance | None = None
    nut_ring: RingCompliance | None = None

    @staticmethod
    def _tooth(term: ToothCompliance | None) -> float:
        return 0.0 if term is None else term.axial_compliance_m_per_n

    @staticmethod
    def _ring(term: RingCompliance | None) -> float:
        return 0.0 if term is None else term.axial_compliance_m_per_n

    @property
    def screw_side_axial_compliance_m_per_n(self) -> float:
        """Screw tooth + roller tooth + screw ring [m/N] (axial)."""
        return self._tooth(self.screw_tooth) + self._tooth(self.roller_tooth) + self._ring(self.screw_ring)

    @property
    def nut_side_axial_compliance_m_per_n(self) -> float:
        """Nut tooth + roller tooth + nut ring [m/N] (axial)."""
        return self._tooth(self.nut_tooth) + self._tooth(self.roller_tooth) + self._ring(self.nut_ring)

    def _stiffness(self, axial_compliance: float, projection: float) -> float:
        normal = axial_compliance * projection
        return math.inf if normal == 0.0 else 1.0 / normal

    @property
    def screw_side_stiffness_n_per_m(self) -> float:
        """Linear stiffness along the contact normal, screw side [N/m] (inf when off)."""
        return self._stiffness(self.screw_side_axial_compliance_m_per_n, math.sin(self.contact_angle_rad) ** 2)

    @property
    def nut_side_stiffness_n_per_m(self) -> float:
        """Linear stiffness along the contact normal, nut side [N/m] (inf when off)."""
        return self._stiffness(self.nut_side_axial_compliance_m_per_n, math.sin(self.contact_angle_rad) ** 2)

    @property
    def screw_side_axial_stiffness_n_per_m(self) -> float:
        """``1 / screw_side_axial_compliance`` [N/m] (inf when off)."""
        return self._stiffness(self.screw_side_axial_compliance_m_per_n, 1.0)

    @property
    def nut_side_axial_stiffness_n_per_m(self) -> float:
        """``1 / nut_side_axial_compliance`` [N/m] (inf when off)."""
        return self._stiffness(self.nut_side_axial_compliance_m_per_n, 1.0)

    def terms_m_per_n(self) -> dict[str, float]:
        """Every term as one contact's axial compliance [m/N], keyed ``body.term``."""
        out: dict[str, float] = {}
        for body, term in (("screw", self.screw_tooth), ("roller", self.roller_tooth), ("nut", self.nut_tooth)):
            if term is not None:
                out.update({f"{body}.{k}": v for k, v in term.terms_m_per_n().items()})
        for body, ring in (("screw", self.screw_ring), ("nut", self.nut_ring)):
            if ring is not None:
                out[f"{body}.ring"] = ring.axial_compliance_m_per_n
        return out
