"""Steady-state nonlinear dynamics by harmonic balance (pure numpy/scipy, no Exudyn)."""

from .fourier import FourierBasis, default_time_samples
from .laws import ContactLaw, CubicSpring, HuntCrossleyHertz, ViscousHertz, hunt_crossley_alpha_s_per_m
from .system import ContactSystem, linear_modes, linearise, static_equilibrium
