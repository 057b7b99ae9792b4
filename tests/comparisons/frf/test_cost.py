"""The FRF run's cost estimate counts the model its jobs build (:mod:`comparisons.frf.cost`)."""

from __future__ import annotations

import pytest

from comparisons.frf import cost
from comparisons.frf.spec import FRFRunSpec, model_options
from mbs_models import exudyn as em
from tests.reduced import REDUCED


@pytest.mark.parametrize("screw", ["beam", "reduced"])
def test_the_estimate_counts_the_jobs_model(screw: str) -> None:
    """Coordinates and contacts of the estimate are those of the model that
    :func:`comparisons.frf.jobs.run_job` builds (the actuation at ``force_z_m``, which
    gives the reduced screw 3 static modes); the reduced screw's step is the cheaper."""
    spec = FRFRunSpec(screw=screw, lumped_contacts=3)
    model = em.build_exudyn_model(
        REDUCED, model_options(spec), actuation=em.Actuation(lambda t: 0.0, z_m=spec.force_z_m),
        user_function="vectorized",
    )
    coordinates, contacts = cost._model_size(REDUCED, spec)
    assert coordinates == model.ode2_size
    assert contacts == len(model.screw_side_contacts) + len(model.nut_side_contacts)
    beam, _ = cost._model_size(REDUCED, FRFRunSpec(screw="beam", lumped_contacts=3))
    assert (coordinates < beam) == (screw == "reduced")
