"""Nonlinear multibody model of the PRSA in Exudyn (the one package that imports exudyn).

Modules: ``system`` (imports, settings, rotations, checks), ``context`` (builder state),
``kinematics`` (contact-point kinematics), ``contacts`` (contact laws, connectors, the
vectorized contacts), ``screw`` (beam elements, supports, damping, added masses),
``reduced_screw`` (the reduced screw: one ``ObjectGenericODE2`` on modal coordinates),
``bodies`` (rollers, nut), ``roller_bars`` (axially elastic rollers, ``roller_axial =
"elastic"``: a bar of relative axial coordinates per roller), ``drive_train`` (motor,
coupling, screw lock), ``driven`` (:func:`driven_rotation`), ``builder`` (:func:`build_exudyn_model`), ``oscillator``
(:func:`build_hertz_oscillator`), ``preload`` (:func:`solve_preload`), ``error_gaps``
(:func:`solve_error_gaps`: manufacturing errors as static gaps), ``linearize``
(:func:`linearized_modes`), ``energy`` (:func:`mechanical_energy_j`), ``simulate``
(:func:`simulate`), ``types`` (inputs and results).

Exudyn is imported inside the functions, so importing this module does not
import it.  The model has the topology of the linear model's ``roller`` form
(:func:`mbs_models.linear.build_linear_model`), so that its linearisation at the
preloaded state reproduces the linear model's frequencies (to ~1e-8 with
``beam_theory="exudyn-linear"``, measured on the full model):

* **Screw:** ``ObjectBeamGeometricallyExact`` elements on ``NodeRigidBodyRxyz`` nodes
  at the nodes of :func:`mbs_models.mesh.screw_mesh`; reference rotation
  ``[pi/2, 0, pi/2]`` (local beam axis x -> global z, away from the Tait-Bryan
  singularity); torsion (node coordinate 4, the rotation about global z, the middle
  Tait-Bryan angle: small rotations only) locked at every node by
  ``ObjectConnectorCoordinate`` constraints unless the model has torsion.  Section: ``EA``,
  ``kappa G A`` (Cowper), ``G I_p``, ``EI``; inertia ``rho A`` and ``rho (I_p, I, I)``;
  Rayleigh damping ``a M_beam + b K_beam`` as the constant damping matrix of an
  ``ObjectGenericODE2`` (the linearised element matrices; the section's
  ``dampingMatrix`` has no effect on this element in 1.13.6).
* **Beam formulation** (identified from ``ComputeLinearizedSystem`` of one free
  element, exudyn 1.13.6, to machine precision; Simo & Vu-Quoc 1986): two
  nodes, deflection and rotation interpolated linearly, stiffness with one
  Gauss point (reduced shear integration: ``EI/L`` and ``kappa G A L g g^T`` with
  the mid-point shear strain ``g``; axial ``EA/L``, torsion ``G I_p/L``),
  consistent mass of the same linear shape functions for ``rho A`` and for the
  rotary inertia ``rho I`` (``rho I_p`` in torsion).  ``BeamTheory =
  "exudyn-linear"`` of :mod:`mbs_models.beam` is this element.  It converges as
  O(h^2) in bending; on the study mesh the full model's first ten frequencies
  lie 1e-5 (contact-dominated rocking) to 0.9 % (bending, 5.4 kHz) above those
  with the end-load-exact IIE Timoshenko element.
* **Reduced screw** (``ModelOptions.screw = "reduced"``): instead of the beam elements,
  the component-mode reduction ``u = T eta`` of the linear beam
  (:mod:`mbs_models.screw_reduction`) as one ``ObjectGenericODE2`` with constant
  ``M_r, C_r, K_r`` on a ``NodeGenericODE2``; the contacts see it through the rows
  ``n . N(z) T`` of the vectorized gap map, the preload and the actuation act on eta
  as generalised forces (:mod:`mbs_models.exudyn.reduced_screw`, docs/exudyn.md).
* **Torsion and drive** (``ModelOptions.torsion`` or ``drive``; the linear model's DOF):
  the beam screw's node coordinate 4 (the rotation about global z) unlocked, the
  reduced screw with torsion modes in its basis (:mod:`mbs_models.screw_reduction`);
  the lead coupling in the gap map of the vectorized contacts (and of the linear law):
  the rotation about its axis of each body (screw, roller spin = roller coordinate 5,
  nut coordinate 5) changes an approach along n by ``-h n_z phi``
  (:class:`~.kinematics._End`, the helicoid identity of :mod:`mbs_models.drive`); the
  motor's rotor as a one-coordinate node with the coupling and screw lock in one
  ``ObjectGenericODE2`` (:mod:`.drive_train`); a driven nut's mount free about the axis.
  The connectors' exact kinematics cannot carry the lead (the normals have no
  circumferential component): refused.  With torsion the preloaded state is put at
  q = 0 (the whole approach as interference), because the free helical motion would
  otherwise take the preload approach as a 0.05 rad twist.  A driven rotation at
  constant speed on the reduced screw: :func:`driven_rotation` (:mod:`.driven`).
* **Rollers:** ``ObjectRigidBody`` at ``ContactSet.roller_centres_m`` with
  ``design.roller_mass_kg`` and ``design.roller_inertia_kg_m2``.  The carrier and
  ring gear are the four springs of :func:`mbs_models.linear._carrier_springs`
  (orbit, flank direction, rotation about e_r and spin), as one
  ``ObjectConnectorRigidBodySpringDamper`` to ground with the full 6 x 6 matrix
  ``sum k g g^T`` (its linearisation is exact).  Axially elastic rollers
  (``roller_axial = "elastic"``, vectorized Hertz contacts): each roller also a bar of
  its root section with a node per thread group, the linear model's
  (:mod:`.roller_bars`).
* **Nut:** ground, or a rigid body on mounting springs (``RigidBodySpringDamper``,
  ``diag(k_t, k_t, k_t, k_r, k_r, k_r)``), as in the linear model.
* **Added masses:** ``default_added_mass_kg`` split uniformly on the engaged
  thread positions on the screw axis: the share on the node's translations when
  the thread sits on a node, else the consistent ``m N^T N`` of the linear
  interpolation on the two element nodes; all of them, with the Rayleigh
  damping of the screw, in one sparse ``ObjectGenericODE2`` on the screw nodes
  (one object per thread and element made Exudyn's per-step mass-matrix
  assembly and residual measurably slower).
* **End supports:** ``pinned``/``clamped`` as coordinate constraints on the end
  node (rotations: coordinates 3 and 5), ``elastic`` as coordinate springs.
* **Contacts, Hertz law** (``ObjectConnectorCartesianSpringDamper``, one shared
  symbolic user function; data ``stiffness = [k, c, g0]``, ``damping = n``): the
  force acts along the FIXED global normal n (a force following the line between
  the points adds spurious geometric stiffness, measured during development),
  unilateral ``F = <k <g0 + delta>_+^1.5 + c d(delta)/dt>_+``, viscous damping
  only in contact, ``delta = n . (u_a - u_b)``.  Screw side: from the screw flank
  point p (on the cross-section of a node, offset r_s) to the roller; nut side:
  from the roller to the nut (ground or nut body) at q.  Study form: the series
  spring from p to ground.  k from ``ContactSet.screw_coefficient_n_per_m1p5`` etc.
* **Contacts, Hertz law, vectorized** (``user_function="vectorized"``, the fast
  implementation, docs/performance.md): all contacts and the preload loads in
  ONE ``ObjectGenericODE2`` on the node coordinates with a numpy force function,
  ``delta = g0 + G q`` with ``G`` the linearised point kinematics of the linear
  model (and of the linear law below), the same unilateral damped law, and an
  analytic Jacobian ``G^T diag(dF/d delta) G``.  It drops the contacts'
  kinematics of second order in the rotations (~1e-5 rad here: changes of the
  approach ~1e-12 m against ~1e-6 m), together with the geometric stiffness of
  the preload that the exact formulation cancels with its dead loads; its
  linearisation equals the linear model's like the connectors' (~1e-6 on the
  reduced test model).  Per step it costs about what the built-in linear
  springs cost (full model: 1.7 against 11 ms for the connectors with the
  symbolic user function, whose marker and connector evaluations on the beam
  elements dominated).  :meth:`ExudynModel.contact_forces_n` and the energy
  terms then use the same linear kinematics.  ``screw_side_contacts`` etc. repeat
  the generic object's number, as for the linear law.
* **Contacts, linear law** (``contact_law="linear"``, for benchmarks): built-in
  linear springs of the tangent stiffness k_t along n, no user function: one
  ``ObjectGenericODE2`` with the sparse ``sum k_t g g^T`` (damping ``sum c g g^T``)
  on the node coordinates, ``g`` the linearised kinematics (the linear model's),
  and the preload as its constant generalised force.  (The per-connector
  alternative, ``MarkerBodiesRelativeTranslationCoordinate`` with a coordinate
  spring, measures along an axis that rotates with a body: under preload that is
  a follower load, which shifted the rocking mode by 12 % and, with a small
  ``stiffness_scale``, produced negative eigenvalues.)
* **Where the springs attach to the roller.**  Both springs of a thread attach
  to the roller at one material point: the centre ``a = (p + q) / 2`` of the
  roller's profile arc, which lies on the roller axis and on the line of action.
  For rigid bodies this gives the linear model's kinematics exactly (the
  approach along n does not depend on where on the line the spring sits).  In
  the geometrically exact model it also removes a spurious geometric stiffness:
  with the screw-side spring at p and the nut-side spring at q, the preload pair
  ``+-F0 n`` acts on the roller as a strut of length |q - p| and adds
  ``-F0 |q - p|`` per contact to the roller's tilt stiffness.  With the arc centre,
  the contact normal of the crowned roller flank passes through a for any small
  roller rotation, which is the physical kinematics of the arc profile.
* **Preload** (:func:`solve_preload`): dead loads ``F0 n`` at the screw flank
  points (the same markers as the contacts) for every contact, and for a rigid
  nut ``-F0 n`` at the nut points (the preload acts between screw and nut, like
  a preload device, so the nut mount carries none of it).  The beam outside the
  engaged zone is not prestressed, and since every loaded material point
  carries equal and opposite forces at equilibrium, the preload adds no
  geometric stiffness: the tangent stiffness is the linear model's.  (Loads on
  the screw axis instead would leave the contacts' geometric stiffness
  ``-F0 r_s cos(b) / 2`` per contact in tilt uncancelled.)  The static equilibrium
  is solved from zero approach (``g0 = 0``) by interference continuation: first
  with ``g0 = 0.5 delta_expected`` in every contact (non-zero contact stiffness
  at the start), then with ``g0 = 0`` from that state, 4 + 4 Newton steps.  With
  axially restrained screw ends (pinned, clamped) the supports take part of the
  preload, the contacts do not carry ``ContactSet.preload_n`` and the beam is
  prestressed; :class:`PreloadResult` shows by how much.
* **Contact positions inside elements** (lumped contacts at group means between
  nodes, or ``MeshSpec.zone_elements``) are attached inside the element.  Exudyn
  interpolates their position on SE(3) but applies their forces with linear
  shape functions (0.25 % inconsistency measured in exudyn 1.13.6); the linear model with
  ``"exudyn-linear"`` interpolates linearly.  On the reduced test model the
  frequencies still agreed to 3e-6; :attr:`ExudynModel.off_node_contacts` counts
  such contacts.  With the default per-thread mesh and ``lumped_contacts = N``
  such that every group has an odd number of threads (75 threads: N = 1, 3, 5,
  15, 25) every contact sits on a node.
* **Linearisation** (:func:`linearized_modes`): Exudyn's mass matrix and
  ``K = -dRHS/dq`` by central differences of Exudyn's own ODE2 right-hand side,
  with separate steps for translations and rotations, symmetrised; the
  coordinates locked by constraints (all single coordinates fixed to ground)
  are eliminated; ``scipy.linalg.eigh``.  ``mbs.ComputeLinearizedSystem`` is not
  used: it leaves out the loads' Jacobian (so the geometric stiffness of the
  dead preload loads, which cancels the contacts', is missing: f1 of the full
  model came out 0.17 % low, the reduced test model's rocking mode 18 %), and
  its one-sided differences with one relative step for all coordinates split
  mode pairs by ~1e-5 (``method="exudyn"`` adds the loads' Jacobian to it).

Solver settings (measured with exudyn 1.13.6): numerical differentiation with
``minimumCoordinateSize = 1e-4`` (the default 1e-2 biases Hertz tangents by
-2e-5), ``adaptInitialResidual = False`` in the static solver (otherwise false
convergence after the first Hertz overshoot), EigenSparse, solution file off,
generalized-alpha with modified Newton (relative 1e-6, absolute 1e-4).

References: Simo & Vu-Quoc (1986), Comput. Methods Appl. Mech. Eng. 58:79;
Johnson (1985), Contact Mechanics, sec. 4.2; Chung & Hulbert (1993), J. Appl.
Mech. 60:371 (generalized-alpha); Exudyn 1.13.6 documentation.
"""

from __future__ import annotations

from .builder import build_exudyn_model
from .driven import DrivenRotationResult, driven_rotation
from .energy import mechanical_energy_j
from .error_gaps import ErrorGapState, solve_error_gaps
from .linearize import LinearizationMethod, linearized_modes
from .oscillator import build_hertz_oscillator, integrator_frequency_error
from .preload import solve_preload
from .simulate import StopRule, ode2_offset_from_linear, simulate
from .system import (
    CONTACT_LAWS,
    USER_FUNCTION_KINDS,
    ContactLaw,
    UserFunctionKind,
    quiet_console,
    rotation_matrices_rxyz,
)
from .types import (
    Actuation,
    EnergyTerms,
    ExudynModel,
    ExudynModes,
    PreloadResult,
    StepSample,
    TimeResult,
)

__all__ = [
    "CONTACT_LAWS",
    "ErrorGapState",
    "solve_error_gaps",
    "USER_FUNCTION_KINDS",
    "Actuation",
    "ContactLaw",
    "DrivenRotationResult",
    "EnergyTerms",
    "ExudynModel",
    "ExudynModes",
    "LinearizationMethod",
    "PreloadResult",
    "StepSample",
    "StopRule",
    "TimeResult",
    "UserFunctionKind",
    "build_exudyn_model",
    "build_hertz_oscillator",
    "driven_rotation",
    "integrator_frequency_error",
    "linearized_modes",
    "mechanical_energy_j",
    "ode2_offset_from_linear",
    "quiet_console",
    "rotation_matrices_rxyz",
    "simulate",
    "solve_preload",
]
