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
from functools import cached_property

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

    @cached_property
    def product_spectrum(self) -> FloatArray:
        """``Z`` (2 (2H + 1), N_t): rows ``cos(k tau_n)`` then ``sin(k tau_n)``, k = 0..2H.

        ``Z @ w`` gives the sums ``C_k = sum_n w_n cos(k tau_n)`` and ``S_k = sum_n w_n
        sin(k tau_n)`` that every product of two basis functions reduces to
        (:meth:`product_weights`).
        """
        k = np.arange(2 * self.harmonics + 1)
        angles = np.outer(k, self.time_rad)
        return np.vstack([np.cos(angles), np.sin(angles)])

    def product_weights(self, shift: int = 0) -> FloatArray:
        """``W_s`` ((2H + 1)^2, 2 (2H + 1)) with ``P diag(w) E_s = W_s @ (Z @ w)`` for every w.

        ``E_s`` is the synthesis matrix shifted by ``shift`` samples, ``E_s[n] =
        E[n + shift]`` (indices mod N_t), rows of the result ``j (2H + 1) + l``.  Exact
        for every N_t (no orthogonality is used) by the product-to-sum identities

            cos h t cos m t = (C_{|h-m|} + C_{h+m}) / 2,
            sin h t sin m t = (C_{|h-m|} - C_{h+m}) / 2,
            cos h t sin m t = (S_{h+m} + sgn(m - h) S_{|m-h|}) / 2,
            sin h t cos m t = (S_{h+m} + sgn(h - m) S_{|h-m|}) / 2,

        the analysis weights (1/N_t for the constant, 2/N_t otherwise), and for a shift
        ``cos m (t + d) = cos m t cos m d - sin m t sin m d``, ``sin m (t + d) = sin m t
        cos m d + cos m t sin m d`` with ``d = 2 pi shift / N_t``.
        """
        shift = int(shift)
        if shift not in self._product_weights:
            self._product_weights[shift] = self._shifted(shift)
        return self._product_weights[shift]

    @cached_property
    def _product_weights(self) -> dict[int, FloatArray]:  # shift -> W_s, filled on first use
        return {}

    def _shifted(self, shift: int) -> FloatArray:
        h_max = self.harmonics
        size = self.size
        s_row = 2 * h_max + 1  # first S row of the spectrum
        # (order, kind) of each basis function: kind 0 = cos (the constant is cos 0), 1 = sin
        order = self.harmonic_order
        kind = np.zeros(size, dtype=int)
        kind[2::2] = 1
        base = np.zeros((size, size, 2 * s_row))
        for j in range(size):
            for m in range(size):
                h, kh, o, km = int(order[j]), kind[j], int(order[m]), kind[m]
                diff, total = abs(h - o), h + o
                if kh == 0 and km == 0:
                    base[j, m, diff] += 0.5
                    base[j, m, total] += 0.5
                elif kh == 1 and km == 1:
                    base[j, m, diff] += 0.5
                    base[j, m, total] -= 0.5
                elif kh == 0:  # cos h * sin o
                    base[j, m, s_row + total] += 0.5
                    base[j, m, s_row + diff] += 0.5 * np.sign(o - h)
                else:  # sin h * cos o
                    base[j, m, s_row + total] += 0.5
                    base[j, m, s_row + diff] += 0.5 * np.sign(h - o)
        weights = np.full(size, 2.0 / self.time_samples)
        weights[0] = 1.0 / self.time_samples
        base *= weights[:, None, None]
        if shift % self.time_samples != 0:
            d = 2.0 * np.pi * shift / self.time_samples
            rotation = np.eye(size)  # E_s = E @ rotation
            for o in range(1, h_max + 1):
                c, sn = math.cos(o * d), math.sin(o * d)
                ic, is_ = 2 * o - 1, 2 * o
                rotation[ic, ic], rotation[is_, ic] = c, -sn
                rotation[is_, is_], rotation[ic, is_] = c, sn
            base = np.einsum("jlf,lm->jmf", base, rotation)
        return base.reshape(size * size, 2 * s_row)


def first_harmonic_amplitude(coefficients: FloatArray, row: FloatArray) -> float:
    """Amplitude ``|row . (a_1 - i b_1)|`` of the first harmonic of ``row . q``.

    ``coefficients`` is the (2H + 1, R) matrix ``Qmat``.
    """
    a1 = float(row @ coefficients[1])
    b1 = float(row @ coefficients[2])
    return math.hypot(a1, b1)
