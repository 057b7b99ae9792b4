"""The physics options of the linear model: thread phasing, elastic load share, where the
compliance lives, the preload arrangement, the nut as a body, the rig mass, the
study-literal springs -- each against an independent reference."""

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from contact_laws import ContactLawSet, assembly_stiffness
from mbs_models import PRSADesign
from mbs_models.contacts import build_contacts, contact_law_set
from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.contact_loss import contact_loss_force_n, rigid_screw_support_matrix
from mbs_models.options import ModelOptions
from mbs_models.presets import get_preset

REFERENCE = json.loads((Path(__file__).parent / "data" / "frequencies_9c7312e.json").read_text())


@pytest.fixture(scope="module")
def design():
    return PRSADesign()


def _cases():
    calibrated = get_preset("study-calibrated")
    return {
        "study": get_preset("study").options,
        "study-calibrated": calibrated.options,
        "study-calibrated-support": get_preset("study-calibrated-support").options,
        "study-calibrated/roller": calibrated.options_for("roller"),
        "study-calibrated/roller/rigid-nut": calibrated.options_for("roller", nut="rigid"),
        "study-calibrated/roller/lumped:15": calibrated.options_for("roller").at_contact_fidelity(15),
    }


@pytest.mark.parametrize("name", list(_cases()))
def test_defaults_reproduce_the_frequencies_before_the_options(design, name):
    """Every new option at its default (phasing off, uniform share, single flank,
    compliance in the Hertz law, the nut as before) gives the frequencies of
    commit 9c7312e, which had none of them (data/generate_frequencies_9c7312e.py)."""
    options = _cases()[name]
    assert options.phasing == "off" and options.compliance == "in-hertz"
    assert options.preload_arrangement == "single-flank" and design.load_share == "uniform"
    got = solve_modes(build_linear_model(design, options), REFERENCE["modes"]).frequencies_hz
    # the stored frequencies came from another machine: the generalised eigen-solve's
    # round-off differs between machines (OpenBLAS picks its kernels per CPU at run
    # time): on 2026-12-20's machine up to 5.4e-9, and 1.3e-7 for the rigid nut (its
    # penalty stiffness makes K worse conditioned), the same with scipy 1.16.3 and
    # 1.17.1 and with 1 or 2 BLAS threads; any change of the model that an option could
    # bring moves the frequencies by far more than 1e-6
    assert got == pytest.approx(np.array(REFERENCE["frequencies_hz"][name]), rel=1e-6)


# -- thread phasing ----------------------------------------------------------------------
@pytest.mark.parametrize("form", ["study", "roller"])
def test_phased_model_uses_the_phased_layout(design, form):
    """The linear model's contacts come from the one geometry source: its rigid-screw
    support matrix equals the contact_laws assembly of the phased layout."""
    model = build_linear_model(design, ModelOptions(form=form, phasing="helical"))
    reference = assembly_stiffness(design.thread_meshing(), design.contact_layout("helical"), design.axial_preload_n).matrix
    assert rigid_screw_support_matrix(model) == pytest.approx(reference[:5, :5], rel=1e-9, abs=1e-9 * reference.max())


def test_phasing_splits_the_pairs_slightly_and_gives_the_first_mode_axial_motion(design):
    options = get_preset("study-calibrated").options
    off = solve_modes(build_linear_model(design, options), 8)
    on = solve_modes(build_linear_model(design, replace(options, phasing="helical")), 8)
    # without phasing: exact pairs and no axial motion in the swing
    assert off.frequencies_hz[1] == pytest.approx(off.frequencies_hz[0], rel=1e-9)
    assert off.energy["axial"][0] < 1e-15
    # with phasing the tilt stiffness is anisotropic (test_layout): the pairs split,
    # by less than 1e-3 of the frequency, and the swing moves the screw axially
    split = on.frequencies_hz[1] / on.frequencies_hz[0] - 1.0
    assert 1e-5 < split < 1e-3
    assert on.energy["axial"][0] > 1e-8
    assert on.labels[:2] == ["swing", "swing"] and on.labels[4] == "axial"
    # the axial mode itself moves by less than 1e-5 (translation is unchanged)
    assert on.frequencies_hz[4] == pytest.approx(off.frequencies_hz[4], rel=1e-5)


# -- elastic load share -----------------------------------------------------------------
@pytest.mark.parametrize("lumped", [None, 5])
@pytest.mark.parametrize("form", ["study", "roller"])
def test_elastic_share_feeds_per_contact_preloads(design, lumped, form):
    elastic = replace(design, load_share="elastic")
    options = ModelOptions(form=form, lumped_contacts=lumped)
    contacts = build_contacts(elastic, options)
    axial = np.sum(contacts.preload_n) * math.sin(design.contact_angle_rad)
    assert abs(axial / design.axial_preload_n - 1.0) < 1e-9
    loads = elastic.thread_load_distribution().thread_normal_loads_n
    if lumped is None:
        assert contacts.preload_n[:75] == pytest.approx(loads, rel=1e-12)
        # the linear model's support equals the assembly stiffness with that share
        share = np.tile(loads, 11)
        reference = assembly_stiffness(design.thread_meshing(), design.contact_layout(), design.axial_preload_n, share).matrix
        got = rigid_screw_support_matrix(build_linear_model(elastic, options))
        assert got == pytest.approx(reference[:5, :5], rel=1e-9, abs=1e-9 * reference.max())
    # Hertz: k_t proportional to Q^(1/3), so a non-uniform share is softer in sum (Jensen)
    uniform = build_contacts(design, options)
    assert np.sum(contacts.series_tangent_n_per_m) < np.sum(uniform.series_tangent_n_per_m)


def test_elastic_share_with_opposed_flanks_is_refused(design):
    with pytest.raises(ValueError, match="load_share = 'elastic' needs preload_arrangement = 'single-flank'"):
        build_contacts(replace(design, load_share="elastic"), ModelOptions(preload_arrangement="opposed-flanks"))


# -- compliance location ------------------------------------------------------------------
@pytest.mark.parametrize("form", ["study", "roller"])
def test_series_compliance_has_the_same_linear_model(design, form):
    base = get_preset("study-calibrated").options_for(form)
    inside = build_linear_model(design, base)
    series = build_linear_model(design, replace(base, compliance="series"))
    assert np.max(np.abs(series.stiffness - inside.stiffness)) <= 1e-12 * np.max(np.abs(inside.stiffness))
    # but the Hertz part is the physical one: the law's coefficient is kappa^-1.5 times larger
    kappa = base.stiffness_scale
    law_in, law_series = contact_law_set(inside.contacts, base), contact_law_set(series.contacts, replace(base, compliance="series"))
    ratio = law_series.stiffness_coefficient_n_per_m1p5 / law_in.stiffness_coefficient_n_per_m1p5
    assert ratio == pytest.approx(np.full(ratio.size, kappa**-1.5), rel=1e-12)
    # and both laws have the same force and tangent at the preload
    for law, contacts in ((law_in, inside.contacts), (law_series, series.contacts)):
        approach = contacts.series_preload_deflection_m if form == "study" else np.concatenate(
            [contacts.screw_preload_deflection_m, contacts.nut_preload_deflection_m]
        )
        force, tangent = law.elastic(approach)
        assert force == pytest.approx(law.preload_n, rel=1e-9)
    assert law_series.elastic(approach)[1] == pytest.approx(law_in.elastic(np.concatenate(
        [inside.contacts.series_preload_deflection_m] if form == "study" else
        [inside.contacts.screw_preload_deflection_m, inside.contacts.nut_preload_deflection_m]))[1], rel=1e-9)


def test_series_compliance_opens_earlier(design):
    """Opening approach: in the law 1.5 F0 / (kappa k_H); Hertz + linear in series
    1.5 F0 / k_H + F0 (1 - kappa) / (kappa k_H): the ratio is (1 + kappa / 2) / 1.5, and the
    linear contact-loss force estimate scales with it."""
    base = get_preset("study-calibrated").options
    kappa = base.stiffness_scale
    inside = build_linear_model(design, base)
    series = build_linear_model(design, replace(base, compliance="series"))
    ratio = series.contacts.series_preload_deflection_m / inside.contacts.series_preload_deflection_m
    assert ratio == pytest.approx(np.full(ratio.size, (1 + kappa / 2) / 1.5), rel=1e-12)
    b = np.array([0.0, 0.0, 1.0]) @ inside.point_map(design.nut_centre_m + 0.015)
    for f in (182.0, 781.0):
        loss_in = contact_loss_force_n(inside, f, b)
        loss_series = contact_loss_force_n(series, f, b)
        assert loss_series / loss_in == pytest.approx((1 + kappa / 2) / 1.5, rel=1e-9)


def test_series_compliance_needs_a_softening_scale():
    with pytest.raises(ValueError, match=r"compliance = 'series' needs stiffness_scale < 1.*allowed \(0, 1\)"):
        ModelOptions(compliance="series", stiffness_scale=1.0)
    with pytest.raises(ValueError, match="compliance = 'outside' is unknown; allowed in-hertz, series"):
        ModelOptions(compliance="outside")  # type: ignore[arg-type]


# -- preload arrangement ------------------------------------------------------------------
def test_opposed_pair_force_expansion():
    """Two unilateral Hertz contacts preloaded against each other, displaced by x:
    F(x) = k [(d0 + x)^1.5 - <d0 - x>_+^1.5].  With s = x / d0 and F0 = k d0^1.5:
    F = F0 (3 s - s^3 / 8 - 3 s^5 / 128 ...) while both touch: twice the single
    contact's tangent 1.5 F0 / d0, NO quadratic term, and a negative (softening)
    cubic term.  The tangent 1.5 F0 / d0 [(1 + s)^0.5 + (1 - s)^0.5] falls from 3 F0 / d0 to
    its minimum 1.5 sqrt(2) F0 / d0 where a flank opens (|s| = 1); beyond it F = F0 (1 + s)^1.5
    and the tangent 1.5 sqrt(1 + s) F0 / d0 grows without bound (stiffening; it regains
    the small-amplitude value at s = 3).  The single flank instead:
    F - F0 = F0 (1.5 s + 0.375 s^2 - 0.0625 s^3 ...) until it separates at s = -1."""
    k, f0 = 3.0e9, 10.0
    d0 = (f0 / k) ** (2 / 3)
    pair = ContactLawSet(np.full(2, k), np.zeros(2), np.full(2, f0))

    def force(s):
        f, _ = pair.elastic(np.array([d0 * (1 + s), d0 * (1 - s)]))
        return f[0] - f[1]

    s = 1e-2
    assert force(s) == pytest.approx(f0 * (3 * s - s**3 / 8 - 3 * s**5 / 128), rel=1e-10)
    assert (force(s) - 3 * f0 * s) / (f0 * s**3) == pytest.approx(-1 / 8, rel=1e-3)
    assert force(-s) == pytest.approx(-force(s), rel=1e-14)  # odd: no quadratic term
    tangent = (force(1e-6) - force(-1e-6)) / (2e-6 * d0)
    assert tangent == pytest.approx(2 * 1.5 * f0 / d0, rel=1e-9)
    assert force(2.0) == pytest.approx(f0 * 3.0**1.5, rel=1e-12)  # one flank open
    slopes = np.array([(force(a + 1e-7) - force(a - 1e-7)) / 2e-7 for a in (0.0, 0.5, 0.9, 1.5, 3.0, 8.0)]) / f0
    assert slopes == pytest.approx(1.5 * np.array([2.0, 1.5**0.5 + 0.5**0.5, 1.9**0.5 + 0.1**0.5, 2.5**0.5, 2.0, 3.0]), rel=1e-6)
    assert slopes[0] > slopes[1] > slopes[2] > 1.5 * math.sqrt(2)  # softening while both touch
    assert slopes[3] < slopes[4] < slopes[5]  # stiffening after one flank opened


@pytest.mark.parametrize("form", ["study", "roller"])
def test_opposed_flanks_in_the_linear_model(design, form):
    calibrated = get_preset("study-calibrated").options_for(form)
    options = replace(calibrated, preload_arrangement="opposed-flanks")
    model = build_linear_model(design, options)
    assert model.contacts.count == 2 * 825
    layout = design.contact_layout(arrangement="opposed-flanks")
    reference = options.stiffness_scale * assembly_stiffness(design.thread_meshing(), layout, design.axial_preload_n).matrix
    assert rigid_screw_support_matrix(model) == pytest.approx(reference[:5, :5], rel=1e-9, abs=1e-9 * reference.max())
    single = solve_modes(build_linear_model(design, calibrated), 12)
    opposed = solve_modes(model, 12)
    axial = opposed.first_of("axial")
    # calibrated (soft threads, 6.7 kg on the screw): the axial mode is the screw's rigid
    # translation on the threads, so doubling every thread spring raises it by sqrt(2)
    assert opposed.frequencies_hz[axial] / single.frequencies_hz[single.first_of("axial")] == pytest.approx(
        math.sqrt(2), rel=0.01
    )


# -- the nut as a body ---------------------------------------------------------------------
def test_study_form_nut_on_a_stiff_mount_is_the_grounded_nut_without_its_lumped_mass(design):
    rollers_kg = design.roller_count * design.roller_mass_kg
    stiff = ModelOptions(form="study", nut="rigid", nut_mount_stiffness_n_per_m=1e15, nut_mount_rotational_stiffness_n_m_per_rad=1e12)
    grounded = ModelOptions(form="study", added_mass_kg=rollers_kg)
    body = solve_modes(build_linear_model(design, stiff), 10).frequencies_hz
    ground = solve_modes(build_linear_model(design, grounded), 10).frequencies_hz
    assert body[:8] == pytest.approx(ground[:8], rel=1e-5)


@pytest.mark.parametrize("loading", ["same-side", "opposite-side"])
def test_elastic_nut_is_a_bar_on_its_housing(design, loading):
    """Static check of the nut block: an axial force F at a point of the nut's axis
    displaces the far face by F / k_housing + F |z_F - z_face| / EA (the bar held at
    its supported face; linear elements are nodally exact)."""
    d = replace(design, loading=loading)
    k_housing = 3.0e8
    options = ModelOptions(form="study", nut="elastic", nut_housing_axial_stiffness_n_per_m=k_housing, thread_stiffness_n_per_m=1e-30)
    model = build_linear_model(d, options)
    block = np.arange(model.layout.nut_block.start, model.layout.nut_block.stop)
    from mbs_models.linear import nut_body

    body = nut_body(d, options)
    k = model.stiffness[np.ix_(block, block)]
    z_load = d.nut_centre_m + 0.004
    force = 1000.0 * body.point_rows(np.array([0.0, 0.0, z_load]))[2]
    u = np.linalg.solve(k, force)
    half = 0.5 * d.nut_length_m
    z_face, z_far = (d.nut_centre_m - half, d.nut_centre_m + half)[:: 1 if loading == "same-side" else -1]
    far = body.point_rows(np.array([0.0, 0.0, z_far]))[2] @ u
    expected = 1000.0 / k_housing + 1000.0 * abs(z_load - z_face) / d.nut_axial_stiffness_n
    assert far == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("form", ["study", "roller"])
def test_elastic_nut_softens_the_axial_path(design, form):
    rigid = solve_modes(build_linear_model(design, ModelOptions(form=form, nut="rigid")), 12)
    elastic = solve_modes(build_linear_model(design, ModelOptions(form=form, nut="elastic")), 12)
    assert elastic.frequencies_hz[elastic.first_of("axial")] < rigid.frequencies_hz[rigid.first_of("axial")]


def test_nut_kind_is_checked():
    with pytest.raises(ValueError, match="nut = 'floating' is unknown; allowed ground, rigid, elastic"):
        ModelOptions(nut="floating")  # type: ignore[arg-type]


# -- rig mass and the study-literal springs -------------------------------------------------
def test_axial_rig_mass_leaves_the_lateral_modes(design):
    options = get_preset("study").options
    bare = solve_modes(build_linear_model(design, options), 12)
    rig = solve_modes(build_linear_model(design, replace(options, rig_mass_kg=5.0)), 12)
    lateral = [f for f, label in zip(rig.frequencies_hz, rig.labels) if label != "axial"]
    assert lateral[:8] == pytest.approx(bare.frequencies_hz[:8], rel=1e-7)  # the lowest 8 are lateral pairs
    assert rig.frequencies_hz[rig.first_of("axial")] < 0.5 * bare.frequencies_hz[bare.first_of("axial")]
    rigid = solve_modes(build_linear_model(design, replace(options, rig_mass_kg=5.0, rig_coupling="rigid", rig_radius_of_gyration_m=0.02)), 12)
    assert rigid.frequencies_hz[0] < 0.5 * bare.frequencies_hz[0]  # a rigid end mass loads the swing


def test_study_literal_springs_closed_forms(design):
    """One spring per engaged node, K_H = Q / (delta_S + delta_N) with the study's
    delta = the exact Hertz approach times cos(beta) (docs/contact.md), in x, y and z
    on the axis: the rigid-screw support is m K_H axially and laterally, m K_H for
    the rigid translation and K_H sum (z - z_c)^2 in tilt, with no coupling."""
    options = ModelOptions(form="study", spring_model="study-literal", stiffness_scale=0.5)
    model = build_linear_model(design, options)
    meshing = design.thread_meshing()
    q = design.thread_normal_preload_n
    k = 0.5 * q / (float(meshing.series_deflection_m(q)) * math.cos(design.contact_angle_rad))
    support = rigid_screw_support_matrix(model)
    m = design.threads_per_roller
    z = model.mesh.thread_z_m - design.nut_centre_m
    assert np.diag(support)[:3] == pytest.approx(np.full(3, m * k), rel=1e-9)
    assert support[3, 3] == pytest.approx(k * np.sum(z**2), rel=1e-9)
    assert abs(support[1, 3]) < 1e-9 * support[1, 1]
    with pytest.raises(ValueError, match="study-form model"):
        ModelOptions(form="roller", spring_model="study-literal")
