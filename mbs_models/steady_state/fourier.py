"""Real Fourier basis and time sampling of the harmonic balance.

A periodic coordinate with H harmonics and normalised time ``tau = Omega t`` is

    q(tau) = q_0 + sum_{h=1..H} ( a_h cos(h tau) + b_h sin(h tau) ),

stored as the coefficient row ``[q_0, a_1, b_1, a_2, b_2, ..., a_H, b_H]`` (2H + 1
entries).  A system with R coordinates stores its coefficients as a (2H + 1, R)
matrix ``Qmat`` (harmonic-major); the unknown vector is ``Q = Qmat.ravel()``, of size
R (2H + 1), so an operator ``A`` on the harmonics and ``B`` on the coordinates is
``kron(A, B)``.

The alternating frequency-time (AFT) scheme samples ``N_t`` equidistant instants
``tau_n = 2 pi n / N_t``:

* synthesis ``q(tau_n) = E @ Qmat`` with ``E[n, :] = [1, cos tau_n, sin tau_n, ...]``;
* analysis (discrete Fourier projection) ``Qmat = P @ q_samples`` with
  ``P = diag(1/N_t, 2/N_t, ..., 2/N_t) E^T``, exact (``P E = I``) for ``N_t >= 2H + 1``;
* derivative ``d/dtau`` acting on coefficients, ``D``: ``a_h -> h b_h``,
  ``b_h -> -h a_h``; the time derivative is ``Omega D``.

A polynomial force of degree p is transformed without aliasing if
``N_t >= (p + 1) H + 1``; a unilateral contact is not band-limited, so ``N_t`` sets
how well contact loss is resolved.  The default, :func:`default_time_samples`, is the
power of two ``>= 4 (2H + 1)`` (Krack & Gross 2019, sec. 2.4, recommend a few times
the number of harmonics; this keeps a cubic term alias-free and leaves some room for
contact loss).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .validation import check_harmonics, check_time_samples

FloatArray = NDArray[np.float64]


def default_time_samples(harmonics: int) -> int:
    """Power of two ``>= 4 (2H + 1)`` (16 for H = 1, 64 for H = 5, 128 for H = 10)."""
    h = check_harmonics(harmonics)
    return 2 ** math.ceil(math.log2(4 * (2 * h + 1)))


@dataclass(frozen=True, eq=False)
class FourierBasis:
    """The matrices of the real Fourier basis with H harmonics on N_t samples.

    Attributes
    ----------
    harmonics : int
        H.
    time_samples : int
        N_t.
    synthesis : ndarray, shape (N_t, 2H + 1)
        E: coefficients to samples.
    analysis : ndarray, shape (2H + 1, N_t)
        P: samples to coefficients (``P @ E = I``).
    derivative : ndarray, shape (2H + 1, 2H + 1)
        D: coefficients of ``d/dtau``.
    """

    harmonics: int
    time_samples: int
    synthesis: FloatArray
    analysis: FloatArray
    derivative: FloatArray

    @classmethod
    def build(cls, harmonics: int, time_samples: int | None = None) -> "FourierBasis":
        """Basis with ``harmonics`` harmonics and ``time_samples`` samples (default :func:`default_time_samples`)."""
        h = check_harmonics(harmonics)
        n = default_time_samples(h) if time_samples is None else check_time_samples(time_samples, h)
        tau = 2.0 * np.pi * np.arange(n) / n
        orders = np.arange(1, h + 1)
        synthesis = np.empty((n, 2 * h + 1))
        synthesis[:, 0] = 1.0
        synthesis[:, 1::2] = np.cos(np.outer(tau, orders))
        synthesis[:, 2::2] = np.sin(np.outer(tau, orders))
        weights = np.full(2 * h + 1, 2.0 / n)
        weights[0] = 1.0 / n
        analysis = weights[:, None] * synthesis.T
        derivative = np.zeros((2 * h + 1, 2 * h + 1))
        for order in orders:
            derivative[2 * order - 1, 2 * order] = order
            derivative[2 * order, 2 * order - 1] = -order
        return cls(h, n, synthesis, analysis, derivative)

    @property
    def size(self) -> int:
        """Number of coefficients per coordinate, 2H + 1."""
        return 2 * self.harmonics + 1

    @property
    def harmonic_order(self) -> NDArray[np.int64]:
        """Harmonic order of each coefficient row: ``[0, 1, 1, 2, 2, ..., H, H]``."""
        order = np.zeros(self.size, dtype=np.int64)
        order[1::2] = np.arange(1, self.harmonics + 1)
        order[2::2] = np.arange(1, self.harmonics + 1)
        return order

    @property
    def time_rad(self) -> FloatArray:
        """Sample instants ``tau_n = 2 pi n / N_t`` [rad]."""
        return 2.0 * np.pi * np.arange(self.time_samples) / self.time_samples


def first_harmonic_amplitude(coefficients: FloatArray, row: FloatArray) -> float:
    """Amplitude ``|row . (a_1 - i b_1)|`` of the first harmonic of ``row . q``.

    ``coefficients`` is the (2H + 1, R) matrix ``Qmat``.
    """
    a1 = float(row @ coefficients[1])
    b1 = float(row @ coefficients[2])
    return math.hypot(a1, b1)
