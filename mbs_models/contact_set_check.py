"""Whether a lumped contact set holds the assembly (``--contacts lumped:N``), refused before work.

* :func:`rigid_body_count`: the rigid motions without stiffness of the models of a design
  and options (:func:`mbs_models.rigid_motions.zero_stiffness_motion_count`, the rigid-body
  count their boundary conditions imply) on a cheap copy of the linear model (the zone mesh
  of two lumped groups: rigid motions do not see the mesh; ~20 ms).
* :func:`contact_set_refusal`: a lumped set that leaves more rigid motions free than the
  per-thread contacts do cannot hold the preloaded assembly; the message names the smallest
  N that can (searched upward from the requested N with the same check).  The command line
  calls it for every command that builds a model (``_check_model``).

Why one contact per roller cannot hold it (docs/model.md, "Contact sets that cannot hold
the assembly"): in its radial-axial plane a roller has three rigid motions (radial, axial,
tilt about its tangential axis) and, with one lumped group, two contacts (screw side, nut
side) at one axial position: one combination, rocking about the point where the two contact
normals cross, moves neither.  The 11 rollers' rocking, and the screw's two tilts about the
engaged zone's centre that the rocking takes up, are the 13 zero eigenvalues of the linear
model (``prsa hbm --contacts lumped:1`` then analysed a 574 Hz "lateral" mode: the 182 Hz
swing had become a rigid-body mode).  Preloaded, the contact forces acting through those
unrestrained motions add a negative geometric stiffness: the Exudyn model's three negative
eigenvalues (-7.0 and -1.9 Hz, ``prsa crosscheck --contacts lumped:1``).  A rigid motion
changes the approach of a contact at axial position ``z`` by ``a + b z``, so two axial
positions per flank restrain all that per-thread contacts restrain: ``lumped:2`` holds.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from .linear import build_linear_model
from .rigid_motions import zero_stiffness_motion_count

if TYPE_CHECKING:
    from .options import ModelOptions
    from .parameters import PRSADesign


def _cheap_options(design: "PRSADesign", options: "ModelOptions", lumped_contacts: int | None) -> "ModelOptions":
    """``options`` with ``lumped_contacts`` on the smallest zone mesh (two groups, or
    the lumped groups): the rigid motions and the contacts' rows on them do not depend
    on the mesh."""
    groups = min(design.threads_per_roller, 2 if lumped_contacts is None else lumped_contacts)
    mesh = replace(options.mesh, zone_groups=max(groups, 1), zone_elements=None)
    return replace(options, lumped_contacts=lumped_contacts, mesh=mesh)


def rigid_body_count(design: "PRSADesign", options: "ModelOptions") -> int:
    """Rigid-body modes of the models of ``design`` with ``options``: the zero-stiffness
    rigid motions (:func:`zero_stiffness_motion_count`) of a cheap copy of its linear
    model (:func:`_cheap_options`; ~20 ms)."""
    return zero_stiffness_motion_count(build_linear_model(design, _cheap_options(design, options, options.lumped_contacts)))


def contact_set_refusal(design: "PRSADesign", options: "ModelOptions") -> str | None:
    """Why the lumped contacts of ``options`` cannot hold the assembly, or None.

    A lumped set (``options.lumped_contacts = N``) leaves a rigid motion free that the
    per-thread contacts restrain: its models have zero eigenvalues (the linear model)
    and, preloaded, negative ones (the Exudyn model's geometric stiffness).  The message
    names the smallest ``N`` that holds it (searched upward from the requested N with
    the same check) and the motions left free."""
    lumped = options.lumped_contacts
    if options.bare or lumped is None or lumped >= design.threads_per_roller:
        return None
    reference = rigid_body_count(design, replace(options, lumped_contacts=None))
    free = rigid_body_count(design, options)
    if free <= reference:
        return None
    smallest = next(
        (n for n in range(lumped + 1, design.threads_per_roller)
         if rigid_body_count(design, replace(options, lumped_contacts=n)) <= reference),
        None,
    )
    allowed = (f"lumped:{smallest} .. lumped:{design.threads_per_roller} or per-thread" if smallest is not None
               else "per-thread")
    return (
        f"--contacts lumped:{lumped} cannot hold the preloaded assembly: it leaves {free - reference} rigid "
        f"motion(s) without stiffness that per-thread contacts restrain (one axial position per roller: the "
        f"rollers' and the screw's tilts; docs/model.md); allowed {allowed}"
    )
