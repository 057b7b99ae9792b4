"""How a backbone says why it ended (a natural end is a result, a solver failure is not)."""

from __future__ import annotations

import numpy as np

from mbs_models.steady_state.backbone import REACHED, TURNED_BACK, Backbone
from mbs_models.steady_state.continuation import CLOSED_ON_ITSELF, closing_point


def _backbone(points: int, completed: bool, message: str) -> Backbone:
    e = np.arange(float(points))
    return Backbone(e, e, e, np.zeros((points, 3)), e, e, 1.0, np.ones(1), completed, message, 1, 4)


def test_closing_point_from_the_message():
    assert closing_point(f"{CLOSED_ON_ITSELF} at point 38 (an isola, or a loop of the discretised branch)") == 38
    assert closing_point(f"{CLOSED_ON_ITSELF} at point 3: kept points 0 to 3") == 3
    assert closing_point(TURNED_BACK + ": ...") is None
    assert closing_point("step size fell below min_step") is None


def test_ended_reason_and_last_point():
    assert _backbone(5, True, REACHED).ended == {"reason": "reached", "point": 4}
    assert _backbone(7, True, TURNED_BACK + ": the modal amplitude fell 12 %").ended == {"reason": "turned-back", "point": 6}
    closed = _backbone(39, True, f"{CLOSED_ON_ITSELF} at point 38 (...): kept points 0 to 38")
    assert closed.ended == {"reason": "closed-on-itself", "point": 38}
    assert _backbone(3, False, "no convergence in 15 iterations").ended["reason"] == "failed"
    # a natural message on a path that did not complete is still a failure
    assert _backbone(3, False, REACHED).ended["reason"] == "failed"
