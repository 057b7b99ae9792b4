"""The stiffness chain of a design against hand formulas and the solved models."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from contact_laws.chain import series_stiffness_n_per_m
from mbs_models.load_share import roller_root_axial_stiffness_n, three_body_from_design
from mbs_models.parameters import PRSADesign
from mbs_models.stiffness_chain import stiffness_chain


@pytest.fixture(scope="module")
def design():
    return PRSADesign()


def test_body_and_support_links_by_hand(design):
    chain = stiffness_chain(design, 5000.0)
    length = design.threads_per_roller * design.thread_pitch_m
    e = 210e9
    assert chain.link("screw_body").stiffness_n_per_m == pytest.approx(e * math.pi * 10.5e-3**2 / length, rel=1e-12)
    assert chain.link("nut_body").stiffness_n_per_m == pytest.approx(e * math.pi * (27e-3**2 - 17.5e-3**2) / length, rel=1e-12)
    assert chain.link("roller_bodies").stiffness_n_per_m == pytest.approx(11 * e * math.pi * 3.4e-3**2 / length, rel=1e-12)
    # from z = 0 to the first engaged thread, (m - 1) P / 2 = 14.8 mm before the nut centre
    assert chain.link("screw_shaft").stiffness_n_per_m == pytest.approx(e * math.pi * 10.5e-3**2 / (0.128 - 0.0148), rel=1e-12)
    assert chain.link("screw_support").stiffness_n_per_m == design.screw_bearing_axial_stiffness_n_per_m
    assert chain.link("nut_support").stiffness_n_per_m == design.nut_housing_axial_stiffness_n_per_m
    assert chain.link("teeth").stiffness_n_per_m == math.inf  # tooth_compliance = "off"
    assert [link.name for link in chain.links if link.load_dependent] == ["hertz_threads"]


def test_zone_and_total(design):
    chain = stiffness_chain(design, 5000.0)
    solved = three_body_from_design(design, 5000.0)
    assert chain.zone_n_per_m == solved.axial_stiffness_n_per_m
    # from the end thread (the solved zone's held node) to the face: (65 - 74 x 0.4) / 2 = 17.7 mm
    nut_to_face = 210e9 * math.pi * (27e-3**2 - 17.5e-3**2) / (0.5 * (65e-3 - 29.6e-3))
    assert chain.link("nut_to_face").stiffness_n_per_m == pytest.approx(nut_to_face, rel=1e-12)
    series = series_stiffness_n_per_m(chain.link("screw_shaft").stiffness_n_per_m, nut_to_face,
                                      design.screw_bearing_axial_stiffness_n_per_m,
                                      design.nut_housing_axial_stiffness_n_per_m)
    assert chain.total_n_per_m == pytest.approx(1.0 / (1.0 / solved.axial_stiffness_n_per_m + 1.0 / series), rel=1e-12)
    # the solved zone is softer than its Hertz contacts alone and stiffer than the
    # catalogue's series sum of its links (which puts every body over the full length)
    assert chain.catalogue_zone_n_per_m < chain.zone_n_per_m < chain.link("hertz_threads").stiffness_n_per_m


def test_hertz_link_uniform_limit_is_the_assembly_sum(design):
    """With (nearly) rigid bodies the share is uniform and the Hertz link is the parallel sum
    of the series thread springs, n m sin^2(b) k_t(Q) (the assembly's axial stiffness)."""
    chain = stiffness_chain(design, 5000.0)
    q = design.thread_normal_load_n(5000.0)
    k_t = float(design.thread_meshing().series_tangent_stiffness_n_per_m(q))
    uniform_sum = 11 * 75 * k_t * math.sin(design.contact_angle_rad) ** 2
    # elastic bodies load the threads unevenly; the tangent ~ Q^(1/3) is concave, so the
    # sum at the uneven share lies below the uniform one, by less than 2 %
    assert 0.98 * uniform_sum < chain.link("hertz_threads").stiffness_n_per_m < uniform_sum


def test_hertz_link_grows_as_the_cube_root_of_the_load(design):
    low = stiffness_chain(design, 2000.0).link("hertz_threads").stiffness_n_per_m
    high = stiffness_chain(design, 16000.0).link("hertz_threads").stiffness_n_per_m
    assert high / low == pytest.approx(2.0, rel=0.01)  # 8^(1/3), the share's shape nearly the same


def test_opposed_flanks_double_the_thread_link(design):
    single = stiffness_chain(design, 5000.0)
    opposed = stiffness_chain(design, 5000.0, arrangement="opposed-flanks")
    q = design.thread_normal_load_n(5000.0)
    k_t = float(design.thread_meshing().series_tangent_stiffness_n_per_m(q))
    # opposed flanks at no external load: every flank at Q, both flanks in parallel
    assert opposed.link("hertz_threads").stiffness_n_per_m == pytest.approx(2 * 11 * 75 * k_t * 0.5, rel=1e-9)
    assert opposed.zone_n_per_m > single.zone_n_per_m


def test_roller_root_section(design):
    assert roller_root_axial_stiffness_n(design) == pytest.approx(210e9 * math.pi * 3.4e-3**2, rel=1e-12)
    with pytest.raises(ValueError, match="roller_radius_m"):
        roller_root_axial_stiffness_n(replace(design, contact_angle_rad=math.radians(89.0)))
