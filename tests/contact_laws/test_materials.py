"""Mindlin's stuck-contact stiffness ratio of two materials."""

from __future__ import annotations

import pytest

from contact_laws.materials import Material, mindlin_stiffness_ratio


def _ratio(nu: float) -> float:
    return mindlin_stiffness_ratio(Material(poisson_ratio=nu), Material(poisson_ratio=nu))


def test_mindlin_ratio():
    """2 (1 - nu) / (2 - nu) for equal materials: 0.8235 for steel's 0.3, 1 for nu = 0 (Johnson
    1985, sec. 7.2)."""
    assert _ratio(0.3) == pytest.approx(1.4 / 1.7, rel=1e-15)
    assert _ratio(0.0) == 1.0
    with pytest.raises(ValueError, match="poisson_ratio"):
        _ratio(0.5)


def test_mindlin_ratio_of_two_materials():
    """4 G*/E* from the two bodies' moduli: symmetric in the bodies, and independent of a common
    scale of E (Johnson 1985, eqs. 4.24 and 7.40)."""
    steel, bronze = Material(210e9, 0.3), Material(110e9, 0.34)
    assert mindlin_stiffness_ratio(steel, bronze) == pytest.approx(mindlin_stiffness_ratio(bronze, steel), rel=1e-15)
    scaled = mindlin_stiffness_ratio(Material(420e9, 0.3), Material(220e9, 0.34))
    assert scaled == pytest.approx(mindlin_stiffness_ratio(steel, bronze), rel=1e-14)
    g_star = 1.0 / ((2 - 0.3) / steel.shear_modulus_pa + (2 - 0.34) / bronze.shear_modulus_pa)
    e_star = 1.0 / ((1 - 0.3**2) / 210e9 + (1 - 0.34**2) / 110e9)
    assert mindlin_stiffness_ratio(steel, bronze) == pytest.approx(4 * g_star / e_star, rel=1e-14)
