"""``prsa frf`` with manufacturing errors: the Exudyn model at its own static equilibrium with the
errors as gaps, the axial load held as the harmonic balance holds it
(:func:`comparisons.frf.jobs.error_static_state`, :func:`mbs_models.exudyn.solve_error_gaps`).

The reference is the harmonic balance's static state of the same design (``prsa hbm``'s
``static_state``: Newton on the linear FE model), a second solver of the same equations.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from comparisons.cli.main import main
from comparisons.frf.jobs import _nominal, error_static_state
from comparisons.frf.results import JobResult, PreloadCheck
from comparisons.frf.spec import FRFRunSpec, model_options
from comparisons.hbm.static_state import harmonic_balance_system
from mbs_models import exudyn as em
from mbs_models.error_equilibrium import nonlinear_nominal_design
from mbs_models.linear import build_linear_model
from mbs_models.manufacturing_errors import ManufacturingErrors
from tests.reduced import REDUCED

ERRORS = ManufacturingErrors(screw_lead_error_um=-1.0, nut_lead_error_um=0.5, roller_pitch_error_um=0.2)
DESIGN = dataclasses.replace(REDUCED, load_share="three-body", errors=ERRORS)
SPEC = FRFRunSpec(preset="study", lumped_contacts=5)


def test_the_frf_models_static_state_with_errors_is_the_harmonic_balances():
    """Measured: the largest and smallest contact forces equal prsa hbm's static state within
    1e-9 relative (138.930793 / 118.514532 N for the lead errors alone; the nominal share is
    128.2-129.1 N)."""
    options = model_options(SPEC)
    model = em.build_exudyn_model(_nominal(DESIGN, options), options, user_function="vectorized")
    em.solve_preload(model, check_eigenvalues=False)
    state = error_static_state(DESIGN, options, model)
    linear = build_linear_model(nonlinear_nominal_design(DESIGN), options)
    row = np.zeros(linear.mass.shape[0])
    row[linear.free[0]] = 1.0
    _, reference = harmonic_balance_system(DESIGN, linear, row, row)
    assert state["open_contacts"] == reference["open_contacts"] == 0
    for key in ("max_contact_force_n", "min_contact_force_n", "nominal_max_contact_force_n"):
        assert state[key] == pytest.approx(reference[key], rel=1e-8)
    assert state["max_contact_force_n"] > 1.02 * state["nominal_max_contact_force_n"]  # the errors move load
    # the job result keeps it through its checkpoint
    job = JobResult(1, 0.1, "k", 0.0, 0.0, (1.0,), ("swing",), PreloadCheck.from_dict(_preload_dict()), (), state)
    assert JobResult.from_dict(job.to_dict()).static_state == state
    assert "static_state" not in dataclasses.replace(job, static_state=None).to_dict()


def _preload_dict() -> dict:
    model = em.build_exudyn_model(REDUCED, model_options(SPEC), user_function="vectorized")
    return em.solve_preload(model, check_eigenvalues=False).to_dict()


@pytest.mark.parametrize("toml, extra, words", [
    ('load_share = "three-body"\n\n[errors]\nscrew_lead_error_um = -1.0\n', ["--screw", "beam"], "--screw reduced"),
    ('load_share = "three-body"\n', [], "three-body"),
])
def test_frf_refuses_what_it_cannot_hold_before_any_run(capsys, tmp_path, toml, extra, words):
    params = tmp_path / "design.toml"
    params.write_text("threads_per_roller = 5\nroller_length_mm = 2.0\n" + toml)
    out = tmp_path / "run"
    code = main(["frf", "--params", str(params), "--preset", "study", "--modes", "1", "--direction", "up",
                 "--band", "10:40", "--amplitudes", "0.1", "--out", str(out), *extra])
    _, err = capsys.readouterr()
    assert code == 2 and words in err and "Traceback" not in err
    assert not out.exists() or not any(out.glob("mode*.json"))


def test_the_preload_state_option_keeps_the_keys_of_earlier_runs_at_its_default():
    """``preload_state`` at its default is left out of the run key (earlier checkpoints are
    reused); a run at the assembled state has its own key."""
    default = FRFRunSpec()
    assembled = FRFRunSpec(model_changes=(("preload_state", "assembled"),))
    assert "preload_state" in repr(model_options(default))
    assert default.key(REDUCED) != assembled.key(REDUCED)
    assert default.key(REDUCED) == dataclasses.replace(default).key(REDUCED)
