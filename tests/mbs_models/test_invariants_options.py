"""Every modelling option and preset scalar against a number computed without the model.

For each field of :class:`mbs_models.options.ModelOptions` (and :class:`DampingSpec`,
:class:`EndSupport`) a quantity the option must produce, from a closed form, a limit
case or a scaling law, and checked so that the test FAILS when the option is ignored
or applied twice:

* ``stiffness_scale``: the rigid-screw support matrix is kappa times the contact_laws
  assembly matrix (both forms, lumped, opposed flanks); the nonlinear law's Hertz
  coefficient is kappa^1.5 times the physical one and its preload approach 1/kappa
  times; spring-dominated frequencies scale as sqrt(kappa);
* ``compliance = "series"``: the same tangents, the physical Hertz coefficient, and the
  linear spring ``k_L = kappa k_H / (1 - kappa)``; the opening approach 1.5 F0 / k_H + F0 / k_L;
* ``thread_stiffness_n_per_m`` (with a scale, and in the study-literal springs);
* ``lumped_contacts``: totals kept (stiffness, preload, threads per group);
* ``preload_arrangement``: opposed flanks double the support matrix;
* ``phasing``: the support matrix of the phased layout;
* masses (``added_mass_kg``, ``extra_mass_kg``, ``rig_mass_kg`` / ``rig_coupling`` /
  ``rig_radius_of_gyration_m``, the nut kinds, the forms): the rigid-body mass in x and z
  and the rig's rotary inertia, from rho and the dimensions;
* supports (``left_end``, ``right_end``): the end-spring closed forms of a free rod, pinned
  and clamped beam frequencies;
* ``beam_theory``: free-free bending and axial closed forms;
* carrier and nut mounts: the exactly decoupled roller-orbit, roller-spin and nut-spin
  modes, ``w^2 = k / m`` and ``k / J``; the housing's axial spring;
* ``DampingSpec``: Rayleigh ``zeta = a / (2 w) + b w / 2`` (bare screw), the contact
  damping ``zeta = zeta_c f / f_ref`` of spring-dominated modes, the law's damping model;
* ``screw`` / ``screw_modes``: ignored by the linear model (documented), passed to the
  Exudyn options of a run;
* every preset's scalars, where they act in the model.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg

from contact_laws import assembly_stiffness
from mbs_models import PRSADesign
from mbs_models.contact_loss import rigid_screw_support_matrix
from mbs_models.contacts import build_contacts, contact_law_set
from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.options import DampingSpec, EndSupport, ModelOptions
from mbs_models import presets as P
from mbs_models.receptance import modal_damping_ratios

DESIGN = PRSADesign()
KAPPA = P.CALIBRATED_STIFFNESS_SCALE
RHO = DESIGN.screw_material.density_kg_per_m3
E = DESIGN.screw_material.youngs_modulus_pa
R_S, L_S = DESIGN.screw_radius_m, DESIGN.screw_length_m
M_SCREW = RHO * math.pi * R_S**2 * L_S
M_ROLLERS = DESIGN.roller_count * RHO * math.pi * DESIGN.roller_radius_m**2 * DESIGN.roller_length_m
M_NUT = RHO * math.pi * (DESIGN.nut_outer_radius_m**2 - DESIGN.nut_radius_m**2) * DESIGN.nut_length_m
TINY = 1.0e-6  # a thread stiffness [N/m] that leaves the screw free (for support closed forms)


def _reference_support(layout_kwargs: dict | None = None) -> np.ndarray:
    layout = DESIGN.contact_layout(**(layout_kwargs or {}))
    return assembly_stiffness(DESIGN.thread_meshing(), layout, DESIGN.axial_preload_n).matrix[:5, :5]


def _close(a: np.ndarray, b: np.ndarray, rel: float = 1e-9) -> bool:
    return bool(np.max(np.abs(a - b)) <= rel * np.max(np.abs(b)))


def _eigen_hz(model, count: int) -> np.ndarray:
    m, k = model.reduced()
    values = scipy.linalg.eigh(k, m, eigvals_only=True, subset_by_index=[0, count - 1])
    return np.sqrt(np.maximum(values, 0.0)) / (2 * math.pi)


def _translation(model, axis: int) -> np.ndarray:
    """Unit rigid translation of every body along ``axis`` on the full DOF vector."""
    layout = model.layout
    v = np.zeros(layout.total)
    v[np.arange(layout.screw_nodes) * 5 + axis] = 1.0
    for i in range(layout.rollers):
        v[layout.roller_slice(i).start + axis] = 1.0
    if layout.rigid_nut:
        v[layout.nut_slice.start + axis] = 1.0
    return v


# -- stiffness scale, compliance, thread stiffness -----------------------------------------------
@pytest.mark.parametrize("form", ["study", "roller"])
@pytest.mark.parametrize("kappa", [KAPPA, 0.5])
def test_stiffness_scale_scales_the_support_matrix(form, kappa):
    model = build_linear_model(DESIGN, ModelOptions(form=form, stiffness_scale=kappa))
    support = rigid_screw_support_matrix(model)
    reference = _reference_support()
    assert _close(support, kappa * reference)
    assert not _close(support, reference, 1e-3) and not _close(support, kappa**2 * reference, 1e-3)


@pytest.mark.parametrize("lumped", [1, 5, 15])
def test_stiffness_scale_with_lumping_keeps_the_axial_and_radial_totals(lumped):
    model = build_linear_model(DESIGN, ModelOptions(stiffness_scale=KAPPA, lumped_contacts=lumped))
    support = rigid_screw_support_matrix(model)
    reference = KAPPA * _reference_support()
    for i in (0, 1, 2):
        assert support[i, i] == pytest.approx(reference[i, i], rel=1e-10)
    c = model.contacts
    assert c.count == 11 * lumped
    assert np.bincount(c.roller_index, weights=c.thread_count).tolist() == [75] * 11
    full = build_contacts(DESIGN, ModelOptions(stiffness_scale=KAPPA))
    assert c.preload_n.sum() == pytest.approx(full.preload_n.sum(), rel=1e-12)
    assert c.screw_tangent_n_per_m.sum() == pytest.approx(full.screw_tangent_n_per_m.sum(), rel=1e-12)
    assert c.nut_tangent_n_per_m.sum() == pytest.approx(full.nut_tangent_n_per_m.sum(), rel=1e-12)


def test_opposed_flanks_double_the_support_matrix():
    model = build_linear_model(DESIGN, ModelOptions(stiffness_scale=KAPPA, preload_arrangement="opposed-flanks"))
    support = rigid_screw_support_matrix(model)
    reference = KAPPA * _reference_support({"arrangement": "opposed-flanks"})
    assert _close(support, reference)
    single = KAPPA * _reference_support()
    for i in range(5):
        assert support[i, i] == pytest.approx(2.0 * single[i, i], rel=1e-9)


def test_helical_phasing_is_the_support_matrix_of_the_phased_layout():
    model = build_linear_model(DESIGN, ModelOptions(stiffness_scale=KAPPA, phasing="helical"))
    assert _close(rigid_screw_support_matrix(model), KAPPA * _reference_support({"phasing": "helical"}), 1e-8)
    z = np.sort(model.contacts.z_m[model.contacts.roller_index == 3])
    z0 = np.sort(build_contacts(DESIGN, ModelOptions()).z_m[model.contacts.roller_index == 3])
    assert np.max(np.abs(z - z0)) > 1e-6  # the contacts moved


@pytest.mark.parametrize("form", ["study", "roller"])
def test_nonlinear_law_coefficient_and_opening_under_the_scale(form):
    """In-hertz: coefficient x kappa^1.5, preload approach / kappa.  Series: the physical
    coefficient, k_L = kappa k_H / (1 - kappa), approach 1.5 F0 / k_H + F0 / k_L."""
    physical = contact_law_set(build_contacts(DESIGN, ModelOptions(form=form)), ModelOptions(form=form))
    c_phys = build_contacts(DESIGN, ModelOptions(form=form))
    inside = ModelOptions(form=form, stiffness_scale=KAPPA)
    c_in = build_contacts(DESIGN, inside)
    law_in = contact_law_set(c_in, inside)
    assert law_in.stiffness_coefficient_n_per_m1p5 == pytest.approx(KAPPA**1.5 * physical.stiffness_coefficient_n_per_m1p5, rel=1e-10)
    assert c_in.series_preload_deflection_m == pytest.approx(c_phys.series_preload_deflection_m / KAPPA, rel=1e-10)
    series = ModelOptions(form=form, stiffness_scale=KAPPA, compliance="series")
    c_se = build_contacts(DESIGN, series)
    law_se = contact_law_set(c_se, series)
    assert c_se.screw_tangent_n_per_m == pytest.approx(c_in.screw_tangent_n_per_m, rel=1e-12)
    assert law_se.stiffness_coefficient_n_per_m1p5 == pytest.approx(physical.stiffness_coefficient_n_per_m1p5, rel=1e-10)
    k_h = c_phys.screw_tangent_n_per_m
    assert c_se.screw_linear_n_per_m == pytest.approx(KAPPA * k_h / (1.0 - KAPPA), rel=1e-10)
    f0 = c_phys.preload_n
    assert c_se.screw_preload_deflection_m == pytest.approx(1.5 * f0 / k_h + f0 / c_se.screw_linear_n_per_m, rel=1e-10)
    # the linear model is the same
    assert _close(build_linear_model(DESIGN, series).stiffness, build_linear_model(DESIGN, inside).stiffness, 1e-12)


@pytest.mark.parametrize("form", ["study", "roller"])
def test_user_thread_stiffness_is_scaled_once(form):
    k_user = 2.0e6
    contacts = build_contacts(DESIGN, ModelOptions(form=form, thread_stiffness_n_per_m=k_user, stiffness_scale=0.3))
    assert contacts.series_tangent_n_per_m == pytest.approx(np.full(825, 0.3 * k_user), rel=1e-12)
    # the Hertz split screw / nut side keeps the physical ratio
    meshing = DESIGN.thread_meshing()
    q = DESIGN.thread_normal_preload_n
    ratio = float(meshing.screw_side.tangent_stiffness_n_per_m(q) / meshing.nut_side.tangent_stiffness_n_per_m(q))
    assert contacts.screw_tangent_n_per_m / contacts.nut_tangent_n_per_m == pytest.approx(np.full(825, ratio), rel=1e-12)


def test_study_literal_springs_use_the_user_stiffness_and_the_scale_once():
    options = ModelOptions(spring_model="study-literal", thread_stiffness_n_per_m=1.0e6, stiffness_scale=0.25, added_mass_kg=0.0)
    model = build_linear_model(DESIGN, options)
    support = rigid_screw_support_matrix(model)
    # 75 nodal springs of 0.25e6 N/m in x, y and z on the axis
    assert support[2, 2] == pytest.approx(75 * 0.25e6, rel=1e-10)
    assert support[0, 0] == pytest.approx(75 * 0.25e6, rel=1e-10)


def _rigid_basis(model) -> np.ndarray:
    """Rigid-body motions (ux, uy, uz, rx, ry) of the screw about its mid-length, on the full DOF vector."""
    zc = 0.5 * L_S
    basis = np.zeros((model.layout.total, 5))
    for i, z in enumerate(model.mesh.node_z_m):
        arm = z - zc
        basis[5 * i + 0, [0, 4]] = [1.0, arm]
        basis[5 * i + 1, [1, 3]] = [1.0, -arm]
        basis[5 * i + 2, 2] = 1.0
        basis[5 * i + 3, 3] = 1.0
        basis[5 * i + 4, 4] = 1.0
    return basis


def _rigid_omega2(model) -> np.ndarray:
    """Eigenvalues w^2 of the rigid-screw Ritz problem (the spring-dominated limit, free of
    the round-off a full eigen-solve puts on near-zero eigenvalues)."""
    r = _rigid_basis(model)
    return np.sort(scipy.linalg.eigvalsh(r.T @ model.stiffness @ r, r.T @ model.mass @ r))


@pytest.mark.parametrize("kappa", [0.25, 4.0])
def test_spring_dominated_frequencies_scale_as_sqrt_kappa(kappa):
    """A screw on soft threads is a rigid body on springs: its five support modes
    (2 x 2 lateral/rocking, 1 axial) scale as sqrt(kappa): exactly in the rigid-screw
    limit, and within the beam's flexibility in the full model."""
    soft = ModelOptions(thread_stiffness_n_per_m=1.0e3)
    base, scaled = (build_linear_model(DESIGN, o) for o in (soft, replace(soft, stiffness_scale=kappa)))
    assert _rigid_omega2(scaled) == pytest.approx(kappa * _rigid_omega2(base), rel=1e-6)
    assert _eigen_hz(scaled, 5) == pytest.approx(math.sqrt(kappa) * _eigen_hz(base, 5), rel=2e-3)


# -- masses -------------------------------------------------------------------------------------
@pytest.mark.parametrize("form,nut", [("study", "ground"), ("roller", "ground"), ("study", "rigid"), ("roller", "rigid"),
                                      ("study", "elastic"), ("roller", "elastic")])
def test_rigid_body_mass_is_the_physical_mass_in_every_form(form, nut):
    model = build_linear_model(DESIGN, ModelOptions(form=form, nut=nut))
    total = M_SCREW + M_ROLLERS + M_NUT
    for axis in (0, 2):
        v = _translation(model, axis)
        assert v @ model.mass @ v == pytest.approx(total, rel=1e-12)


@pytest.mark.parametrize("form", ["study", "roller"])
def test_added_and_extra_mass(form):
    extra = ModelOptions(form=form, extra_mass_kg=2.5)
    model = build_linear_model(DESIGN, extra)
    v = _translation(model, 1)
    assert v @ model.mass @ v == pytest.approx(M_SCREW + M_ROLLERS + M_NUT + 2.5, rel=1e-12)
    given = ModelOptions(form=form, added_mass_kg=1.25, extra_mass_kg=0.5)
    model = build_linear_model(DESIGN, given)
    v = _translation(model, 1)
    bodies = M_ROLLERS if form == "roller" else 0.0  # the given mass replaces what the study lumps
    assert v @ model.mass @ v == pytest.approx(M_SCREW + bodies + 1.25 + 0.5, rel=1e-12)


def test_rig_mass_axial_and_rigid_coupling():
    m, k = 3.0, 0.05
    axial = build_linear_model(DESIGN, ModelOptions(rig_mass_kg=m))
    rigid = build_linear_model(DESIGN, ModelOptions(rig_mass_kg=m, rig_coupling="rigid", rig_radius_of_gyration_m=k))
    plain = build_linear_model(DESIGN, ModelOptions())
    base = M_SCREW + M_ROLLERS + M_NUT
    for model, lateral in ((axial, base), (rigid, base + m)):
        vx, vz = _translation(model, 0), _translation(model, 2)
        assert vz @ model.mass @ vz == pytest.approx(base + m, rel=1e-12)
        assert vx @ model.mass @ vx == pytest.approx(lateral, rel=1e-12)
    # the rotary inertia m k^2 at the screw end (node 0, rx and ry)
    for dof in (3, 4):
        assert rigid.mass[dof, dof] - plain.mass[dof, dof] == pytest.approx(m * k**2, rel=1e-12)
        assert axial.mass[dof, dof] == plain.mass[dof, dof]


# -- supports and the beam ----------------------------------------------------------------------
def _free_options(**changes) -> ModelOptions:
    return ModelOptions(thread_stiffness_n_per_m=TINY, added_mass_kg=0.0, beam_theory="euler-bernoulli", **changes)


def test_end_springs_closed_forms_of_a_free_rod():
    """Euler-Bernoulli rod (J = m L^2 / 12 about its centre) on one end spring:
    lateral k: w^2 = k (1/m + (L/2)^2 / J) = 4 k / m; axial k: w^2 = k / m; rotational k_r:
    w^2 = k_r / J (rigid-screw Ritz problem: the limit of soft supports)."""
    k, ka, kr = 1.0e6, 2.0e6, 5.0e3
    j = M_SCREW * L_S**2 / 12
    for support, expected in (
        (EndSupport("elastic", lateral_stiffness_n_per_m=k), [4 * k / M_SCREW] * 2),
        (EndSupport("elastic", axial_stiffness_n_per_m=ka), [ka / M_SCREW]),
        (EndSupport("elastic", rotational_stiffness_n_m_per_rad=kr), [kr / j] * 2),
    ):
        for side in ("left_end", "right_end"):
            omega2 = _rigid_omega2(build_linear_model(DESIGN, _free_options(**{side: support})))
            assert omega2[-len(expected):] == pytest.approx(expected, rel=1e-6)
            assert np.all(np.abs(omega2[: 5 - len(expected)]) < 1e-5 * expected[0])


def test_elastic_support_is_added_once_at_the_end_node():
    free = build_linear_model(DESIGN, _free_options())
    support = EndSupport("elastic", lateral_stiffness_n_per_m=7.0, axial_stiffness_n_per_m=11.0, rotational_stiffness_n_m_per_rad=13.0)
    left = build_linear_model(DESIGN, _free_options(left_end=support))
    right = build_linear_model(DESIGN, _free_options(right_end=support))
    last = 5 * (free.layout.screw_nodes - 1)
    for model, base in ((left, 0), (right, last)):
        diff = model.stiffness - free.stiffness
        assert np.diag(diff)[base:base + 5] == pytest.approx([7.0, 7.0, 11.0, 13.0, 13.0], rel=1e-12)
        diff[np.arange(base, base + 5), np.arange(base, base + 5)] = 0.0
        assert np.max(np.abs(diff)) == 0.0


def _bending_hz(beta_l: float) -> float:
    i = math.pi * R_S**4 / 4
    a = math.pi * R_S**2
    return beta_l**2 / (2 * math.pi * L_S**2) * math.sqrt(E * i / (RHO * a))


def test_pinned_and_clamped_supports_closed_forms():
    # the eigen-solver's round-off on w^2 is ~1e3-1e4 rad^2/s^2 here (the zone's 0.4 mm
    # elements): 3e-3 on the frequencies
    pinned = _free_options(left_end=EndSupport("pinned"), right_end=EndSupport("pinned"))
    hz = _eigen_hz(build_linear_model(DESIGN, pinned), 4)
    assert hz[0] == pytest.approx(_bending_hz(math.pi), rel=3e-3) and hz[1] == pytest.approx(_bending_hz(math.pi), rel=3e-3)
    assert hz[2] == pytest.approx(_bending_hz(2 * math.pi), rel=3e-3)
    cantilever = _free_options(left_end=EndSupport("clamped"))
    hz = _eigen_hz(build_linear_model(DESIGN, cantilever), 3)
    assert hz[0] == pytest.approx(_bending_hz(1.8751040687), rel=3e-3)
    # axial of the cantilever: (2n - 1) / (4 L) sqrt(E / rho)
    hz = _eigen_hz(build_linear_model(DESIGN, cantilever), 12)
    axial = math.sqrt(E / RHO) / (4 * L_S)
    assert np.min(np.abs(hz - axial)) < 1e-3 * axial


def test_beam_theory_reaches_the_bending_frequencies():
    """Free-free: Euler-Bernoulli at (4.73004 / L)^2 sqrt(EI / rho A); Timoshenko lower by
    the first-order shear and rotary-inertia correction 1/2 (beta L)^2 (r_g / L)^2 (1 + E / (k G)),
    r_g = r / 2, Cowper's k = 6 (1 + nu) / (7 + 6 nu); the axial 1 / (2 L) sqrt(E / rho) in both."""
    eb = _eigen_hz(build_linear_model(DESIGN, ModelOptions(bare=True, beam_theory="euler-bernoulli")), 12)
    ti = _eigen_hz(build_linear_model(DESIGN, ModelOptions(bare=True, beam_theory="timoshenko")), 12)
    first = _bending_hz(4.730040745)
    nu = DESIGN.screw_material.poisson_ratio
    e_over_kg = 2 * (1 + nu) / (6 * (1 + nu) / (7 + 6 * nu))
    correction = 0.5 * 4.730040745**2 * (0.5 * R_S / L_S) ** 2 * (1 + e_over_kg)
    eb_el, ti_el = eb[eb > 100.0], ti[ti > 100.0]
    assert eb_el[0] == pytest.approx(first, rel=1e-3)
    assert ti_el[0] == pytest.approx(first * (1 - correction), rel=2e-3)
    assert ti_el[0] < (1 - 0.5 * correction) * eb_el[0]
    axial = math.sqrt(E / RHO) / (2 * L_S)
    for hz in (eb, ti):
        assert np.min(np.abs(hz - axial)) < 1e-3 * axial


# -- carrier and nut mounts: exactly decoupled modes -------------------------------------------------
def _is_mode(model, vector: np.ndarray, omega2: float) -> bool:
    residual = model.stiffness @ vector - omega2 * (model.mass @ vector)
    return float(np.linalg.norm(residual)) <= 1e-9 * float(np.linalg.norm(model.stiffness @ vector))


def test_carrier_springs_hold_the_roller_orbit_and_spin():
    kt, kr = 3.0e5, 7.0
    options = ModelOptions(form="roller", carrier_stiffness_n_per_m=kt, carrier_rotational_stiffness_n_m_per_rad=kr)
    model = build_linear_model(DESIGN, options)
    m_r = RHO * math.pi * DESIGN.roller_radius_m**2 * DESIGN.roller_length_m
    j_axial = 0.5 * m_r * DESIGN.roller_radius_m**2
    for i, theta in enumerate(model.contacts.roller_angles_rad):
        sl = model.layout.roller_slice(i)
        orbit = np.zeros(model.layout.total)
        orbit[sl.start:sl.start + 2] = [-math.sin(theta), math.cos(theta)]
        spin = np.zeros(model.layout.total)
        spin[sl.start + 5] = 1.0
        assert _is_mode(model, orbit, kt / m_r)
        assert _is_mode(model, spin, kr / j_axial)
        assert not _is_mode(model, orbit, 2 * kt / m_r)


@pytest.mark.parametrize("form,nut", [("study", "rigid"), ("roller", "rigid"), ("roller", "elastic")])
def test_nut_mount_holds_the_nut_spin_and_the_housing_its_axial_motion(form, nut):
    kr, ka, kt = 123.0, 4.5e7, 2.0e9
    options = ModelOptions(form=form, nut=nut, nut_mount_rotational_stiffness_n_m_per_rad=kr,
                           nut_housing_axial_stiffness_n_per_m=ka, nut_mount_stiffness_n_per_m=kt)
    model = build_linear_model(DESIGN, options)
    j_axial = 0.5 * M_NUT * (DESIGN.nut_outer_radius_m**2 + DESIGN.nut_radius_m**2)
    spin = np.zeros(model.layout.total)
    spin[model.layout.nut_slice.start + 5] = 1.0
    assert _is_mode(model, spin, kr / j_axial)
    # the mount springs at the nut centre: lateral kt, axial ka (housing), rotations kr
    other = build_linear_model(DESIGN, replace(options, nut_housing_axial_stiffness_n_per_m=2 * ka))
    s = model.layout.nut_slice.start
    assert other.stiffness[s + 2, s + 2] - model.stiffness[s + 2, s + 2] == pytest.approx(ka, rel=1e-9)
    default = build_linear_model(DESIGN, replace(options, nut_housing_axial_stiffness_n_per_m=None))
    assert default.stiffness[s + 2, s + 2] - model.stiffness[s + 2, s + 2] == pytest.approx(kt - ka, rel=1e-9)


# -- damping ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("a,b", [(45.0, 0.0), (0.0, 2.0e-6), (10.0, 1.0e-6)])
def test_rayleigh_damping_ratios_of_the_bare_screw(a, b):
    options = ModelOptions(bare=True, damping=DampingSpec(rayleigh_mass_per_s=a, rayleigh_stiffness_s=b))
    result = solve_modes(build_linear_model(DESIGN, options), 12)
    elastic = result.elastic
    w = 2 * math.pi * result.frequencies_hz[elastic]
    zeta = modal_damping_ratios(result)[elastic]
    assert zeta == pytest.approx(a / (2 * w) + b * w / 2, rel=1e-7)


def test_contact_damping_coefficient_closed_form():
    spec = DampingSpec(contact_damping_ratio=0.03, contact_reference_hz=400.0)
    assert spec.contact_damping_n_s_per_m(5.0e6) == pytest.approx(2 * 0.03 * 5.0e6 / (2 * math.pi * 400.0), rel=1e-15)


@pytest.mark.parametrize("form", ["study", "roller"])
def test_contact_damping_of_spring_dominated_modes_is_zeta_f_over_f_ref(form):
    """c = 2 zeta k / w_ref on every contact: a mode whose strain energy is all in the
    contacts has modal damping zeta w / w_ref."""
    spec = DampingSpec(contact_damping_ratio=0.05, contact_reference_hz=30.0)
    options = ModelOptions(form=form, thread_stiffness_n_per_m=50.0, damping=spec)
    result = solve_modes(build_linear_model(DESIGN, options), 6)
    support = [i for i in range(6) if 1.0 < result.frequencies_hz[i]][:5]  # the rigid-screw modes on the threads
    assert result.frequencies_hz[support].max() < 50.0
    zeta = modal_damping_ratios(result)[support]
    assert zeta == pytest.approx(0.05 * result.frequencies_hz[support] / 30.0, rel=2e-3)


def test_contact_damping_model_reaches_the_law_and_leaves_the_linear_model():
    viscous = ModelOptions(damping=P.DEFAULT_DAMPING)
    hunt = ModelOptions(damping=replace(P.DEFAULT_DAMPING, contact_damping_model="hunt-crossley"))
    assert contact_law_set(build_contacts(DESIGN, hunt), hunt).damping_model == "hunt-crossley"
    assert contact_law_set(build_contacts(DESIGN, viscous), viscous).damping_model == "viscous"
    assert np.array_equal(build_linear_model(DESIGN, hunt).damping, build_linear_model(DESIGN, viscous).damping)


# -- the Exudyn-only options ----------------------------------------------------------------------------
def test_screw_kind_is_ignored_by_the_linear_model_and_reaches_the_run_options():
    from comparisons.frf.spec import FRFRunSpec, model_options

    beam = build_linear_model(DESIGN, ModelOptions(screw="beam"))
    reduced = build_linear_model(DESIGN, ModelOptions(screw="reduced", screw_modes=20))
    assert np.array_equal(beam.stiffness, reduced.stiffness) and np.array_equal(beam.mass, reduced.mass)
    options = model_options(FRFRunSpec(screw="beam", screw_modes=17, lumped_contacts=5))
    assert (options.screw, options.screw_modes, options.lumped_contacts, options.form) == ("beam", 17, 5, "roller")
    assert options.mesh.zone_groups == 5


# -- every preset's scalars where they act --------------------------------------------------------------
def test_study_calibrated_preset_scalars():
    options = P.get_preset("study-calibrated").options
    model = build_linear_model(DESIGN, options)
    assert _close(rigid_screw_support_matrix(model), P.CALIBRATED_STIFFNESS_SCALE * _reference_support())
    v = _translation(model, 0)
    assert v @ model.mass @ v == pytest.approx(M_SCREW + M_ROLLERS + M_NUT + P.CALIBRATED_EXTRA_MASS_KG, rel=1e-12)
    assert options.damping == P.DEFAULT_DAMPING


def test_study_preset_is_physical():
    model = build_linear_model(DESIGN, P.get_preset("study").options)
    assert _close(rigid_screw_support_matrix(model), _reference_support())
    v = _translation(model, 2)
    assert v @ model.mass @ v == pytest.approx(M_SCREW + M_ROLLERS + M_NUT, rel=1e-12)


def test_support_preset_scalars():
    options = P.get_preset("study-calibrated-support").options
    model = build_linear_model(DESIGN, options)
    plain = build_linear_model(DESIGN, replace(options, left_end=EndSupport()))
    diff = model.stiffness - plain.stiffness
    assert np.diag(diff)[:5] == pytest.approx([P.SUPPORT_CALIBRATED_LATERAL_STIFFNESS_N_PER_M] * 2 + [0, 0, 0], abs=1e-6)
    assert np.count_nonzero(diff) == 2  # at z = 0 only
    assert _close(rigid_screw_support_matrix(plain), P.SUPPORT_CALIBRATED_STIFFNESS_SCALE * _reference_support())
    v = _translation(model, 0)
    assert v @ model.mass @ v == pytest.approx(M_SCREW + M_ROLLERS + M_NUT, rel=1e-12)


def test_literal_preset_scalars():
    from contact_laws import study_deflection_m

    options = P.get_preset("study-literal").options
    model = build_linear_model(DESIGN, options)
    v = _translation(model, 0)
    assert v @ model.mass @ v == pytest.approx(M_SCREW + P.LITERAL_ADDED_MASS_KG, rel=1e-12)
    meshing = DESIGN.thread_meshing()
    q = DESIGN.thread_normal_preload_n
    beta = DESIGN.contact_angle_rad
    k_h = q / float(study_deflection_m(meshing.screw_side, q, beta) + study_deflection_m(meshing.nut_side, q, beta))
    support = rigid_screw_support_matrix(model)
    for axis in (0, 1, 2):
        assert support[axis, axis] == pytest.approx(75 * P.LITERAL_STIFFNESS_SCALE * k_h, rel=1e-10)


def test_rig_mass_preset_scalars():
    options = P.get_preset("rig-mass").options
    model = build_linear_model(DESIGN, options)
    vx, vz = _translation(model, 0), _translation(model, 2)
    base = M_SCREW + M_ROLLERS + M_NUT
    assert vz @ model.mass @ vz == pytest.approx(base + P.RIG_MASS_KG, rel=1e-12)
    assert vx @ model.mass @ vx == pytest.approx(base, rel=1e-12)
    c = model.contacts
    physical = build_contacts(DESIGN, ModelOptions())
    assert c.series_tangent_n_per_m == pytest.approx(P.RIG_STIFFNESS_SCALE * physical.series_tangent_n_per_m, rel=1e-12)
    s = model.layout.nut_slice.start
    assert model.stiffness[s, s] >= P.STIFF_HOUSING["nut_mount_stiffness_n_per_m"]


def test_nut_housing_preset_scalars():
    options = P.get_preset("nut-housing").options
    model = build_linear_model(DESIGN, options)
    assert options.stiffness_scale == 1.0
    j_axial = 0.5 * M_NUT * (DESIGN.nut_outer_radius_m**2 + DESIGN.nut_radius_m**2)
    spin = np.zeros(model.layout.total)
    spin[model.layout.nut_slice.start + 5] = 1.0
    assert _is_mode(model, spin, P.HOUSING_ROTATIONAL_STIFFNESS_N_M_PER_RAD / j_axial)
    assert options.housing_axial_stiffness_n_per_m == P.HOUSING_AXIAL_STIFFNESS_N_PER_M
    v = _translation(model, 2)
    assert v @ model.mass @ v == pytest.approx(M_SCREW + M_ROLLERS + M_NUT, rel=1e-12)


def test_physical_preset_has_physical_parts_and_no_scale():
    if "physical" not in P.PRESETS:
        pytest.skip("no physical preset")
    options = P.get_preset("physical").options
    assert (options.stiffness_scale, options.extra_mass_kg, options.rig_mass_kg) == (1.0, 0.0, 0.0)
    model = build_linear_model(DESIGN, options)
    for axis in (0, 2):
        v = _translation(model, axis)
        assert v @ model.mass @ v == pytest.approx(M_SCREW + M_ROLLERS + M_NUT, rel=1e-12)


#: Presets whose scalars the tests above check one by one.
COVERED = {"study", "study-calibrated", "study-calibrated-support", "study-literal", "rig-mass", "nut-housing"}
#: Presets added since (their masses only, above); a further new preset trips the guard below.
MASS_ONLY = {"physical", "physical-identified"}


def test_every_preset_is_covered_here():
    assert COVERED <= set(P.PRESETS)
    assert set(P.PRESETS) - COVERED <= MASS_ONLY
