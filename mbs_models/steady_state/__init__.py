"""Steady-state nonlinear dynamics by harmonic balance (pure numpy/scipy, no Exudyn).

The system (:class:`ContactSystem`)

    M q'' + C q' + K q + G^T F(delta, delta') = f_static + b A cos(Omega t),   delta = delta0 + G q,

with a vectorised contact law F (:class:`ContactLaw`).  Modules, one job each:

fourier             real Fourier basis, time sampling (AFT matrices)
laws                contact-law protocol; cubic spring, viscous Hertz (as in Exudyn), Hunt-Crossley Hertz
friction            regularised Coulomb friction at the contacts (tangent maps, law, dissipation)
system              the system dataclass, static equilibrium, linearisation, linear modes
aft                 contact forces on time samples -> Fourier coefficients, analytic derivatives,
                    exact treatment of force jumps between samples
residual            HB residual R(Q, Omega, A) with dR/dQ, dR/dOmega
newton              damped Newton with a backtracking line search
continuation        pseudo-arclength continuation, step control, corners, turning points
stability           Hill's method, Floquet exponents (each exponent once); floquet_stability picks the method
monodromy           Floquet exponents from the monodromy matrix (Magnus steps, saltation at contact closures)
bifurcations        folds, branch points, period doublings, Neimark-Sacker points located on a branch
branch              Branch result type, located events (folds, stability changes, stable and unstable
                    peaks, contact-loss onset, contact-open intervals on stable states)
frequency_response  solve_periodic, frequency_response
backbone            nonlinear normal modes by the extended periodic motion concept
tracking            folds continued in a second parameter (force, preload) and their cusp;
                    Neimark-Sacker onsets by repeated branches
resonance           the peak followed in force: the contact-loss force at resonance
examples            Duffing and Hertz oscillators, a synthetic reduced contact model

See ``docs/harmonic_balance.md``.
"""

from .backbone import Backbone, backbone
from .bifurcations import BIFURCATION_TYPES, Bifurcation
from .branch import Branch, BranchEvent
from .continuation import ContinuationOptions
from .friction import ContactFriction, dissipated_energy_j
from .fourier import FourierBasis, default_time_samples, first_harmonic_amplitude
from .frequency_response import PeriodicSolution, frequency_response, solve_periodic
from .laws import ContactLaw, CubicSpring, HuntCrossleyHertz, ViscousHertz, hunt_crossley_alpha_s_per_m
from .newton import NewtonOptions, NewtonResult, newton_solve
from .residual import HBEvaluation, hb_residual
from .stability import FloquetResult, floquet_exponents, hill_matrices
from .system import ContactSystem, Linearisation, linear_modes, linearise, static_equilibrium

__all__ = [
    "BIFURCATION_TYPES",
    "Backbone",
    "Bifurcation",
    "Branch",
    "BranchEvent",
    "ContactFriction",
    "ContactLaw",
    "ContactSystem",
    "ContinuationOptions",
    "CubicSpring",
    "FloquetResult",
    "FourierBasis",
    "HBEvaluation",
    "HuntCrossleyHertz",
    "Linearisation",
    "NewtonOptions",
    "NewtonResult",
    "PeriodicSolution",
    "ViscousHertz",
    "backbone",
    "default_time_samples",
    "dissipated_energy_j",
    "first_harmonic_amplitude",
    "floquet_exponents",
    "frequency_response",
    "hb_residual",
    "hill_matrices",
    "hunt_crossley_alpha_s_per_m",
    "linear_modes",
    "linearise",
    "newton_solve",
    "solve_periodic",
    "static_equilibrium",
]
