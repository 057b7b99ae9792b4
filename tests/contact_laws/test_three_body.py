"""Three-body load distribution (screw, rollers, nut as axial bars) against independent references.

Every expected value comes from outside the solver: a stiffness matrix written by
hand, the two-bar model of :mod:`contact_laws.load_distribution`, equilibrium and
compatibility recomputed from the returned displacements, closed-form Hertz
relations, or finite differences of the solver's own displacements.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.optimize

from contact_laws import LOADINGS, HertzThreadLaw, LinearThreadLaw
from contact_laws.three_body import SeriesSpringLaw, three_body_load_distribution
from mbs_models.load_share import roller_root_axial_stiffness_n, roller_root_radius_m, three_body_from_design
from mbs_models import PRSADesign

BETA = math.radians(45.0)
S = math.sin(BETA)


@pytest.fixture(scope="module")
def design():
    return PRSADesign()


@pytest.fixture(scope="module")
def hertz(design):
    """(screw-side k, nut-side k) [N/m^1.5] and their tangents at the uniform share of 5 kN."""
    meshing = design.thread_meshing()
    q = design.thread_normal_load_n(5000.0)
    return (
        meshing.screw_side.stiffness_coefficient_n_per_m1p5,
        meshing.nut_side.stiffness_coefficient_n_per_m1p5,
        float(meshing.screw_side.tangent_stiffness_n_per_m(q)),
        float(meshing.nut_side.tangent_stiffness_n_per_m(q)),
    )


class PlainHertz:
    """A Hertz law that is not a HertzThreadLaw: exercises the generic series solver."""

    def __init__(self, k):
        self.k = k

    def elastic(self, delta):
        d = np.maximum(np.asarray(delta, dtype=float), 0.0)
        return self.k * d**1.5, 1.5 * self.k * np.sqrt(d)


# -- 1. a two-thread, one-roller linear case by hand -----------------------------------------------
@pytest.mark.parametrize("loading", LOADINGS)
@pytest.mark.parametrize("series", [False, True])
def test_two_threads_one_roller_linear_by_hand(loading, series):
    """Linear contacts: u = K^-1 f with the 6 x 6 stiffness matrix written out by hand."""
    force, pitch = 1000.0, 0.4e-3
    ea_s, ea_r, ea_n = 2.0e7, 9.0e6, 2.5e8
    k_s, k_n = 3.0e10, 5.0e10  # normal contact stiffness [N/m], as stiff as the bar segments
    kl_s, kl_n = (4.0e10, 2.0e10) if series else (math.inf, math.inf)
    ks_eff = 1.0 / (1.0 / k_s + 1.0 / kl_s)
    kn_eff = 1.0 / (1.0 / k_n + 1.0 / kl_n)
    kS, kR, kN = ea_s / pitch, ea_r / pitch, ea_n / pitch
    cs, cn = S**2 * ks_eff, S**2 * kn_eff  # axial stiffness of one contact
    # DOF: us0, us1, ur0, ur1, un0, un1
    K = np.array(
        [
            [kS + cs, -kS, -cs, 0.0, 0.0, 0.0],
            [-kS, kS + cs, 0.0, -cs, 0.0, 0.0],
            [-cs, 0.0, kR + cs + cn, -kR, -cn, 0.0],
            [0.0, -cs, -kR, kR + cs + cn, 0.0, -cn],
            [0.0, 0.0, -cn, 0.0, kN + cn, -kN],
            [0.0, 0.0, 0.0, -cn, -kN, kN + cn],
        ]
    )
    f = np.array([force, 0.0, 0.0, 0.0, 0.0, 0.0])
    held = 4 if loading == "same-side" else 5
    free = [i for i in range(6) if i != held]
    u = np.zeros(6)
    u[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
    screw_axial = S * ks_eff * S * (u[0:2] - u[2:4])
    nut_axial = S * kn_eff * S * (u[2:4] - u[4:6])
    assert np.all(screw_axial > 0.0) and np.all(nut_axial > 0.0)  # all contacts closed: linear
    compliance = np.linalg.solve(K[np.ix_(free, free)], np.eye(6)[free][:, 0])[0]

    got = three_body_load_distribution(
        force, 2, pitch, ea_s, ea_n, ea_r, 1, LinearThreadLaw(k_s), LinearThreadLaw(k_n), BETA, loading,
        screw_side_series_stiffness_n_per_m=kl_s, nut_side_series_stiffness_n_per_m=kl_n,
    )
    rel = 1e-9
    assert got.screw_side_thread_loads_n == pytest.approx(screw_axial, rel=rel)
    assert got.nut_side_thread_loads_n == pytest.approx(nut_axial, rel=rel)
    assert got.screw_displacement_m == pytest.approx(u[0:2], rel=rel)
    assert got.roller_displacement_m[0] == pytest.approx(u[2:4], rel=rel)
    assert got.nut_displacement_m == pytest.approx(u[4:6], rel=rel, abs=1e-9 * np.max(np.abs(u)))
    assert got.axial_stiffness_n_per_m == pytest.approx(1.0 / compliance, rel=rel)
    # the roller carries the difference of its two thread loads
    assert got.roller_forces_n[0, 0] == pytest.approx(kR * (u[2] - u[3]), rel=rel)
    assert got.roller_forces_n[0, 0] == pytest.approx(screw_axial[0] - nut_axial[0], rel=rel)
    assert abs(screw_axial[0] - nut_axial[0]) > 0.005 * force  # genuinely three-body


def test_two_threads_linear_with_gaps_by_hand():
    """Linear contacts with gaps: the screw-side contact of thread 1 has a gap larger than
    its approach (open: its spring is left out of K), the nut-side contact of thread 0 a
    small gap g (closed: ``Q = k (s du - g)`` adds ``s k g (e_a - e_b)`` to the load vector)."""
    force, pitch = 1000.0, 0.4e-3
    ea_s, ea_r, ea_n = 2.0e7, 9.0e6, 2.5e8
    k_s, k_n = 3.0e10, 5.0e10
    kS, kR, kN = ea_s / pitch, ea_r / pitch, ea_n / pitch
    cs, cn = S**2 * k_s, S**2 * k_n
    g_n0 = 1e-8
    # DOF: us0, us1, ur0, ur1, un1 (un0 held); springs: S0 (us0-ur0), N0 (ur0-un0), N1 (ur1-un1)
    K = np.array(
        [
            [kS + cs, -kS, -cs, 0.0, 0.0],
            [-kS, kS, 0.0, 0.0, 0.0],
            [-cs, 0.0, kR + cs + cn, -kR, 0.0],
            [0.0, 0.0, -kR, kR + cn, -cn],
            [0.0, 0.0, 0.0, -cn, kN + cn],
        ]
    )
    f = np.array([force, 0.0, S * k_n * g_n0, 0.0, 0.0])
    u = np.linalg.solve(K, f)
    q_s0 = k_s * S * (u[0] - u[2])
    q_n0 = k_n * (S * u[2] - g_n0)
    q_n1 = k_n * S * (u[3] - u[4])
    gap_s = np.array([[0.0, 1e-3]])
    gap_n = np.array([[g_n0, 0.0]])
    got = three_body_load_distribution(
        force, 2, pitch, ea_s, ea_n, ea_r, 1, LinearThreadLaw(k_s), LinearThreadLaw(k_n), BETA, "same-side",
        screw_side_gap_m=gap_s, nut_side_gap_m=gap_n,
    )
    assert S * (u[1] - u[3]) < 1e-3  # the open contact really is open
    assert got.screw_side_normal_loads_n.ravel() == pytest.approx([q_s0, 0.0], rel=1e-9)
    assert got.nut_side_normal_loads_n.ravel() == pytest.approx([q_n0, q_n1], rel=1e-9)
    assert got.screw_displacement_m == pytest.approx(u[0:2], rel=1e-9)
    assert got.axial_stiffness_n_per_m == pytest.approx(1.0 / np.linalg.solve(K, np.eye(5)[0])[0], rel=1e-9)


# -- 2. the limits of the roller section --------------------------------------------------------------
@pytest.mark.parametrize("loading", LOADINGS)
def test_roller_without_section_is_the_two_bar_model(design, loading):
    """EA_r -> 0: no load flows along a roller, every roller thread links its two contacts
    in series at one thread -- the two-bar model, exactly at EA_r = 0 and linearly in EA_r."""
    two_bar = replace(design, load_share="elastic", loading=loading).thread_load_distribution(5000.0)
    reference = two_bar.thread_axial_loads_n
    exact = three_body_from_design(design, 5000.0, loading=loading, roller_axial_stiffness_n=0.0)
    assert exact.screw_side_thread_loads_n == pytest.approx(reference, rel=1e-9)
    assert exact.nut_side_thread_loads_n == pytest.approx(reference, rel=1e-9)
    ea = roller_root_axial_stiffness_n(design)
    errors = []
    for fraction in (1e-6, 1e-7):
        got = three_body_from_design(design, 5000.0, loading=loading, roller_axial_stiffness_n=fraction * ea)
        errors.append(float(np.max(np.abs(got.screw_side_thread_loads_n / reference - 1.0))))
    assert errors[1] < 3e-6
    assert errors[0] / errors[1] == pytest.approx(10.0, rel=0.05)  # first order in EA_r


def test_rigid_roller_is_not_the_two_bar_model(design):
    """EA_r -> inf makes every roller one rigid body: its screw-side contacts act in parallel,
    then in series with its nut-side contacts -- a different model, not the two-bar one.
    The screw then sees a rigid partner on both loadings, so its share is the same."""
    ratios = []
    for loading in LOADINGS:
        two_bar = replace(design, load_share="elastic", loading=loading).thread_load_distribution(5000.0)
        rigid = three_body_from_design(design, 5000.0, loading=loading, roller_axial_stiffness_n=math.inf)
        assert rigid.screw_side_load_ratio_max_to_mean > 1.1 * two_bar.load_ratio_max_to_mean
        assert np.ptp(rigid.roller_displacement_m) == 0.0
        ratios.append(rigid.screw_side_load_ratio_max_to_mean)
    assert ratios[0] == pytest.approx(ratios[1], rel=1e-9)


def test_roller_root_radius(design):
    """Sharp-V thread: depth (P/2) tan(b), root half of it below the pitch radius: 3.4 mm."""
    assert roller_root_radius_m(design) == pytest.approx(3.4e-3, rel=1e-12)
    assert roller_root_axial_stiffness_n(design) == pytest.approx(210e9 * math.pi * 3.4e-3**2, rel=1e-12)


# -- 3. equilibrium of every body and node, compatibility of every contact ------------------------------
def _check_balance_and_compatibility(got, force, pitch, ea, laws, series, gaps, preload, rel=1e-9):
    """Recompute everything from the displacements alone."""
    ea_s, ea_r, ea_n = ea
    u_s, u_r, u_n = got.screw_displacement_m, got.roller_displacement_m, got.nut_displacement_m
    n, m = u_r.shape
    flanks = got.screw_side_normal_loads_n.shape[0]
    sigma = np.array([1.0, -1.0])[:flanks, None, None]
    scale = np.max(np.abs(np.concatenate([u_s, u_r.ravel(), u_n])))
    loads = []
    for side, (a, b) in enumerate(((u_s[None, :], u_r), (u_r, u_n[None, :]))):
        k, k_l, gap = laws[side], series[side], gaps[side]
        # interference that gives the preload: Hertz approach plus spring compression
        e = (preload / k) ** (2 / 3) + preload / k_l if preload else 0.0
        delta = sigma * S * (a - b)[None] + e - gap
        reported = (got.screw_side_approach_m, got.nut_side_approach_m)[side]
        assert reported == pytest.approx(delta, abs=1e-9 * S * scale)
        q = (got.screw_side_normal_loads_n, got.nut_side_normal_loads_n)[side]
        closed = delta > 1e-9 * S * scale
        assert np.all(q[delta <= 0.0] == 0.0)  # unilateral
        # a loaded contact: approach = Hertz approach + series spring, both at the same force
        recomposed = (q / k) ** (2 / 3) + q / k_l
        assert recomposed[closed] == pytest.approx(delta[closed], rel=1e-9)
        loads.append(S * np.sum(sigma * q, axis=0))  # net axial load (n, m)
    screw_side, nut_side = loads
    assert got.screw_side_roller_loads_n == pytest.approx(screw_side, rel=1e-12, abs=1e-12 * force)
    assert got.nut_side_roller_loads_n == pytest.approx(nut_side, rel=1e-12, abs=1e-12 * force)

    def bar(u, ea_):
        """Nodal forces of a bar on its nodes (zero for EA = 0; rigid: NaN, not checked)."""
        if math.isinf(ea_):
            assert np.ptp(u) == 0.0  # a rigid body moves as one
            return np.full_like(u, np.nan)
        if ea_ == 0.0 or m == 1:
            return np.zeros_like(u)
        t = ea_ / pitch * (u[..., :-1] - u[..., 1:])
        out = np.zeros_like(u)
        out[..., :-1] -= t
        out[..., 1:] += t
        return out

    tol = rel * max(force, n * m * S * preload)

    def balanced(nodes):
        """Every node of an elastic body in equilibrium (a rigid body: checked as a whole below)."""
        return bool(np.all(np.isnan(nodes)) or np.max(np.abs(nodes)) < tol)

    screw_nodes = bar(u_s, ea_s) - screw_side.sum(axis=0)
    screw_nodes[0] += force
    assert balanced(screw_nodes)
    roller_nodes = bar(u_r, ea_r) + screw_side - nut_side
    assert balanced(roller_nodes)
    nut_nodes = bar(u_n, ea_n) + nut_side.sum(axis=0)
    if not math.isinf(ea_n):
        reaction = nut_nodes[got.held_nut_node]
        nut_nodes[got.held_nut_node] = 0.0
        assert balanced(nut_nodes)
        assert reaction == pytest.approx(force, abs=tol)
    assert got.nut_displacement_m[got.held_nut_node] == 0.0
    # bodies as wholes
    assert abs(force - screw_side.sum()) < tol
    assert np.max(np.abs(screw_side.sum(axis=1) - nut_side.sum(axis=1))) < tol
    assert abs(nut_side.sum() - force) < tol
    # reported segment forces = EA/P du (elastic bars)
    for t_got, u, ea_ in ((got.screw_forces_n, u_s, ea_s), (got.nut_forces_n, u_n, ea_n),
                          (got.roller_forces_n, u_r, ea_r)):
        if math.isfinite(ea_):
            assert t_got == pytest.approx(ea_ / pitch * (u[..., :-1] - u[..., 1:]), abs=tol)


@pytest.mark.parametrize("loading", LOADINGS)
@pytest.mark.parametrize("opposed", [False, True])
def test_balance_and_compatibility_per_roller(design, hertz, loading, opposed):
    """Per roller, random per-contact gaps (some open contacts), series tooth springs."""
    k_s, k_n, kt_s, kt_n = hertz
    n, m = design.roller_count, design.threads_per_roller
    rng = np.random.default_rng(7)
    approach = (design.thread_normal_load_n(5000.0) / k_s) ** (2 / 3)
    gap_s = approach * rng.uniform(-0.3, 0.8, (n, m))
    gap_n = approach * rng.uniform(-0.3, 0.8, (n, m))
    gap_s[2, 5] = 10 * approach  # certainly open
    kl_s = kt_s * rng.uniform(0.5, 2.0, (n, m))
    kl_n = 1.3 * kt_n
    ea = (design.screw_axial_stiffness_n, roller_root_axial_stiffness_n(design), design.nut_axial_stiffness_n)
    preload = design.thread_normal_preload_n if opposed else 0.0
    force = 5000.0
    got = three_body_load_distribution(
        force, m, design.thread_pitch_m, ea[0], ea[2], ea[1], n, HertzThreadLaw(k_s), HertzThreadLaw(k_n), BETA,
        loading, screw_side_series_stiffness_n_per_m=kl_s, nut_side_series_stiffness_n_per_m=kl_n,
        screw_side_gap_m=gap_s, nut_side_gap_m=gap_n, opposed_flank_preload_n=preload if opposed else None,
    )
    assert not got.lumped
    flanks = 2 if opposed else 1
    gaps = (np.zeros((flanks, n, m)), np.zeros((flanks, n, m)))
    gaps[0][0], gaps[1][0] = gap_s, gap_n
    _check_balance_and_compatibility(
        got, force, design.thread_pitch_m, ea, (k_s, k_n), (kl_s, kl_n), gaps, preload
    )
    assert got.screw_side_normal_loads_n[0, 2, 5] == 0.0
    assert np.count_nonzero(got.screw_side_normal_loads_n[0] == 0.0) >= 1


def test_balance_with_rigid_bodies_and_without_roller_section(design, hertz):
    """The degenerate bodies: rigid screw, rigid roller, EA_r = 0, rigid nut (per roller)."""
    k_s, k_n, _, _ = hertz
    n, m, pitch = design.roller_count, 20, design.thread_pitch_m
    zeros = (np.zeros((1, n, m)), np.zeros((1, n, m)))
    for ea in ((math.inf, 7e6, 3e8), (7e7, math.inf, 3e8), (7e7, 0.0, 3e8), (7e7, 7e6, math.inf)):
        for loading in LOADINGS:
            got = three_body_load_distribution(
                2000.0, m, pitch, ea[0], ea[2], ea[1], n, HertzThreadLaw(k_s), HertzThreadLaw(k_n), BETA, loading,
                lumped=False,
            )
            _check_balance_and_compatibility(got, 2000.0, pitch, ea, (k_s, k_n), (math.inf, math.inf), zeros, 0.0)
            if ea[1] == 0.0:  # no roller bar: each thread's two loads are equal
                assert got.screw_side_roller_loads_n == pytest.approx(got.nut_side_roller_loads_n, rel=1e-9)


@pytest.mark.parametrize("loading", LOADINGS)
def test_rigid_bodies_share_uniformly(design, hertz, loading):
    """All bodies rigid: every contact carries F / (n m sin b); the stiffness is n m sin^2 b
    times the series tangent of the two Hertz contacts at that load."""
    k_s, k_n, kt_s, kt_n = hertz
    n, m = design.roller_count, design.threads_per_roller
    got = three_body_load_distribution(
        5000.0, m, design.thread_pitch_m, math.inf, math.inf, math.inf, n, HertzThreadLaw(k_s),
        HertzThreadLaw(k_n), BETA, loading,
    )
    q = 5000.0 / (n * m * S)
    assert got.screw_side_normal_loads_n == pytest.approx(np.full((1, n, m), q), rel=1e-12)
    assert got.nut_side_normal_loads_n == pytest.approx(np.full((1, n, m), q), rel=1e-12)
    assert got.axial_stiffness_n_per_m == pytest.approx(n * m * S**2 * kt_s * kt_n / (kt_s + kt_n), rel=1e-9)


# -- 4. symmetry ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("loading", LOADINGS)
@pytest.mark.parametrize("arrangement", ["single-flank", "opposed-flanks"])
def test_lumped_equals_per_roller(design, hertz, loading, arrangement):
    tooth = (hertz[2], hertz[3])
    lumped = three_body_from_design(design, 5000.0, loading, tooth, arrangement, lumped=True)
    per_roller = three_body_from_design(design, 5000.0, loading, tooth, arrangement, lumped=False)
    assert lumped.lumped and not per_roller.lumped
    peak = np.max(lumped.screw_side_roller_loads_n)
    for name in ("screw_side_roller_loads_n", "nut_side_roller_loads_n", "screw_side_normal_loads_n",
                 "nut_side_normal_loads_n"):
        assert np.max(np.abs(getattr(lumped, name) - getattr(per_roller, name))) < 1e-10 * peak, name
    assert lumped.roller_displacement_m == pytest.approx(per_roller.roller_displacement_m, rel=1e-10)
    assert lumped.axial_stiffness_n_per_m == pytest.approx(per_roller.axial_stiffness_n_per_m, rel=1e-10)
    # default: equal rollers are lumped
    assert three_body_from_design(design, 5000.0, loading, tooth, arrangement).lumped


# -- 5. a gap larger than the approach ----------------------------------------------------------------------
@pytest.mark.parametrize("loading", LOADINGS)
def test_gapped_contact_carries_nothing_and_neighbours_take_its_load(design, loading):
    n, m = design.roller_count, design.threads_per_roller
    base = three_body_from_design(design, 5000.0, loading, lumped=False)
    roller, thread = 3, 10
    approach = base.screw_side_approach_m[0, roller, thread]
    gap = np.zeros((n, m))
    gap[roller, thread] = 2.0 * approach
    got = three_body_from_design(design, 5000.0, loading, screw_side_gap_m=gap)
    assert not got.lumped  # unequal rollers are solved per roller
    assert got.screw_side_normal_loads_n[0, roller, thread] == 0.0
    assert got.screw_side_approach_m[0, roller, thread] < 0.0  # open, not just touching
    # total kept (to the solver's tolerance: every nodal residual below 1e-12 F)
    assert got.screw_side_thread_loads_n.sum() == pytest.approx(5000.0, rel=1e-9)
    assert got.nut_side_thread_loads_n.sum() == pytest.approx(5000.0, rel=1e-9)
    before, after = base.screw_side_roller_loads_n, got.screw_side_roller_loads_n
    # the same roller's neighbouring threads and the other rollers at that thread take more
    assert after[roller, thread - 1] > before[roller, thread - 1]
    assert after[roller, thread + 1] > before[roller, thread + 1]
    others = [i for i in range(n) if i != roller]
    assert np.all(after[others, thread] > before[others, thread])
    # what the roller no longer takes at that thread it still gives to the nut nearby (roller bar)
    assert got.nut_side_roller_loads_n[roller, thread] > 0.0
    # a gap below the approach only unloads it partly
    gap[roller, thread] = 0.2 * approach
    partly = three_body_from_design(design, 5000.0, loading, screw_side_gap_m=gap)
    assert 0.0 < partly.screw_side_normal_loads_n[0, roller, thread] < base.screw_side_normal_loads_n[0, roller, thread]


# -- 6. opposed flanks ------------------------------------------------------------------------------------------
def _one_thread(force, preload, k=(1.0e10, 1.3e10), series=(math.inf, math.inf)):
    return three_body_load_distribution(
        force, 1, 0.4e-3, math.inf, math.inf, math.inf, 1, HertzThreadLaw(k[0]), HertzThreadLaw(k[1]), BETA,
        screw_side_series_stiffness_n_per_m=series[0], nut_side_series_stiffness_n_per_m=series[1],
        opposed_flank_preload_n=preload,
    )


def test_opposed_pair_is_twice_as_stiff_and_lifts_off_at_2_sqrt2_preload():
    """Hertz flanks of equal k with the preload Q0: ``Q_A - Q_B = F / s`` and
    ``(Q_A/k)^(2/3) + (Q_B/k)^(2/3) = 2 (Q0/k)^(2/3)``; the unloaded flank opens when the
    loaded one's approach has doubled, ``Q_A = k (2 d0)^1.5 = 2^1.5 Q0``, i.e. at the axial
    load ``F = 2 sqrt(2) Q0 sin b`` (the 2^(2/3) of the brief is the inverse relation:
    twice the load needs 2^(2/3) times the approach)."""
    q0 = 5.0
    k_s = 1.0e10
    single = three_body_load_distribution(
        q0 * S, 1, 0.4e-3, math.inf, math.inf, math.inf, 1, HertzThreadLaw(k_s), HertzThreadLaw(1.3e10), BETA
    )
    pair = _one_thread(0.0, q0)
    assert pair.screw_side_normal_loads_n.ravel() == pytest.approx([q0, q0], rel=1e-12)
    assert pair.axial_stiffness_n_per_m == pytest.approx(2.0 * single.axial_stiffness_n_per_m, rel=1e-12)
    # by hand at half the lift-off load
    lift = 2.0 * math.sqrt(2.0) * q0 * S
    force = 0.5 * lift
    qb = scipy.optimize.brentq(
        lambda qb: ((qb + force / S) / k_s) ** (2 / 3) + (qb / k_s) ** (2 / 3) - 2 * (q0 / k_s) ** (2 / 3),
        0.0, q0, xtol=1e-15, rtol=1e-15,
    )
    half = _one_thread(force, q0)
    assert half.screw_side_normal_loads_n.ravel() == pytest.approx([qb + force / S, qb], rel=1e-10)
    assert half.nut_side_normal_loads_n.ravel() == pytest.approx([qb + force / S, qb], rel=1e-9)  # same forces
    below, above = _one_thread(0.999 * lift, q0), _one_thread(1.001 * lift, q0)
    for got in (below,):
        assert got.screw_side_normal_loads_n[1].item() > 0.0 and got.nut_side_normal_loads_n[1].item() > 0.0
    for got in (above,):
        assert got.screw_side_normal_loads_n[1].item() == 0.0 and got.nut_side_normal_loads_n[1].item() == 0.0
    at = _one_thread(lift, q0)
    assert at.screw_side_normal_loads_n[0].item() == pytest.approx(2.0**1.5 * q0, rel=1e-10)
    assert at.screw_side_normal_loads_n[1].item() < 1e-9 * q0
    # once open, the remaining flank alone: Q = F / s
    assert above.screw_side_normal_loads_n[0].item() == pytest.approx(1.001 * lift / S, rel=1e-12)


def test_opposed_pair_with_series_springs_lifts_off_earlier():
    """With a linear spring k_L in series the interference is d0 + Q0/k_L and the flank
    opens when the loaded one's total approach doubles: ``(Q/k)^(2/3) + Q/k_L = 2 (d0 + Q0/k_L)``,
    between 2 Q0 (linear) and 2 sqrt(2) Q0 (Hertz)."""
    q0, k, kl = 5.0, 1.0e10, 2.0e7
    qa = scipy.optimize.brentq(
        lambda q: (q / k) ** (2 / 3) + q / kl - 2 * ((q0 / k) ** (2 / 3) + q0 / kl), q0, 10 * q0, xtol=1e-14, rtol=1e-15
    )
    assert 2.0 * q0 < qa < 2.0**1.5 * q0
    got = lambda f: _one_thread(f, q0, (k, k), (kl, kl))
    assert got(0.999 * qa * S).screw_side_normal_loads_n[1].item() > 0.0
    assert got(1.001 * qa * S).screw_side_normal_loads_n[1].item() == 0.0


def test_opposed_flanks_on_the_design(design):
    """At F = 0 the bars are unstressed and every flank carries the preload; with rigid bars
    the whole assembly is exactly twice as stiff as the single flank at that preload."""
    q0 = design.thread_normal_preload_n
    rest = three_body_from_design(design, 0.0, arrangement="opposed-flanks")
    assert rest.screw_side_normal_loads_n == pytest.approx(np.full(rest.screw_side_normal_loads_n.shape, q0), rel=1e-12)
    assert np.max(np.abs(rest.screw_forces_n)) < 1e-9 and np.max(np.abs(rest.roller_forces_n)) < 1e-9
    rigid = {"screw_axial_stiffness_n": math.inf, "nut_axial_stiffness_n": math.inf}
    meshing = design.thread_meshing()
    laws = (HertzThreadLaw(meshing.screw_side.stiffness_coefficient_n_per_m1p5),
            HertzThreadLaw(meshing.nut_side.stiffness_coefficient_n_per_m1p5))
    args = (design.threads_per_roller, design.thread_pitch_m)
    pair = three_body_load_distribution(0.0, *args, **rigid, roller_axial_stiffness_n=math.inf, roller_count=11,
                                        screw_side_law=laws[0], nut_side_law=laws[1], contact_angle_rad=BETA,
                                        opposed_flank_preload_n=q0)
    single = three_body_load_distribution(design.axial_preload_n, *args, **rigid, roller_axial_stiffness_n=math.inf,
                                          roller_count=11, screw_side_law=laws[0], nut_side_law=laws[1],
                                          contact_angle_rad=BETA)
    assert pair.axial_stiffness_n_per_m == pytest.approx(2.0 * single.axial_stiffness_n_per_m, rel=1e-10)


# -- 7. the tangent stiffness against finite differences -------------------------------------------------------
@pytest.mark.parametrize("loading", LOADINGS)
@pytest.mark.parametrize("case", ["hertz", "tooth", "opposed", "gaps"])
def test_axial_stiffness_matches_finite_differences(design, hertz, loading, case):
    kwargs = {"tooth": {"tooth_series": (hertz[2], hertz[3])}, "opposed": {"arrangement": "opposed-flanks"},
              "gaps": {"screw_side_gap_m": np.linspace(0, 2e-7, 825).reshape(11, 75)}}.get(case, {})
    force, h = 5000.0, 0.5
    got = three_body_from_design(design, force, loading, **kwargs)
    up = three_body_from_design(design, force + h, loading, **kwargs).axial_displacement_m
    down = three_body_from_design(design, force - h, loading, **kwargs).axial_displacement_m
    assert got.axial_stiffness_n_per_m == pytest.approx(2 * h / (up - down), rel=1e-6)


# -- 8. series law, inputs, the default design -------------------------------------------------------------------
def test_series_spring_law():
    """Hertz + linear in series: the generic solver equals the Hertz one; linear + linear
    in series is (1/k + 1/k_L)^-1; approach = Hertz part + force / k_L."""
    delta = np.linspace(-1e-6, 5e-6, 13)
    hertz_path = SeriesSpringLaw(HertzThreadLaw(1e10), 3e7).elastic(delta)
    generic = SeriesSpringLaw(PlainHertz(1e10), 3e7).elastic(delta)
    assert generic[0] == pytest.approx(hertz_path[0], rel=1e-12, abs=1e-15)
    assert generic[1] == pytest.approx(hertz_path[1], rel=1e-10, abs=1e-6)
    q = hertz_path[0]
    closed = delta > 0
    assert (q[closed] / 1e10) ** (2 / 3) + q[closed] / 3e7 == pytest.approx(delta[closed], rel=1e-12)
    assert np.all(q[~closed] == 0.0)
    linear = SeriesSpringLaw(LinearThreadLaw(2e7), 3e7).elastic(delta[closed])
    assert linear[0] == pytest.approx(1.2e7 * delta[closed], rel=1e-12)
    assert linear[1] == pytest.approx(np.full(closed.sum(), 1.2e7), rel=1e-12)


def test_bad_inputs(design):
    with pytest.raises(ValueError, match="loading"):
        three_body_from_design(design, 5000.0, "both-sides")
    with pytest.raises(ValueError, match="shape"):
        three_body_from_design(design, 5000.0, screw_side_gap_m=np.zeros((75, 11)))
    with pytest.raises(ValueError, match="axial_load_n"):
        three_body_from_design(design, 0.0)
    with pytest.raises(ValueError, match="lumped"):
        gap = np.zeros((11, 75))
        gap[0, 0] = 1e-7
        three_body_from_design(design, 5000.0, screw_side_gap_m=gap, lumped=True)
    with pytest.raises(ValueError, match="arrangement"):
        three_body_from_design(design, 5000.0, arrangement="double-nut")


@pytest.mark.parametrize("loading", LOADINGS)
def test_default_design_screw_side_concentrates_nut_side_evens_out(design, loading):
    """Qualitative (the numbers are in docs/three_body.md): with the rollers as bars the
    screw side concentrates more than the two-bar share and the nut side less."""
    two_bar = replace(design, load_share="elastic", loading=loading).thread_load_distribution(5000.0)
    got = three_body_from_design(design, 5000.0, loading)
    assert got.screw_side_load_ratio_max_to_mean > two_bar.load_ratio_max_to_mean
    assert got.nut_side_load_ratio_max_to_mean < two_bar.load_ratio_max_to_mean
    assert np.argmax(got.screw_side_thread_loads_n) == 0  # where the load enters the screw
    assert np.argmax(got.nut_side_thread_loads_n) == got.held_nut_node  # where it leaves the nut
