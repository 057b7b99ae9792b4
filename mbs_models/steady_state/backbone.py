"""Backbone (nonlinear normal mode) of the conservative system by the extended periodic motion concept.

The conservative system drops C and evaluates the law at zero rate (its elastic
part) and has no excitation (``f_static`` stays: it sets the equilibrium).  Its
periodic free vibrations form a one-parameter family per mode.  Following Krack
(2015, Comput. Struct. 154:59; NLvib ``HB_residual`` 'nma'), the harmonic balance of

    M q'' - xi M q' + K q + G^T F(delta0 + G q, 0) = f_static

is solved for ``(Q, Omega, xi)`` together with

* the phase condition ``phi^T M b_1 = 0`` (the first-harmonic sine part of the modal
  coordinate vanishes), and
* the amplitude condition ``phi^T M a_1 = a`` (modal amplitude a, phi the
  mass-normalised linear mode).

The artificial damping ``xi`` makes the system square and regular; for a
conservative system it is zero on the solution (it stays at round-off level, which
the result reports as a check).  The family is continued in a by pseudo-arclength
(:mod:`.continuation`) on ``z = (Q / q_ref, Omega / omega_lin, xi / omega_lin,
a / a_ref)`` with ``a_ref`` the modal amplitude whose linear response at ``c_out`` is
``response_amplitude_max``.

The run ends when the response amplitude at ``c_out`` reaches
``response_amplitude_max``, or when the modal amplitude has turned back by more than
``turn_back_fraction`` (default 10 %) of its largest value on the path: past contact
loss the family can fold back in amplitude into internal resonances instead of growing,
and beyond such a turn it no longer gives the amplitude dependence of the mode.  A path
that closes on itself (it comes back to an earlier point with the same direction:
:func:`mbs_models.steady_state.continuation._retraced`) ends there too: the backbone keeps
its points up to the earlier point where the loop begins (the loop would repeat), and
says so.  These are natural ends of a backbone (``completed``, :attr:`Backbone.ended`); a
solver failure is not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .continuation import CLOSED_ON_ITSELF, ContinuationOptions, closing_point, continue_path
from .fourier import FourierBasis, first_harmonic_amplitude
from .newton import newton_solve
from .residual import hb_residual
from .system import ContactSystem, as_shape, linear_modes, linearise, mode_index_check
from .validation import check_number

FloatArray = NDArray[np.float64]

BACKBONE_OPTIONS = ContinuationOptions(initial_step=0.01, max_step=0.05, min_step=1e-6)
#: Default ``turn_back_fraction`` of :func:`backbone`.
TURN_BACK_FRACTION = 0.1
#: Message of a backbone that reached ``response_amplitude_max``.
REACHED = "reached response_amplitude_max"
#: Start of the message of a backbone that ended because its amplitude turned back.
TURNED_BACK = "the path turned back in amplitude"


@dataclass(frozen=True, eq=False)
class Backbone:
    """Frequency-amplitude relation of a nonlinear normal mode.

    Attributes (one entry per point)
    ----------
    omega_rad_s : ndarray
        Frequency of the free periodic motion [rad/s].
    modal_amplitude : ndarray
        a = ``phi^T M a_1`` (first-harmonic cosine amplitude of the modal coordinate).
    response_amplitude : ndarray
        First-harmonic amplitude of ``c_out . q``.
    coefficients : ndarray, shape (n, R (2H + 1))
        Q [m].
    epmc_damping : ndarray
        xi [1/s] (zero for the conservative system up to round-off).
    open_fraction : ndarray
        Fraction of contacts with ``delta < 0`` at some sample.
    linear_omega_rad_s : float
        omega of the linear mode.
    mode_shape : ndarray, shape (R,)
        phi (mass-normalised).
    completed : bool
    message : str
    harmonics, time_samples : int
    """

    omega_rad_s: FloatArray
    modal_amplitude: FloatArray
    response_amplitude: FloatArray
    coefficients: FloatArray
    epmc_damping: FloatArray
    open_fraction: FloatArray
    linear_omega_rad_s: float
    mode_shape: FloatArray
    completed: bool
    message: str
    harmonics: int
    time_samples: int

    @property
    def frequency_ratio(self) -> FloatArray:
        """``omega / omega_lin``."""
        return self.omega_rad_s / self.linear_omega_rad_s

    @property
    def ended(self) -> dict[str, object]:
        """Why the backbone ended: ``{"reason", "point"}`` with the reason ``reached`` (the
        response amplitude reached its maximum), ``turned-back``, ``closed-on-itself`` (its
        points kept up to the loop's start), or ``failed`` (a solver failure, the message
        says which); ``point`` is the index of the last point kept."""
        reason = ("reached" if self.message.startswith(REACHED) else "turned-back" if self.message.startswith(TURNED_BACK)
                  else "closed-on-itself" if self.message.startswith(CLOSED_ON_ITSELF) else "failed")
        if reason != "failed" and not self.completed:
            reason = "failed"
        return {"reason": reason, "point": int(self.omega_rad_s.size) - 1}


def _mode(system: ContactSystem, mode: int | ArrayLike, omega_all: FloatArray, shapes: FloatArray,
          stiffness: FloatArray) -> tuple[FloatArray, float]:
    if isinstance(mode, (int, np.integer)) and not isinstance(mode, bool):
        i = mode_index_check(system, int(mode))
        return shapes[:, i], float(omega_all[i])
    phi = as_shape(system, mode)
    phi = phi / math.sqrt(float(phi @ system.mass_matrix @ phi))
    rayleigh = float(phi @ stiffness @ phi)
    if rayleigh <= 0.0:
        raise ValueError("mode has a non-positive Rayleigh quotient; allowed a shape with phi^T K_t phi > 0")
    return phi, math.sqrt(rayleigh)


def backbone(system: ContactSystem, mode: int | ArrayLike, response_amplitude_max: float, harmonics: int = 5,
             time_samples: int | None = None, *, start_fraction: float = 0.01,
             options: ContinuationOptions = BACKBONE_OPTIONS, crossing_correction: bool = True,
             turn_back_fraction: float | None = TURN_BACK_FRACTION) -> Backbone:
    """Backbone of mode ``mode`` up to the response amplitude ``response_amplitude_max`` at c_out.

    Parameters
    ----------
    mode : int or array_like
        Index of a linear mode of the linearised system (ascending frequency), or a
        shape vector (R,) to start from.
    response_amplitude_max : float
        Largest first-harmonic amplitude of ``c_out . q`` (> 0); the run stops when it is
        reached (or at ten times the modal amplitude of its linear estimate).
    harmonics, time_samples
        H in [1, 64] and N_t (default :func:`.fourier.default_time_samples`).
    start_fraction : float
        First point at this fraction of the amplitude range, in (0, 1).
    options : ContinuationOptions
        Arclength steps on the scaled unknowns (module docstring).
    turn_back_fraction : float or None
        The run ends (completed, with a message saying so) once the modal amplitude a
        has fallen by this fraction below the largest a of the path so far, in (0, 1);
        None follows the path on.  Past contact loss a family of free periodic motions
        can turn back in amplitude and wander through internal resonances (tongues)
        instead of growing; beyond a 10 % turn the path no longer describes how the
        frequency of the mode depends on its amplitude, and continuing only costs time
        (the default design's swing mode: 130 points and a closed loop without it).
    """
    y_max = check_number("response_amplitude_max", response_amplitude_max, 0.0, math.inf)
    if turn_back_fraction is not None:
        check_number("turn_back_fraction", turn_back_fraction, 0.0, 1.0)
    start = check_number("start_fraction", start_fraction, 0.0, 1.0)
    basis = FourierBasis.build(harmonics, time_samples)
    r = system.coordinate_count
    lin = linearise(system)
    omega_all, shapes = linear_modes(system, lin)
    phi, omega_lin = _mode(system, mode, omega_all, shapes, lin.stiffness_matrix)
    gain = abs(float(system.output_row @ phi))
    if gain == 0.0:
        raise ValueError("output_row does not see the mode (c_out . phi = 0); allowed a mode with c_out . phi != 0")
    if not lin.converged:
        return _empty(f"no static equilibrium: {lin.message}", omega_lin, phi, basis)
    a_ref = y_max / gain
    mphi = system.mass_matrix @ phi
    q_ref = a_ref * float(np.linalg.norm(phi))
    f_ref = max(system.force_scale_n, float(np.linalg.norm(lin.stiffness_matrix @ phi)) * a_ref)
    n = basis.size * r
    dm = np.kron(basis.derivative, system.mass_matrix)

    def fun(z: FloatArray, need_jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
        q = z[:n] * q_ref
        omega = float(z[n]) * omega_lin
        xi = float(z[n + 1]) * omega_lin
        a = float(z[n + 2]) * a_ref
        ev = hb_residual(system, basis, q, omega, 0.0, jacobian=need_jacobian, include_damping=False,
                         crossing_correction=crossing_correction)
        dmq = dm @ q
        residual = np.empty(n + 2)
        residual[:n] = (ev.residual - xi * omega * dmq) / f_ref
        residual[n] = float(mphi @ q[2 * r : 3 * r]) / a_ref
        residual[n + 1] = (float(mphi @ q[r : 2 * r]) - a) / a_ref
        if not need_jacobian:
            return residual, None
        assert ev.jacobian is not None and ev.d_omega is not None
        jz = np.zeros((n + 2, n + 3))
        jz[:n, :n] = (ev.jacobian - xi * omega * dm) * (q_ref / f_ref)
        jz[:n, n] = (ev.d_omega - xi * dmq) * (omega_lin / f_ref)
        jz[:n, n + 1] = -omega * dmq * (omega_lin / f_ref)
        jz[n, 2 * r : 3 * r] = mphi * (q_ref / a_ref)
        jz[n + 1, r : 2 * r] = mphi * (q_ref / a_ref)
        jz[n + 1, n + 2] = -1.0
        return residual, jz

    # first point: the linear mode at a small amplitude
    a0 = start
    guess = np.zeros((basis.size, r))
    guess[0] = lin.static_q
    guess[1] = a0 * a_ref * phi
    z0 = np.concatenate([guess.ravel() / q_ref, [1.0, 0.0, a0]])

    def fixed(x: FloatArray, need_jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
        res, jz = fun(np.append(x, a0), need_jacobian)
        return res, (jz[:, :-1] if jz is not None else None)

    first = newton_solve(fixed, z0[:-1], options.newton)
    if not first.converged:
        return _empty(f"no start solution at a = {a0 * a_ref:.4g}: {first.message}", omega_lin, phi, basis)
    z_start = np.append(first.x, a0)
    _, jz0 = fun(z_start, True)
    assert jz0 is not None

    largest = [a0]  # the largest modal amplitude (scaled) of the path so far

    def stop(z: FloatArray) -> str | None:
        q = (z[:n] * q_ref).reshape(basis.size, r)
        if first_harmonic_amplitude(q, system.output_row) >= y_max:
            return REACHED
        a = float(z[-1])
        largest[0] = max(largest[0], a)
        if turn_back_fraction is not None and a < (1.0 - turn_back_fraction) * largest[0]:
            return (f"{TURNED_BACK}: the modal amplitude fell {100 * (1 - a / largest[0]):.0f} % below its largest "
                    f"value {largest[0] * a_ref:.4g} (turn_back_fraction = {turn_back_fraction:g})")
        return None

    path = continue_path(fun, z_start, jz0, 1.0, 10.0, options, stop=stop)
    points, message, closed = path.points, path.message, closing_point(path.message)
    if closed is not None:
        # a natural end: keep the points up to where the loop begins (it would go round again)
        points = points[: closed + 1]
        message = (f"{path.message}: kept points 0 to {closed}, the loop after it ({len(path.points) - closed - 1} "
                   "points) left out")
    zs = np.array([p.z for p in points])
    coefficients = zs[:, :n] * q_ref
    response = np.array([first_harmonic_amplitude(c.reshape(basis.size, r), system.output_row) for c in coefficients])
    open_fraction = np.empty(len(zs))
    for i, c in enumerate(coefficients):
        delta = system.approach0_m + (basis.synthesis @ c.reshape(basis.size, r)) @ system.gap_map.T
        open_fraction[i] = float(np.mean(np.any(delta < 0.0, axis=0)))
    completed = path.completed or closed is not None or (response.size > 0 and response[-1] >= y_max)
    return Backbone(zs[:, n] * omega_lin, zs[:, n + 2] * a_ref, response, coefficients, zs[:, n + 1] * omega_lin,
                    open_fraction, omega_lin, phi, bool(completed), message, basis.harmonics,
                    basis.time_samples)


def _empty(message: str, omega_lin: float, phi: FloatArray, basis: FourierBasis) -> Backbone:
    e = np.zeros(0)
    return Backbone(e, e, e, np.zeros((0, basis.size * phi.size)), e, e, omega_lin, phi, False, message,
                    basis.harmonics, basis.time_samples)
