"""3D beam element of the screw with 5 DOF per node (torsion locked; the torsion
element of ``ModelOptions.torsion`` is separate, :func:`torsion_element_matrices`).

Node DOF order: ``ux, uy, uz, rx, ry`` (two lateral displacements, axial
displacement, two bending rotations).  Small rotations act on material points as
``theta x a``; hence the slopes are ``dux/dz = ry`` and ``duy/dz = -rx``.

Bending in each plane uses the two-node Timoshenko element with interdependent
interpolation (Friedman & Kosmatka 1993, *Computers & Structures* 47:473; equal to
Przemieniecki's element): with ``Phi = 12 EI / (kappa G A L^2)``, cubic deflection
and quadratic rotation shape functions that satisfy the homogeneous Timoshenko
equations, so the element stiffness is exact for end loads.  Its stiffness
``int EI psi'^T psi' + kappa G A (w' - psi)^T (w' - psi) dz`` and consistent mass
``int rho A N_w^T N_w + rho I N_psi^T N_psi dz`` (translational and rotary inertia)
are integrated exactly by Gauss quadrature.  The Euler-Bernoulli option is
``Phi = 0`` without rotary inertia (the classical Hermite element).  The axial part
is the linear bar element with consistent mass.

``"exudyn-linear"`` reproduces the linearised element of Exudyn's
``ObjectBeamGeometricallyExact`` (exudyn 1.13.6; Simo & Vu-Quoc 1986,
*Comput. Methods Appl. Mech. Eng.* 58:79), identified from
``ComputeLinearizedSystem`` of one free element to machine precision (see
:mod:`mbs_models.exudyn`): deflection and rotation both interpolated
linearly, the stiffness integrated with one Gauss point (reduced integration of the shear
term, which avoids shear locking: ``EI/L`` bending plus ``kappa G A L g g^T``
with the mid-point shear strain ``g . (w1, psi1, w2, psi2) = (w2 - w1)/L -
(psi1 + psi2)/2``), and the consistent mass of the same linear shape
functions for the translational (``rho A``) and the rotary (``rho I``)
inertia.  It converges as O(h^2) (the IIE element is exact for end loads), so
it is stiffer than ``"timoshenko"`` on the same mesh.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from contact_laws import Material

BeamTheory = Literal["timoshenko", "euler-bernoulli", "exudyn-linear"]

DOF_PER_NODE = 5
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)


@dataclass(frozen=True)
class BeamSection:
    """Solid circular section of a beam (SI units)."""

    radius_m: float
    material: Material

    @property
    def area_m2(self) -> float:
        return math.pi * self.radius_m**2

    @property
    def second_moment_m4(self) -> float:
        return math.pi * self.radius_m**4 / 4.0

    @property
    def shear_coefficient(self) -> float:
        """Cowper (1966) shear coefficient of a solid circle, ``6(1+nu)/(7+6nu)``."""
        nu = self.material.poisson_ratio
        return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)

    @property
    def bending_stiffness_n_m2(self) -> float:
        return self.material.youngs_modulus_pa * self.second_moment_m4

    @property
    def axial_stiffness_n(self) -> float:
        return self.material.youngs_modulus_pa * self.area_m2

    @property
    def shear_stiffness_n(self) -> float:
        return self.shear_coefficient * self.material.shear_modulus_pa * self.area_m2

    @property
    def mass_per_length_kg_per_m(self) -> float:
        return self.material.density_kg_per_m3 * self.area_m2

    @property
    def rotary_inertia_kg_m(self) -> float:
        """rho I per unit length [kg m]."""
        return self.material.density_kg_per_m3 * self.second_moment_m4

    @property
    def polar_moment_m4(self) -> float:
        """``I_p = pi r^4 / 2`` (the torsion constant of a solid circle) [m^4]."""
        return math.pi * self.radius_m**4 / 2.0

    @property
    def torsional_stiffness_n_m2(self) -> float:
        """``G I_p`` [N m^2]."""
        return self.material.shear_modulus_pa * self.polar_moment_m4

    @property
    def polar_inertia_kg_m(self) -> float:
        """``rho I_p`` per unit length [kg m]."""
        return self.material.density_kg_per_m3 * self.polar_moment_m4


def plane_shape_functions(
    xi: float, length_m: float, phi: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Timoshenko IIE shape functions in one bending plane at ``xi = z / L``.

    Element DOF ``(w1, psi1, w2, psi2)``.  Returns ``(N_w, N_psi, dN_w/dz,
    dN_psi/dz)`` (Friedman & Kosmatka 1993, eqs. 13-14).
    """
    L, p, x = length_m, phi, xi
    c = 1.0 / (1.0 + p)
    n_w = c * np.array(
        [
            2 * x**3 - 3 * x**2 - p * x + 1 + p,
            L * (x**3 - (2 + p / 2) * x**2 + (1 + p / 2) * x),
            -2 * x**3 + 3 * x**2 + p * x,
            L * (x**3 - (1 - p / 2) * x**2 - (p / 2) * x),
        ]
    )
    dn_w = c * np.array(
        [
            6 * x**2 - 6 * x - p,
            L * (3 * x**2 - (4 + p) * x + (1 + p / 2)),
            -6 * x**2 + 6 * x + p,
            L * (3 * x**2 - (2 - p) * x - p / 2),
        ]
    ) / L
    n_psi = c * np.array(
        [
            6 * (x**2 - x) / L,
            3 * x**2 - (4 + p) * x + 1 + p,
            -6 * (x**2 - x) / L,
            3 * x**2 - (2 - p) * x,
        ]
    )
    dn_psi = c * np.array([6 * (2 * x - 1) / L, 6 * x - (4 + p), -6 * (2 * x - 1) / L, 6 * x - (2 - p)]) / L
    return n_w, n_psi, dn_w, dn_psi


def plane_element_matrices(
    length_m: float, section: BeamSection, theory: BeamTheory = "timoshenko"
) -> tuple[np.ndarray, np.ndarray]:
    """Bending stiffness and consistent mass (4 x 4) in one plane."""
    if theory == "exudyn-linear":
        return _exudyn_linear_plane_matrices(length_m, section)
    L = length_m
    ei = section.bending_stiffness_n_m2
    if theory == "timoshenko":
        ga = section.shear_stiffness_n
        phi = 12.0 * ei / (ga * L**2)
        rho_i = section.rotary_inertia_kg_m
    elif theory == "euler-bernoulli":
        ga, phi, rho_i = math.inf, 0.0, 0.0
    else:
        raise ValueError(f"beam theory must be one of {get_args(BeamTheory)}, got {theory!r}")
    rho_a = section.mass_per_length_kg_per_m
    k = np.zeros((4, 4))
    m = np.zeros((4, 4))
    for gx, gw in zip(_GAUSS_X, _GAUSS_W):
        xi = 0.5 * (gx + 1.0)
        w = 0.5 * gw * L
        n_w, n_psi, dn_w, dn_psi = plane_shape_functions(xi, L, phi)
        k += w * ei * np.outer(dn_psi, dn_psi)  # with Phi = 0, psi = w' (Hermite, EB)
        if math.isfinite(ga):
            gamma = dn_w - n_psi
            k += w * ga * np.outer(gamma, gamma)
        m += w * (rho_a * np.outer(n_w, n_w) + rho_i * np.outer(n_psi, n_psi))
    return k, m


def _exudyn_linear_plane_matrices(length_m: float, section: BeamSection) -> tuple[np.ndarray, np.ndarray]:
    """Linear-interpolation Timoshenko element with one-point integration (Exudyn's
    ``ObjectBeamGeometricallyExact`` linearised), DOF ``(w1, psi1, w2, psi2)``."""
    L = length_m
    ei, ga = section.bending_stiffness_n_m2, section.shear_stiffness_n
    curvature = np.array([0.0, -1.0, 0.0, 1.0]) / L  # psi' (constant)
    shear = np.array([-1.0 / L, -0.5, 1.0 / L, -0.5])  # w' - psi at the mid-point
    k = ei * L * np.outer(curvature, curvature) + ga * L * np.outer(shear, shear)
    consistent = L / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    m = np.zeros((4, 4))
    m[np.ix_([0, 2], [0, 2])] = section.mass_per_length_kg_per_m * consistent
    m[np.ix_([1, 3], [1, 3])] = section.rotary_inertia_kg_m * consistent
    return k, m


# element DOF indices (two nodes x 5) of each bending plane and their signs
_XZ = (np.array([0, 4, 5, 9]), np.array([1.0, 1.0, 1.0, 1.0]))  # (ux, ry): psi = ry
_YZ = (np.array([1, 3, 6, 8]), np.array([1.0, -1.0, 1.0, -1.0]))  # (uy, rx): psi = -rx
_AX = np.array([2, 7])


def beam_element_matrices(
    length_m: float, section: BeamSection, theory: BeamTheory = "timoshenko"
) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass (10 x 10) of one screw element.

    DOF: ``[ux1, uy1, uz1, rx1, ry1, ux2, uy2, uz2, rx2, ry2]``.  Results are
    cached per (length, section, theory); the returned arrays are read-only.
    """
    return _element_matrices(float(length_m), section, theory)


@functools.lru_cache(maxsize=256)
def _element_matrices(length_m: float, section: BeamSection, theory: BeamTheory) -> tuple[np.ndarray, np.ndarray]:
    kb, mb = plane_element_matrices(length_m, section, theory)
    k = np.zeros((10, 10))
    m = np.zeros((10, 10))
    for idx, sign in (_XZ, _YZ):
        s = np.outer(sign, sign)
        k[np.ix_(idx, idx)] += kb * s
        m[np.ix_(idx, idx)] += mb * s
    ea = section.axial_stiffness_n
    rho_a = section.mass_per_length_kg_per_m
    k[np.ix_(_AX, _AX)] += ea / length_m * np.array([[1.0, -1.0], [-1.0, 1.0]])
    m[np.ix_(_AX, _AX)] += rho_a * length_m / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    k.flags.writeable = False
    m.flags.writeable = False
    return k, m


def torsion_element_matrices(length_m: float, section: BeamSection) -> tuple[np.ndarray, np.ndarray]:
    """Torsion of one element (``ModelOptions.torsion``): stiffness ``G I_p / L [1 -1; -1 1]``
    and consistent mass ``rho I_p L / 6 [2 1; 1 2]`` (2 x 2) on the nodal rotations
    about the axis; linear interpolation, the exact static solution of uniform torsion
    (a solid circle does not warp)."""
    stiffness = section.torsional_stiffness_n_m2 / length_m * np.array([[1.0, -1.0], [-1.0, 1.0]])
    mass = section.polar_inertia_kg_m * length_m / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    return stiffness, mass


def interpolation_matrix(
    xi: float, length_m: float, section: BeamSection, theory: BeamTheory = "timoshenko"
) -> np.ndarray:
    """5 x 10 matrix giving ``[ux, uy, uz, rx, ry]`` at ``xi`` from the element DOF.

    Uses the element's own shape functions (IIE for Timoshenko, Hermite for
    Euler-Bernoulli, linear for ``"exudyn-linear"``) and linear interpolation of
    the axial displacement.  For ``"exudyn-linear"`` this is the map Exudyn uses
    to apply a force at a point inside an element (its position is interpolated
    on SE(3) instead; the two agree at the nodes, see :mod:`mbs_models.exudyn`).
    """
    if theory == "exudyn-linear":
        out = np.zeros((5, 10))
        for dof in range(DOF_PER_NODE):
            out[dof, dof] = 1.0 - xi
            out[dof, DOF_PER_NODE + dof] = xi
        return out
    if theory == "timoshenko":
        phi = 12.0 * section.bending_stiffness_n_m2 / (section.shear_stiffness_n * length_m**2)
    else:
        phi = 0.0
    n_w, n_psi, *_ = plane_shape_functions(xi, length_m, phi)
    out = np.zeros((5, 10))
    idx, sign = _XZ
    out[0, idx] = n_w * sign
    out[4, idx] = n_psi * sign
    idx, sign = _YZ
    out[1, idx] = n_w * sign
    out[3, idx] = -n_psi * sign  # rx = -psi_yz
    out[2, _AX] = [1.0 - xi, xi]
    return out
