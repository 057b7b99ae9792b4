"""Elastic materials and the Hertz equivalent modulus."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material (SI units).

    Attributes
    ----------
    youngs_modulus_pa : float
        Young's modulus E [Pa].
    poisson_ratio : float
        Poisson's ratio nu [-], in (-1, 0.5).
    density_kg_per_m3 : float
        Mass density rho [kg/m^3].
    """

    youngs_modulus_pa: float = 210.0e9
    poisson_ratio: float = 0.3
    density_kg_per_m3: float = 7850.0

    @property
    def shear_modulus_pa(self) -> float:
        """Shear modulus G = E / (2 (1 + nu)) [Pa]."""
        return self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))


def mindlin_stiffness_ratio(first: Material, second: Material) -> float:
    """``k_t / k_n = 4 G* / E*`` of two bodies in Hertz contact under constant normal load at
    the onset of tangential loading (Mindlin 1949, *J. Appl. Mech.* 16:259; Johnson 1985,
    eqs. 4.24 and 7.40: ``k_n = 2 a E*``, ``k_t = 8 a G*``), ``1/G* = (2 - nu1)/G1 + (2 - nu2)/G2``
    and E* of :func:`equivalent_modulus_pa`; ``2 (1 - nu) / (2 - nu)`` for equal materials
    (0.8235 for nu = 0.3)."""
    for body in (first, second):
        if not (-1.0 < body.poisson_ratio < 0.5):
            raise ValueError(f"poisson_ratio is {body.poisson_ratio!r}; allowed (-1, 0.5)")
    g_star = 1.0 / ((2.0 - first.poisson_ratio) / first.shear_modulus_pa
                    + (2.0 - second.poisson_ratio) / second.shear_modulus_pa)
    return 4.0 * g_star / equivalent_modulus_pa(first, second)


def equivalent_modulus_pa(first: Material, second: Material) -> float:
    """Hertz equivalent (contact) modulus E* of two bodies.

    Implements ``1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2`` (Johnson, *Contact
    Mechanics*, 1985, eq. 4.22; the study's E* formula).  Note that
    Hamrock's E' equals 2 E*.

    Parameters
    ----------
    first, second : Material
        The two contacting bodies.

    Returns
    -------
    float
        E* [Pa].
    """
    compliance = (1.0 - first.poisson_ratio**2) / first.youngs_modulus_pa + (
        1.0 - second.poisson_ratio**2
    ) / second.youngs_modulus_pa
    return 1.0 / compliance
