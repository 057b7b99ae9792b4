"""``mbs_models.validation.exudyn_coordinates`` against the built Exudyn models.

The count feeds the cost estimates of ``prsa frf``, ``prsa crosscheck`` and ``prsa
report`` (:mod:`comparisons.frf.cost`); it must be the built model's ``ode2_size`` for
every combination the builder accepts: beam or reduced screw, the supports of the
options or of the design (which makes the nut a body), torsion, a drive of the screw or
of the nut, study or roller form, a ground or rigid nut, a bare screw, lumped contacts
down to one group, pinned or clamped ends, helical phasing, and the force point of the
FRF runs (the screw end z = 0).  Reduced design (tests/reduced.py: 28 screw nodes, 110
contacts): every build takes about 0.1 s.
"""

from __future__ import annotations

import pytest

from mbs_models import exudyn as em
from mbs_models import screw_reduction, validation
from mbs_models.drive import DriveTrain
from mbs_models.mesh import screw_mesh
from mbs_models.parameters import PRSADesign
from mbs_models.options import EndSupport, MeshSpec, ModelOptions
from mbs_models.presets import get_preset
from mbs_models.validation import exudyn_coordinates
from tests.reduced import REDUCED

BASE = ModelOptions(form="roller", beam_theory="exudyn-linear")
PINNED = BASE.with_(left_end=EndSupport("pinned"), right_end=EndSupport("pinned"))
CLAMPED = BASE.with_(left_end=EndSupport("clamped"))

#: name -> (options, force point z [m] or None: no actuation)
CASES: dict[str, tuple[ModelOptions, float | None]] = {
    "roller": (BASE, None),
    "roller, design supports": (BASE.with_(supports="design"), None),
    "roller, rigid nut": (BASE.with_(nut="rigid"), None),
    "study": (BASE.with_(form="study"), None),
    "study, rigid nut": (BASE.with_(form="study", nut="rigid"), None),
    "study, design supports": (BASE.with_(form="study", supports="design"), None),
    "torsion": (BASE.with_(supports="design", torsion=True), None),
    "screw drive": (BASE.with_(supports="design", drive=DriveTrain()), None),
    "nut drive": (BASE.with_(nut="rigid", drive=DriveTrain(driven="nut", end="right")), None),
    "bare": (BASE.with_(bare=True), None),
    "bare, design supports, drive": (BASE.with_(bare=True, supports="design", drive=DriveTrain()), None),
    "lumped 3, force at z = 0": (BASE.at_contact_fidelity(3), 0.0),
    "pinned, force at z = 0": (PINNED, 0.0),
    "helical": (BASE.with_(phasing="helical"), None),
    "opposed flanks": (BASE.with_(preload_arrangement="opposed-flanks"), None),
    "coarse x 2": (BASE.with_(mesh=MeshSpec(coarse_refinement=2)), None),
    "elastic rollers": (BASE.with_(roller_axial="elastic"), None),
    "elastic rollers, lumped 3": (BASE.with_(roller_axial="elastic").at_contact_fidelity(3), 0.0),
}

#: the reduced screw: the cases above and those whose static correction modes depend on
#: where the loads sit (a force at a contact section, at a fixed end, at the sensor)
REDUCED_CASES: dict[str, tuple[ModelOptions, float | None]] = {
    **CASES,
    "force at the sensor": (BASE, float(screw_mesh(REDUCED, BASE.mesh).thread_z_m[-1])),
    "force at z = 0": (BASE, 0.0),
    "design supports, force at z = 0": (BASE.with_(supports="design"), 0.0),
    "clamped, force at z = 0": (CLAMPED, 0.0),
    "lumped 1": (BASE.at_contact_fidelity(1), None),
    "lumped 2, force at z = 0": (BASE.at_contact_fidelity(2), 0.0),
    "lumped 3": (BASE.at_contact_fidelity(3), None),
    "lumped 4": (BASE.at_contact_fidelity(4), None),
    "lumped 3, helical": (BASE.with_(phasing="helical").at_contact_fidelity(3), None),
    "lumped 2, torsion": (BASE.with_(supports="design", torsion=True).at_contact_fidelity(2), None),
    "nut drive, force at z = 0": (BASE.with_(supports="design", drive=DriveTrain(driven="nut")), 0.0),
    "20 modes": (BASE.with_(screw_modes=20), None),
    "bare, force at z = 0": (BASE.with_(bare=True), 0.0),
}


def _built(options: ModelOptions, force_z_m: float | None) -> int:
    actuation = None if force_z_m is None else em.Actuation(lambda t: 0.0, z_m=force_z_m)
    model = em.build_exudyn_model(REDUCED, options, actuation=actuation, user_function="vectorized")
    return model.ode2_size


@pytest.mark.parametrize("case", sorted(CASES))
def test_beam_screw_count_is_the_built_models(case: str) -> None:
    options, force_z_m = CASES[case]
    assert exudyn_coordinates(REDUCED, options, force_z_m) == _built(options, force_z_m)


@pytest.mark.parametrize("case", sorted(REDUCED_CASES))
def test_reduced_screw_count_is_the_built_models(case: str) -> None:
    options, force_z_m = REDUCED_CASES[case]
    options = options.with_(screw="reduced")
    assert exudyn_coordinates(REDUCED, options, force_z_m) == _built(options, force_z_m)


def test_the_count_of_the_frf_runs_default_model() -> None:
    """The default ``prsa frf`` model (preset ``study-calibrated``, 15 lumped contacts,
    reduced screw, force at z = 0) on the default design: 30 screw coordinates and 11
    rollers (benchmarks/results.json: 96); the default beam model 306."""
    options = get_preset("study-calibrated").options_for("roller").at_contact_fidelity(15)
    assert exudyn_coordinates(PRSADesign(), options) == 306
    assert exudyn_coordinates(PRSADesign(), options.with_(screw="reduced"), 0.0) == 96


def test_the_reduction_constants_are_the_reduced_screws() -> None:
    assert validation._ZONE_LOAD_DEGREE == screw_reduction.ZONE_LOAD_DEGREE
    assert validation._TORSION_MODES == screw_reduction.TORSION_MODES
