"""The stiffness chain's arithmetic against hand-computed numbers."""

from __future__ import annotations

import math

import pytest

from contact_laws.chain import ChainLink, StiffnessChain, parallel_axial_stiffness_n_per_m, series_stiffness_n_per_m


def test_series_by_hand():
    assert series_stiffness_n_per_m(2.0, 2.0) == pytest.approx(1.0, rel=1e-15)
    assert series_stiffness_n_per_m(1.0, 2.0, 3.0) == pytest.approx(6.0 / 11.0, rel=1e-15)
    assert series_stiffness_n_per_m(5.0, math.inf) == 5.0  # a rigid link adds no compliance
    assert series_stiffness_n_per_m(math.inf, math.inf) == math.inf
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="allowed"):
            series_stiffness_n_per_m(1.0, bad)


def test_parallel_axial_is_k_sin2_beta_per_contact():
    # 45 deg: half of each normal stiffness acts axially
    assert parallel_axial_stiffness_n_per_m([2.0, 4.0], math.radians(45.0)) == pytest.approx(3.0, rel=1e-14)
    assert parallel_axial_stiffness_n_per_m(1.0, math.radians(30.0), count=8) == pytest.approx(2.0, rel=1e-14)
    with pytest.raises(ValueError):
        parallel_axial_stiffness_n_per_m([1.0, 0.0], 0.5)


def test_chain_totals_by_hand():
    links = (
        ChainLink("hertz_threads", 4.0, True, False, ""),
        ChainLink("teeth", 4.0, False, False, ""),
        ChainLink("screw_support", 3.0, False, True, ""),
        ChainLink("nut_support", 6.0, False, True, ""),
    )
    chain = StiffnessChain(100.0, links, zone_n_per_m=3.0, zone_source="hand")
    assert chain.catalogue_zone_n_per_m == pytest.approx(2.0)  # 4 and 4 in series
    assert chain.series_n_per_m == pytest.approx(2.0)  # 3 and 6 in series
    assert chain.total_n_per_m == pytest.approx(1.0 / (1.0 / 3.0 + 1.0 / 2.0))  # the solved zone, not the catalogue
    d = chain.to_dict()
    assert d["total"] == pytest.approx(chain.total_n_per_m * 1e-6)
    assert [link["name"] for link in d["links"]] == ["hertz_threads", "teeth", "screw_support", "nut_support"]
    assert chain.link("teeth").stiffness_n_per_m == 4.0
    with pytest.raises(KeyError):
        chain.link("housing")
