"""The time-domain record holds every output, even when the integrator takes more steps than planned."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from mbs_models.exudyn.simulate import _Recorder


def test_record_grows_instead_of_stopping_short():
    """Planned for 2 outputs, given 11 (the integrator cut its steps at contact impacts):
    every output is kept, in order, none is dropped."""
    rec = _Recorder.__new__(_Recorder)  # the buffers only; no Exudyn model needed
    rec.time, rec.force, rec.fmin = np.empty(2), np.empty(2), np.empty(2)
    rec.disp, rec.vel = np.empty((2, 3)), np.empty((2, 3))
    rec.count = 0
    rec.origin = np.zeros(3)
    rec.reader = SimpleNamespace(displacement=lambda x: np.asarray(x[:3], dtype=float))
    rec.model = SimpleNamespace(actuation=SimpleNamespace(force_n=lambda t: 2.0 * t))
    for k in range(11):
        rec.record(0.1 * k, np.full(3, float(k)), np.full(3, -float(k)), 1.0 + k)
    assert rec.count == 11
    np.testing.assert_allclose(rec.time[:11], 0.1 * np.arange(11))
    np.testing.assert_allclose(rec.disp[:11, 0], np.arange(11.0))
    np.testing.assert_allclose(rec.vel[:11, 1], -np.arange(11.0))
    np.testing.assert_allclose(rec.force[:11], 0.2 * np.arange(11))
    np.testing.assert_allclose(rec.fmin[:11], 1.0 + np.arange(11))
