"""Elastic finite-element models of one thread tooth (scikit-fem): 2-D plane strain and
its Fourier extension along the thread.

Checks the closed forms of :mod:`contact_laws.teeth` (Yamamoto's tooth terms) and
gives the effective circumferential width that turns their per-unit-length
compliance into one contact's (the Fourier model along the thread).  scikit-fem is imported inside the functions, so the
package imports without it.

Model (:func:`tooth_compliance_fe`)
-----------------------------------
The axial-radial plane of one tooth of a :class:`~contact_laws.teeth.ToothProfile`
(local x axial, y radial from the body into the tooth; the nut's internal tooth is
the mirror image, the same plane problem):

* the trapezoidal tooth: root thickness a on the root line y = 0, crest flat t_c
  at the tooth height, straight flanks at the half-angle phi (sharp root corners);
* standing alone on a rectangular block of its body, ``|x| <= L``,
  ``-D <= y <= 0`` (default ``L = D = 20 P``) whose upper face continues the flat
  root line: no neighbouring teeth, the half-plane of Yamamoto's root terms;
* clamped (u = 0) on the far faces ``x = +-L`` and ``y = -D``; traction-free
  elsewhere except for
* the contact load on the right flank, normal to it (direction
  ``-(cos phi, sin phi)``), centred on the contact line y = c and scaled to the
  axial line load W = 1 N/m: either a concentrated line load at the flank point
  (``load_patch_length_m = 0``: the closed form's idealisation), or the line-load
  profile of the Hertz contact, ``q(s) ~ 1 - (2 s / l)^2`` over the length l of the
  contact ellipse along the flank (the elliptical Hertz pressure integrated across
  the thread).

Plane strain (``lambda = E nu / ((1 + nu)(1 - 2 nu))``) is the state of a long
straight tooth loaded uniformly along its length, which is what the per-unit-length
closed forms describe.  (An axisymmetric model would load the whole ring of the
thread and add hoop stiffness; that belongs to the radial Lamé terms, kept
separate.)

Measured quantity (what the closed form measures)
-------------------------------------------------
Yamamoto's sum d1 + d2 + d3 + d4 is the axial displacement of the *section* of the
tooth at the load line relative to the body's surface one pitch away from the
tooth centre (the reference of d4).  The FE returns::

    compliance = -( <mean_x u_x(x, y)>_q - (u_x(-P, 0) + u_x(P, 0)) / 2 ) / W

with ``mean_x`` the mean over the tooth thickness at height y (beam theory's
section displacement; it leaves out most of the local indentation under the load,
which belongs to the Hertz approach), ``<.>_q`` the load-weighted mean over the
loaded heights (the work-conjugate of a distributed load on a beam; the section at
y = c for the line load), and the mean of the two surface points x = +-P (it
cancels the antisymmetric surface displacement of the root moment).  Diagnostics
split it into the root translation ``-(mean u_x(x, 0) - ref) / W``, the root
rotation ``theta <y>_q / W`` (theta the least-squares slope of ``u_y`` along the
root) and the rest (tooth bending + shear).

Contact on a tooth in 3-D (:func:`tooth_contact_fe`)
---------------------------------------------------
Locally the thread is a straight prismatic ridge (helix angle 1-2 deg, radius
8.75 to 44 pitches for Table 1).  Its 3-D response to the Hertz pressure
``p = p0 sqrt(1 - (s/a_s)^2 - (z/a_z)^2)`` (s along the flank, z along the thread)
follows exactly from a cosine transform along z: ``u = (1/pi) int_0^inf U_k cos(kz)
dk``, where each ``U_k`` solves a 2-D problem with three displacement components
``(U_x cos kz, U_y cos kz, U_z sin kz)`` and the strains
``(U_x,x, U_y,y, k U_z, U_x,y + U_y,x, U_z,x - k U_x, U_z,y - k U_y)`` under the
transformed load ``p_k(s) = (p0 / a_z) pi zeta J1(k zeta) / k``,
``zeta = a_z sqrt(1 - (s/a_s)^2)``.  By Parseval the work-conjugate compliance
``int p u_n dA / F^2`` is ``(1/pi) int_0^inf I(k) dk`` with
``I(k) = int p_k U_n,k ds``.  It is computed for the tooth on its block (the
normal displacement of the loaded flank relative to the far clamp) and for the flat
block under the same pressure (the half-space that Hertz theory assumes;
:func:`halfspace_hertz_compliance_fe` reproduces Hertz's ``(3/5)/(a E')`` for a
circle).  Their difference, the *excess*, is what the tooth adds in series with the
Hertz approach; the effective width of the closed form is the width for which
``C_Yamamoto sin^2(beta) / w`` equals it.  (The ratio of 2-D to 3-D compliance in
the section measure above, ``section_effective_width_m``, is about 0.75 P: that
measure contains the contact's half-space near field, which the Hertz approach
already holds.)

Meshes are structured: graded tensor-product quadrilaterals split into triangles,
quadratic (P2) elements; ``refinements`` uniform bisections of a coarse mesh give
the convergence sequence (:func:`mesh_convergence`).

Why this module is long: two FE verifications of the closed forms share one mesh
generator and one set of load and measurement helpers: the plane-strain tooth and the
Fourier (2.5-D) tooth under the Hertz pressure with its half-space reference.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .materials import Material
from .teeth import ToothProfile

#: Gauss points over the loaded heights for the load-weighted section mean.
_PATCH_GAUSS_POINTS = 16


@dataclass(frozen=True)
class ToothFEResult:
    """One 2-D FE solve of a loaded tooth (per unit width, plane strain).

    Attributes
    ----------
    compliance_m2_per_n : float
        Axial compliance of the loaded sections relative to the surface one pitch
        away [m per N/m] (module docstring).
    root_translation_m2_per_n, root_rotation_m2_per_n, tooth_m2_per_n : float
        Its parts: root-section translation, root rotation times the mean load
        height, and the rest (tooth bending + shear).
    surface_compliance_m2_per_n : float
        Load-weighted mean axial displacement of the loaded flank itself relative
        to the same reference (includes the local indentation; ``inf`` for the
        concentrated load, whose point displacement is log-singular).
    load_patch_length_m : float
        Length of the loaded flank patch (0: concentrated line load).
    refinements, element_count, dof_count : int
    """

    compliance_m2_per_n: float
    root_translation_m2_per_n: float
    root_rotation_m2_per_n: float
    tooth_m2_per_n: float
    surface_compliance_m2_per_n: float
    load_patch_length_m: float
    refinements: int
    element_count: int
    dof_count: int


@dataclass(frozen=True)
class MeshConvergence:
    """A sequence of :class:`ToothFEResult` on uniformly refined meshes.

    Attributes
    ----------
    results : tuple of ToothFEResult
        Coarsest first.
    """

    results: tuple[ToothFEResult, ...]

    @property
    def compliances_m2_per_n(self) -> np.ndarray:
        """Compliance on each mesh [m^2/N]."""
        return np.array([r.compliance_m2_per_n for r in self.results])

    @property
    def differences_m2_per_n(self) -> np.ndarray:
        """Successive differences of the compliance [m^2/N] (shrink as the mesh converges)."""
        return np.diff(self.compliances_m2_per_n)

    @property
    def observed_order(self) -> float:
        """``log2`` of the ratio of the last two differences (the convergence rate in h)."""
        d = np.abs(self.differences_m2_per_n)
        if d.size < 2 or d[-1] == 0.0:
            return math.nan
        return float(math.log2(d[-2] / d[-1]))

    @property
    def extrapolated_m2_per_n(self) -> float:
        """Richardson extrapolation of the last three meshes (geometric differences)."""
        c = self.compliances_m2_per_n
        if c.size < 3:
            return float(c[-1])
        d1, d2 = c[-2] - c[-3], c[-1] - c[-2]
        if d1 == 0.0 or d2 / d1 >= 1.0 or d2 / d1 <= 0.0:
            return float(c[-1])
        ratio = d2 / d1
        return float(c[-1] + d2 * ratio / (1.0 - ratio))


@dataclass(frozen=True)
class ContactFEResult:
    """One contact on a tooth by the Fourier (2.5-D) FE (module docstring), unit normal force.

    Attributes
    ----------
    tooth_normal_compliance_m_per_n : float
        Work-conjugate normal displacement of the loaded flank (``int p (-u.n) dA /
        F^2``, relative to the far clamp) of the tooth on its block [m/N].
    halfspace_normal_compliance_m_per_n : float
        The same for the Hertz pressure on the flat block (the body Hertz theory
        assumes) [m/N].
    section_compliance_3d_m_per_n : float
        The 2-D model's measure (axial, load-weighted section mean relative to the
        surface points one pitch away) in 3-D, per axial force [m/N].
    section_compliance_2d_m2_per_n : float
        The same measure in plane strain (k = 0) under the contact's line-load
        profile, per axial line load [m^2/N].
    wavenumbers_per_m : ndarray
    section_integrand, excess_integrand : ndarray
        ``I(k) / I(0)`` of the section measure; the tooth-minus-half-space normal
        work per unit normal force squared at each k [m^2/N].
    refinements, dof_count : int
    """

    tooth_normal_compliance_m_per_n: float
    halfspace_normal_compliance_m_per_n: float
    section_compliance_3d_m_per_n: float
    section_compliance_2d_m2_per_n: float
    wavenumbers_per_m: np.ndarray
    section_integrand: np.ndarray
    excess_integrand: np.ndarray
    refinements: int
    dof_count: int

    @property
    def excess_normal_compliance_m_per_n(self) -> float:
        """Tooth minus half-space normal compliance: what the tooth adds in series with
        the Hertz approach [m/N]."""
        return self.tooth_normal_compliance_m_per_n - self.halfspace_normal_compliance_m_per_n

    @property
    def section_effective_width_m(self) -> float:
        """``C_2D / c_3D`` of the section measure [m]."""
        return self.section_compliance_2d_m2_per_n / self.section_compliance_3d_m_per_n

    def effective_width_m(self, per_length_axial_compliance_m2_per_n: float, contact_angle_rad: float) -> float:
        """Width for which ``C sin^2(beta) / w`` equals the excess normal compliance [m]."""
        return per_length_axial_compliance_m2_per_n * math.sin(contact_angle_rad) ** 2 / self.excess_normal_compliance_m_per_n


# --------------------------------------------------------------------------- mesh
def _graded(start: float, stop: float, first: float, ratio: float) -> np.ndarray:
    """Points from start to stop, steps growing geometrically by ``ratio`` from about ``first``."""
    length = stop - start
    if first >= length:
        return np.array([start, stop])
    n = 1
    while first * (ratio**n - 1.0) / (ratio - 1.0) < length:
        n += 1
    q = ratio ** np.arange(n)
    q *= length / q.sum()
    return start + np.concatenate([[0.0], np.cumsum(q)])


def _divide(start: float, stop: float, size: float) -> np.ndarray:
    n = max(1, math.ceil((stop - start) / size - 1e-9))
    return np.linspace(start, stop, n + 1)


def _quads_to_triangles(index: np.ndarray) -> np.ndarray:
    """Split the quads of a structured node-index grid into triangles (alternating diagonals)."""
    tris = []
    for i in range(index.shape[0] - 1):
        for j in range(index.shape[1] - 1):
            n00, n10, n01, n11 = index[i, j], index[i + 1, j], index[i, j + 1], index[i + 1, j + 1]
            if (i + j) % 2 == 0:
                tris += [[n00, n10, n11], [n00, n11, n01]]
            else:
                tris += [[n00, n10, n01], [n10, n11, n01]]
    return np.array(tris).T


def _tooth_mesh(
    profile: ToothProfile, patch_length_m: float, half_width_m: float, depth_m: float, across: int, growth: float
) -> tuple[np.ndarray, np.ndarray]:
    """Coarse structured triangulation of tooth + block: (points (2, N), triangles (3, M)).

    Grid lines at the root, the patch ends, the load line and the crest; nodes at
    the reference points x = +-P on the root line.
    """
    p, a = profile.pitch_m, profile.root_thickness_m
    tan_phi = math.tan(profile.flank_half_angle_rad)
    c, h = profile.load_height_m, profile.tooth_height_m
    size = a / across
    dy = 0.5 * patch_length_m * math.cos(profile.flank_half_angle_rad)
    marks = sorted({0.0, c - dy, c, c + dy, h})
    y_tooth = np.concatenate(
        [[0.0]] + [_divide(lo, hi, size)[1:] for lo, hi in itertools.pairwise(marks) if hi - lo > 1e-9 * p]
    )
    x_root = np.linspace(-0.5 * a, 0.5 * a, across + 1)
    x_right = np.concatenate([_divide(0.5 * a, p, size)[1:], _graded(p, half_width_m, size, growth)[1:]])
    x_body = np.concatenate([-x_right[::-1], x_root, x_right])
    y_body = -_graded(0.0, depth_m, size, growth)[::-1]
    nx, ny = x_body.size, y_body.size
    gx, gy = np.meshgrid(x_body, y_body, indexing="ij")
    index = np.arange(nx * ny).reshape(nx, ny)
    points = [np.stack([gx.ravel(), gy.ravel()])]
    triangles = [_quads_to_triangles(index)]
    i0 = nx // 2 - across // 2  # x_root sits in the middle of x_body (symmetric grid)
    tooth = np.empty((across + 1, y_tooth.size), dtype=int)
    tooth[:, 0] = index[i0: i0 + across + 1, -1]
    s = np.linspace(-1.0, 1.0, across + 1)
    offset = nx * ny
    for j, y in enumerate(y_tooth[1:], start=1):
        half = 0.5 * a - y * tan_phi
        points.append(np.stack([s * half, np.full(across + 1, y)]))
        tooth[:, j] = offset + np.arange(across + 1)
        offset += across + 1
    triangles.append(_quads_to_triangles(tooth))
    return np.concatenate(points, axis=1), np.concatenate(triangles, axis=1)


@dataclass(frozen=True)
class _Setup:
    mesh: object
    profile: ToothProfile
    patch_length_m: float
    half_width_m: float
    depth_m: float


def _setup(profile: ToothProfile, patch: float, refinements: int, half_width_pitches: float,
           depth_pitches: float, across: int, growth: float) -> _Setup:
    import skfem

    if isinstance(refinements, bool) or not isinstance(refinements, (int, np.integer)) or refinements < 0:
        raise ValueError(f"refinements = {refinements!r} is out of range; allowed integers >= 0")
    if not (math.isfinite(patch) and 0.0 <= patch < profile.flank_length_m):
        raise ValueError(
            f"load_patch_length_m = {patch:.6g} is out of range; allowed [0, {profile.flank_length_m:.6g}) m "
            "(0: a concentrated line load; at most the flank length)"
        )
    half = 0.5 * patch * math.cos(profile.flank_half_angle_rad)
    if patch > 0.0 and not (half < profile.load_height_m and profile.load_height_m + half < profile.tooth_height_m):
        raise ValueError(
            f"load_patch_length_m = {patch:.6g} m is out of range: the patch centred on the contact line must stay "
            f"between root and crest (at most {2.0 * min(profile.load_height_m, profile.addendum_m) / math.cos(profile.flank_half_angle_rad):.6g} m)"
        )
    if not half_width_pitches > 2.0:
        raise ValueError(f"block_half_width_pitches = {half_width_pitches} is out of range; allowed (2, inf)")
    if not depth_pitches > 1.0:
        raise ValueError(f"block_depth_pitches = {depth_pitches} is out of range; allowed (1, inf)")
    if isinstance(across, bool) or not isinstance(across, (int, np.integer)) or across < 2:
        raise ValueError(f"elements_across_root = {across!r} is out of range; allowed integers >= 2")
    if not 1.0 < growth <= 3.0:
        raise ValueError(f"growth = {growth} is out of range; allowed (1, 3]")
    p = profile.pitch_m
    pts, tri = _tooth_mesh(profile, patch, half_width_pitches * p, depth_pitches * p, int(across), growth)
    mesh = skfem.MeshTri(pts, tri)
    for _ in range(int(refinements)):
        mesh = mesh.refined()
    return _Setup(mesh, profile, patch, half_width_pitches * p, depth_pitches * p)


def _clamped_dofs(setup: _Setup, basis) -> np.ndarray:
    tol = 1e-9 * setup.profile.pitch_m
    return basis.get_dofs(
        lambda x: (np.abs(np.abs(x[0]) - setup.half_width_m) < tol) | (np.abs(x[1] + setup.depth_m) < tol)
    ).all()


def _flank_point(profile: ToothProfile, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) of the right flank at the arc length s from the contact point (s > 0 towards the crest)."""
    phi = profile.flank_half_angle_rad
    y = profile.load_height_m + np.asarray(s) * math.cos(phi)
    x = 0.5 * profile.root_thickness_m - y * math.tan(phi)
    return x, y


def _patch_loads(setup: _Setup, element, line_load_fn):
    """Load vector of the normal flank line load ``line_load_fn(s)`` [N/m per m of flank]."""
    import skfem

    prof = setup.profile
    phi = prof.flank_half_angle_rad
    a, tan_phi, c = prof.root_thickness_m, math.tan(phi), prof.load_height_m
    half = 0.5 * setup.patch_length_m * math.cos(phi)
    tol = 1e-9 * prof.pitch_m

    def on_patch(x: np.ndarray) -> np.ndarray:
        on_flank = np.abs(x[0] - (0.5 * a - x[1] * tan_phi)) < tol
        return on_flank & (x[1] > c - half - tol) & (x[1] < c + half + tol)

    facets = setup.mesh.facets_satisfying(on_patch, boundaries_only=True)
    fbasis = skfem.FacetBasis(setup.mesh, element, facets=facets, intorder=6)
    nx, ny = -math.cos(phi), -math.sin(phi)

    @skfem.LinearForm
    def load(v, w):
        q = line_load_fn((w.x[1] - c) / math.cos(phi))
        return q * (nx * v[0] + ny * v[1])

    return skfem.asm(load, fbasis)


def _point_load(setup: _Setup, basis, normal_force: float, components: int = 2) -> np.ndarray:
    prof = setup.profile
    phi = prof.flank_half_angle_rad
    x, y = _flank_point(prof, 0.0)
    point = np.array([[float(x) - 1e-9 * prof.root_thickness_m], [float(y)]])
    probe = basis.probes(point).tocsr()  # rows: displacement components at the point
    force = np.zeros(components)
    force[:2] = -normal_force * np.array([math.cos(phi), math.sin(phi)])
    return np.asarray(probe.T @ force).ravel()


def _line_values(values_basis, values: np.ndarray, x0: float, x1: float, y: float, count: int = 200):
    """(x, weights, values) at composite 3-point Gauss-Legendre points of ``y = const``
    between x0 and x1 (integrates the piecewise-quadratic P2 field accurately)."""
    g, wg = np.polynomial.legendre.leggauss(3)
    edges = np.linspace(x0, x1, count + 1)
    mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * (edges[1:] - edges[:-1])
    xs = (mid[:, None] + half[:, None] * g[None, :]).ravel()
    ws = (half[:, None] * wg[None, :]).ravel()
    probe = values_basis.probes(np.stack([xs, np.full_like(xs, y)]))
    return xs, ws, probe @ values


def _patch_quadrature(setup: _Setup, weight_fn) -> tuple[np.ndarray, np.ndarray]:
    """Arc lengths s and normalised load weights over the patch (the contact point for a line load)."""
    if setup.patch_length_m == 0.0:
        return np.array([0.0]), np.array([1.0])
    g, wg = np.polynomial.legendre.leggauss(_PATCH_GAUSS_POINTS)
    s = 0.5 * setup.patch_length_m * g
    w = wg * weight_fn(s)
    return s, w / w.sum()


def _measure(setup: _Setup, basis, u: np.ndarray, s: np.ndarray, weights: np.ndarray) -> dict[str, float]:
    """Reference-relative section mean (weighted by ``weights``, not normalised here), root
    mean, root slope and surface mean of u_x (and u_y)."""
    prof = setup.profile
    parts = basis.split(u)
    (ux, bx), (uy, by) = parts[0], parts[1]
    a, p = prof.root_thickness_m, prof.pitch_m
    inset = 1e-6 * a
    reference = float(np.mean(bx.probes(np.array([[-p, p], [0.0, 0.0]])) @ ux))
    xf, yf = _flank_point(prof, s)
    sections = []
    for x_edge, y in zip(np.atleast_1d(xf), np.atleast_1d(yf)):
        _, ws, vals = _line_values(bx, ux, -x_edge + inset, x_edge - inset, float(y))
        sections.append(ws @ vals / ws.sum())
    section = float(weights @ (np.array(sections) - reference))
    _, w0, v0 = _line_values(bx, ux, -0.5 * a + inset, 0.5 * a - inset, 0.0)
    root = float(w0 @ v0 / w0.sum())
    xs, wy, vy = _line_values(by, uy, -0.5 * a + inset, 0.5 * a - inset, 0.0)
    xm = wy @ xs / wy.sum()
    slope = float(wy @ ((xs - xm) * vy) / (wy @ (xs - xm) ** 2))
    surface_vals = bx.probes(np.stack([np.atleast_1d(xf) - inset, np.atleast_1d(yf)])) @ ux
    return {
        "section": section,
        "root": root - reference,
        "slope": slope,
        "mean_height": float(weights @ np.atleast_1d(yf)),
        "surface": float(weights @ (surface_vals - reference)),
    }


def _hertz_line_profile(patch_length_m: float):
    """Normalised line-load profile of a Hertz ellipse across the thread, ``1 - (2 s / l)^2``."""
    return lambda s: np.clip(1.0 - (2.0 * np.asarray(s) / patch_length_m) ** 2, 0.0, None)


# --------------------------------------------------------------------------- 2-D plane strain
def tooth_compliance_fe(
    profile: ToothProfile,
    material: Material,
    *,
    refinements: int = 1,
    load_patch_length_m: float | None = None,
    block_half_width_pitches: float = 20.0,
    block_depth_pitches: float = 20.0,
    elements_across_root: int = 6,
    growth: float = 1.4,
) -> ToothFEResult:
    """Axial compliance per unit width of one tooth by 2-D plane-strain FE (module docstring).

    Parameters
    ----------
    profile : ToothProfile
    material : Material
        E and nu of the tooth's body.
    refinements : int
        Uniform refinements of the coarse mesh (each halves the element size).
    load_patch_length_m : float, optional
        Length of the loaded flank patch, with the Hertz line-load profile
        ``1 - (2 s / l)^2``; 0 gives a concentrated line load at the contact line
        (the closed form's idealisation).  Default: ``profile.load_patch_length_m``.
    block_half_width_pitches, block_depth_pitches : float
        L / P and D / P of the clamped body block.
    elements_across_root : int
        Elements across the root thickness on the coarse mesh.
    growth : float
        Growth ratio of the graded elements away from the tooth.

    Returns
    -------
    ToothFEResult
    """
    import skfem
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    patch = profile.load_patch_length_m if load_patch_length_m is None else float(load_patch_length_m)
    setup = _setup(profile, patch, refinements, block_half_width_pitches, block_depth_pitches,
                   elements_across_root, growth)
    element = skfem.ElementVector(skfem.ElementTriP2())
    basis = skfem.Basis(setup.mesh, element, intorder=4)
    lam, mu = lame_parameters(material.youngs_modulus_pa, material.poisson_ratio)
    stiffness = skfem.asm(linear_elasticity(lam, mu), basis)
    phi = profile.flank_half_angle_rad
    normal_force = 1.0 / math.cos(phi)  # normal line load whose axial part is W = 1 N/m
    if patch > 0.0:
        shape = _hertz_line_profile(patch)
        amplitude = normal_force / (2.0 * patch / 3.0)  # int_{-l/2}^{l/2} shape ds = 2 l / 3
        rhs = _patch_loads(setup, element, lambda s: amplitude * shape(s))
    else:
        shape = _hertz_line_profile(1.0)
        rhs = _point_load(setup, basis, normal_force)
    u = skfem.solve(*skfem.condense(stiffness, rhs, D=_clamped_dofs(setup, basis)))
    s, weights = _patch_quadrature(setup, shape)
    m = _measure(setup, basis, u, s, weights)
    compliance = -m["section"]
    translation = -m["root"]
    rotation = m["slope"] * m["mean_height"]  # a positive slope turns the tooth towards -x
    return ToothFEResult(
        compliance_m2_per_n=compliance,
        root_translation_m2_per_n=translation,
        root_rotation_m2_per_n=rotation,
        tooth_m2_per_n=compliance - translation - rotation,
        surface_compliance_m2_per_n=-m["surface"] if patch > 0.0 else math.inf,
        load_patch_length_m=patch,
        refinements=int(refinements),
        element_count=int(setup.mesh.t.shape[1]),
        dof_count=int(basis.N),
    )


def mesh_convergence(
    profile: ToothProfile,
    material: Material,
    refinements: tuple[int, ...] = (0, 1, 2, 3),
    **options: object,
) -> MeshConvergence:
    """:func:`tooth_compliance_fe` on a sequence of uniformly refined meshes.

    Parameters
    ----------
    profile, material
    refinements : tuple of int
        Increasing refinement levels.
    **options
        Passed on to :func:`tooth_compliance_fe` (``load_patch_length_m``, ...).
    """
    levels = tuple(int(r) for r in refinements)
    if len(levels) < 2 or any(b <= a for a, b in itertools.pairwise(levels)):
        raise ValueError(f"refinements = {refinements!r} must be at least two increasing levels")
    return MeshConvergence(tuple(tooth_compliance_fe(profile, material, refinements=r, **options) for r in levels))


def clamp_sensitivity(
    profile: ToothProfile,
    material: Material,
    block_sizes_pitches: tuple[float, ...] = (10.0, 20.0, 40.0),
    **options: object,
) -> dict[float, ToothFEResult]:
    """:func:`tooth_compliance_fe` with the clamped block ``L = D`` of each size (in pitches)."""
    return {
        size: tooth_compliance_fe(profile, material, block_half_width_pitches=size, block_depth_pitches=size, **options)
        for size in block_sizes_pitches
    }


# --------------------------------------------------------------------------- Fourier (2.5-D)
def _block_mesh(half_patch_m: float, half_width_m: float, depth_m: float, size: float, growth: float):
    """Flat clamped block with the loaded strip ``|x| <= half_patch`` on its top face y = 0."""
    x_in = _divide(0.0, half_patch_m, size)
    x_out = _graded(half_patch_m, half_width_m, size, growth)[1:]
    x_right = np.concatenate([x_in, x_out])
    x = np.concatenate([-x_right[::-1], x_right[1:]])
    y = -_graded(0.0, depth_m, size, growth)[::-1]
    gx, gy = np.meshgrid(x, y, indexing="ij")
    index = np.arange(x.size * y.size).reshape(x.size, y.size)
    return np.stack([gx.ravel(), gy.ravel()]), _quads_to_triangles(index)


class _FourierProblem:
    """Assembled 2.5-D operator ``K(k) = K0 + k K1 + k^2 K2`` on one cross-section mesh."""

    def __init__(self, mesh, material: Material, clamped_fn) -> None:
        import skfem
        from skfem.models.elasticity import lame_parameters

        self.element = skfem.ElementVector(skfem.ElementTriP2(), dim=3)
        self.basis = skfem.Basis(mesh, self.element, intorder=4)
        lam, mu = lame_parameters(material.youngs_modulus_pa, material.poisson_ratio)

        def energy(e, f):
            tr_e, tr_f = e[0] + e[1] + e[2], f[0] + f[1] + f[2]
            return lam * tr_e * tr_f + 2.0 * mu * (e[0] * f[0] + e[1] * f[1] + e[2] * f[2]) + mu * (
                e[3] * f[3] + e[4] * f[4] + e[5] * f[5])

        def e0(u):  # strain from the in-plane gradient (engineering shears)
            g = u.grad
            zero = 0.0 * g[0][0]
            return (g[0][0], g[1][1], zero, g[0][1] + g[1][0], g[2][0], g[2][1])

        def e1(u):  # the strain proportional to k (u[i]: the i-th displacement component)
            zero = 0.0 * u[0]
            return (zero, zero, u[2], zero, -u[0], -u[1])

        bf = skfem.BilinearForm
        self.k0 = skfem.asm(bf(lambda u, v, w: energy(e0(u), e0(v))), self.basis).tocsr()
        self.k1 = skfem.asm(bf(lambda u, v, w: energy(e0(u), e1(v)) + energy(e1(u), e0(v))), self.basis).tocsr()
        self.k2 = skfem.asm(bf(lambda u, v, w: energy(e1(u), e1(v))), self.basis).tocsr()
        clamped = self.basis.get_dofs(clamped_fn).all()
        self.free = np.setdiff1d(np.arange(self.basis.N), clamped)

    def solve(self, k: float, rhs: np.ndarray) -> np.ndarray:
        import scipy.sparse.linalg

        matrix = (self.k0 + k * self.k1 + (k * k) * self.k2)[self.free][:, self.free]
        u = np.zeros(self.basis.N)
        u[self.free] = scipy.sparse.linalg.spsolve(matrix.tocsc(), rhs[self.free])
        return u


def _component_probes(basis, points: np.ndarray) -> list:
    """Per displacement component: a function ``u -> values at points`` (through the scalar
    component bases: scikit-fem cannot probe a 3-component vector element on a 2-D mesh)."""
    out = []
    for index, scalar in zip(basis.split_indices(), basis.split_bases()):
        matrix = scalar.probes(points).tocsr()
        out.append(lambda u, m=matrix, i=index: m @ u[i])
    return out


def _hertz_transform(a_s: float, a_z: float):
    """``p_k(s) = int p(s, z) cos(kz) dz`` of the Hertz pressure of unit force on the ellipse."""
    import scipy.special

    p0 = 3.0 / (2.0 * math.pi * a_s * a_z)

    def transformed(k: float):
        def line_load(s):
            zeta = a_z * np.sqrt(np.clip(1.0 - (np.asarray(s, dtype=float) / a_s) ** 2, 0.0, None))
            if k == 0.0:
                return (p0 / a_z) * 0.5 * math.pi * zeta**2
            return (p0 / a_z) * math.pi * zeta * scipy.special.j1(k * zeta) / k
        return line_load

    return transformed


def _wavenumber_integral(work, k_lo: float, k_hi: float, count: int):
    """``int_0^inf work(k) dk``: ``work(0) k_lo`` plus the trapezoid rule in ln k on a
    log-spaced grid (the tail beyond k_hi, where the transformed load has died out, is
    left out).  Returns (integral, k, work(k), work(0)); ``work`` may return an array."""
    w0 = np.asarray(work(0.0), dtype=float)
    ks = np.geomspace(k_lo, k_hi, count)
    values = np.array([np.asarray(work(float(k)), dtype=float) for k in ks])
    integral = w0 * k_lo + np.trapezoid(values * ks.reshape((-1,) + (1,) * w0.ndim), np.log(ks), axis=0)
    return integral, ks, values, w0


def halfspace_hertz_compliance_fe(
    material: Material,
    semi_axis_x_m: float,
    semi_axis_z_m: float,
    *,
    refinements: int = 0,
    wavenumber_count: int = 48,
    block_half_width_m: float | None = None,
    block_depth_m: float | None = None,
    elements_across_patch: int = 8,
    growth: float = 1.4,
) -> float:
    """Work-conjugate normal compliance ``int p u_n dA / F^2`` of a Hertz pressure on the
    flat clamped block, by the Fourier (2.5-D) FE [m/N].

    The half-space value is ``(3/5)(1 - nu^2) / (E a)`` for a circle of radius a
    (Hertz: ``u = pi p0 (2 a^2 - r^2) / (4 a E')`` under ``p = p0 sqrt(1 - r^2/a^2)``),
    the check of the Fourier machinery.  Default block: 140 times the larger semi-axis.
    """
    for name, value in (("semi_axis_x_m", semi_axis_x_m), ("semi_axis_z_m", semi_axis_z_m)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} = {value!r} is out of range; allowed (0, inf) m")
    scale = max(semi_axis_x_m, semi_axis_z_m)
    half_width = 140.0 * scale if block_half_width_m is None else float(block_half_width_m)
    depth = 140.0 * scale if block_depth_m is None else float(block_depth_m)
    return _halfspace_compliance(material, semi_axis_x_m, semi_axis_z_m, refinements, wavenumber_count,
                                 half_width, depth, 2.0 * semi_axis_x_m / elements_across_patch, growth)[0]


def _halfspace_compliance(material, a_s, a_z, refinements, count, half_width, depth, size, growth):
    import skfem

    pts, tri = _block_mesh(a_s, half_width, depth, size, growth)
    mesh = skfem.MeshTri(pts, tri)
    for _ in range(int(refinements)):
        mesh = mesh.refined()
    tol = 1e-9 * a_s
    problem = _FourierProblem(
        mesh, material, lambda x: (np.abs(np.abs(x[0]) - half_width) < tol) | (np.abs(x[1] + depth) < tol)
    )
    facets = mesh.facets_satisfying(lambda x: (np.abs(x[1]) < tol) & (np.abs(x[0]) < a_s + tol), boundaries_only=True)
    fbasis = skfem.FacetBasis(mesh, problem.element, facets=facets, intorder=6)
    transform = _hertz_transform(a_s, a_z)
    g, wg = np.polynomial.legendre.leggauss(_PATCH_GAUSS_POINTS)
    s_q, w_q = a_s * g, a_s * wg
    probe_y = _component_probes(problem.basis, np.stack([s_q, np.full_like(s_q, -1e-9 * a_s)]))[1]

    def work(k: float) -> float:
        load = transform(k)

        @skfem.LinearForm
        def form(v, w):
            return -load(w.x[0]) * v[1]

        u = problem.solve(k, skfem.asm(form, fbasis))
        return float((w_q * load(s_q)) @ (-probe_y(u)))

    integral, ks, values, _ = _wavenumber_integral(work, 0.01 / half_width, 40.0 / min(a_s, a_z), int(count))
    return float(integral) / math.pi, ks, values


def tooth_contact_fe(
    profile: ToothProfile,
    material: Material,
    *,
    semi_axis_along_flank_m: float | None = None,
    semi_axis_along_thread_m: float | None = None,
    refinements: int = 0,
    wavenumber_count: int = 48,
    block_half_width_pitches: float = 20.0,
    block_depth_pitches: float = 20.0,
    elements_across_root: int = 6,
    growth: float = 1.4,
) -> ContactFEResult:
    """One Hertz contact on a straight tooth by the Fourier (2.5-D) FE (module docstring).

    Parameters
    ----------
    profile, material
    semi_axis_along_flank_m, semi_axis_along_thread_m : float, optional
        Semi-axes ``a_s`` (along the flank profile) and ``a_z`` (along the thread)
        of the Hertz pressure; default half the profile's ``load_patch_length_m``
        and ``load_patch_width_m``.
    refinements : int
        Uniform refinements of the coarse cross-section meshes.
    wavenumber_count : int
        Points of the log-spaced wavenumber grid, ``0.01 / L`` to ``40 / min(a_s, a_z)``.
    block_half_width_pitches, block_depth_pitches, elements_across_root, growth
        As in :func:`tooth_compliance_fe`; the flat block of the half-space
        comparison has the same size, clamp and grading.

    Returns
    -------
    ContactFEResult
    """
    a_s = 0.5 * profile.load_patch_length_m if semi_axis_along_flank_m is None else float(semi_axis_along_flank_m)
    a_z = 0.5 * profile.load_patch_width_m if semi_axis_along_thread_m is None else float(semi_axis_along_thread_m)
    for name, value in (("semi_axis_along_flank_m", a_s), ("semi_axis_along_thread_m", a_z)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} = {value!r} is out of range; allowed (0, inf) m")
    if isinstance(wavenumber_count, bool) or not isinstance(wavenumber_count, (int, np.integer)) or wavenumber_count < 8:
        raise ValueError(f"wavenumber_count = {wavenumber_count!r} is out of range; allowed integers >= 8")
    setup = _setup(profile, 2.0 * a_s, refinements, block_half_width_pitches, block_depth_pitches,
                   elements_across_root, growth)
    tol = 1e-9 * profile.pitch_m
    problem = _FourierProblem(
        setup.mesh, material,
        lambda x: (np.abs(np.abs(x[0]) - setup.half_width_m) < tol) | (np.abs(x[1] + setup.depth_m) < tol),
    )
    transform = _hertz_transform(a_s, a_z)
    g, wg = np.polynomial.legendre.leggauss(_PATCH_GAUSS_POINTS)
    s_q, w_q = a_s * g, a_s * wg
    phi = profile.flank_half_angle_rad
    xf, yf = _flank_point(profile, s_q)
    inset = 1e-6 * profile.root_thickness_m
    probe_x, probe_y, _ = _component_probes(problem.basis, np.stack([xf - inset, yf]))
    n_x, n_y = math.cos(phi), math.sin(phi)

    def work(k: float) -> np.ndarray:
        load = transform(k)
        u = problem.solve(k, _patch_loads(setup, problem.element, load))
        weights = w_q * load(s_q)
        section = -_measure(setup, problem.basis, u, s_q, weights)["section"]
        normal = float(weights @ (-(n_x * probe_x(u) + n_y * probe_y(u))))
        return np.array([section, normal])

    k_lo = 0.01 / setup.half_width_m
    k_hi = 40.0 / min(a_s, a_z)
    integral, ks, values, w0 = _wavenumber_integral(work, k_lo, k_hi, int(wavenumber_count))
    half, _, half_values = _halfspace_compliance(
        material, a_s, a_z, refinements, wavenumber_count, setup.half_width_m, setup.depth_m,
        profile.root_thickness_m / elements_across_root, growth,
    )
    # unit normal force: its axial part is cos(phi) N (the section measure is axial)
    return ContactFEResult(
        tooth_normal_compliance_m_per_n=float(integral[1]) / math.pi,
        halfspace_normal_compliance_m_per_n=half,
        section_compliance_3d_m_per_n=float(integral[0]) / math.pi / math.cos(phi),
        section_compliance_2d_m2_per_n=float(w0[0]) / math.cos(phi),
        wavenumbers_per_m=ks,
        section_integrand=values[:, 0] / w0[0],
        excess_integrand=values[:, 1] - half_values,
        refinements=int(refinements),
        dof_count=int(problem.basis.N),
    )
