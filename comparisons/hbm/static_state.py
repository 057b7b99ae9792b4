"""The static state the harmonic balance starts from: the share's preloaded state, or, for a
three-body design or one with manufacturing errors, the static equilibrium of the nonlinear
model with its errors as gaps (:mod:`mbs_models.error_equilibrium`, docs/harmonic_balance.md),
and what that state is as JSON (``prsa hbm --json``: ``static_state``) and text.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mbs_models.contact_system import contact_system
from mbs_models.error_equilibrium import ErrorEquilibrium, error_contact_system, nonlinear_nominal_design
from mbs_models.linear import LinearModel
from mbs_models.parameters import PRSADesign
from mbs_models.steady_state import ContactSystem

__all__ = ["harmonic_balance_system", "nonlinear_nominal_design", "static_state_dict", "static_state_text"]



def harmonic_balance_system(design: PRSADesign, model: LinearModel, force_row: np.ndarray, response_row: np.ndarray,
                            nominal: ContactSystem | None = None) -> tuple[ContactSystem, dict[str, Any] | None]:
    """The full contact system the harmonic balance solves for ``design`` and its static state.

    ``model`` is the linear model of :func:`mbs_models.error_equilibrium.nonlinear_nominal_design`
    (``design`` itself for a uniform or elastic design without errors: then the share's
    preloaded system, :func:`mbs_models.contact_system.contact_system`, and None; so is a
    ``three-body`` design without errors on axially elastic rollers, ``roller_axial =
    "elastic"``, whose share is the model's own equilibrium, :mod:`mbs_models.roller_bars`).  A
    ``three-body`` design on rigid rollers, or one with manufacturing errors, is solved for the static
    equilibrium of the nonlinear model with its errors as gaps and re-centred there
    (:func:`mbs_models.error_equilibrium.error_contact_system`, docs/harmonic_balance.md);
    the dict says what that state is (:func:`static_state_dict`).  ``nominal``: the contact
    system of ``model`` with these rows, if already built.
    """
    full = contact_system(model, force_row, response_row) if nominal is None else nominal
    if design.errors.is_zero and (design.load_share != "three-body" or model.options.roller_axial == "elastic"):
        return full, None  # the share's preloaded state is the model's own equilibrium
    solved = error_contact_system(design, model, full)
    return solved.system, static_state_dict(design, model, full, solved.equilibrium)


def static_state_dict(design: PRSADesign, model: LinearModel, nominal: ContactSystem,
                      equilibrium: ErrorEquilibrium | None) -> dict[str, Any]:
    """JSON of the harmonic balance's static state with errors (``prsa hbm --json``:
    ``static_state``): the nominal share, the errors' equilibrium residual, the contacts
    open there, the clearance of the nearest open one [µm], the largest and smallest
    contact force against the nominal ones [N], and the extra axial force at the screw end
    that holds the contacts' axial load at the design's (force control) [N]."""
    nominal_force = nominal.law.preload_n
    out: dict[str, Any] = {
        "method": "equilibrium",
        "nominal_load_share": model.design.load_share,
        "errors": design.errors.nonzero_dict(),
        "contact_rows": nominal.contact_count,
        "nominal_max_contact_force_n": float(nominal_force.max()),
        "nominal_min_contact_force_n": float(nominal_force.min()),
    }
    if equilibrium is None:
        out.update(relative_residual=0.0, open_contacts=0, smallest_open_clearance_um=None,
                   max_contact_force_n=float(nominal_force.max()), min_contact_force_n=float(nominal_force.min()),
                   axial_load_correction_n=0.0)
        return out
    closed = equilibrium.force_n[equilibrium.closed]
    clearance = equilibrium.smallest_open_clearance_m
    out.update(relative_residual=equilibrium.relative_residual, open_contacts=equilibrium.open_count,
               smallest_open_clearance_um=None if clearance is None else 1e6 * clearance,
               max_contact_force_n=float(closed.max()), min_contact_force_n=float(closed.min()),
               axial_load_correction_n=equilibrium.support_load_n)
    return out


def static_state_text(state: dict[str, Any]) -> str:
    """One line of :func:`static_state_dict`."""
    clearance = state["smallest_open_clearance_um"]
    opened = (f"{state['open_contacts']} of {state['contact_rows']} contacts open (left out; nearest "
              f"{clearance:.3g} µm from closing)" if state["open_contacts"] else "every contact closed")
    return (f"the nonlinear model's own equilibrium with the errors on the {state['nominal_load_share']} share "
            f"(residual {state['relative_residual']:.1e}): contact forces {state['min_contact_force_n']:.4g}–"
            f"{state['max_contact_force_n']:.4g} N (nominal {state['nominal_min_contact_force_n']:.4g}–"
            f"{state['nominal_max_contact_force_n']:.4g} N), {opened}")

