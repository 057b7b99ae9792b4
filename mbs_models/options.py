"""Modelling options shared by the linear FE model and the Exudyn model.

A :class:`ModelOptions` says *how* a design is modelled: form (study / roller),
beam theory, mesh, end supports, thread stiffness and its scale, added masses,
nut, carrier, contact lumping and damping.  Named, documented combinations are in
:mod:`mbs_models.presets`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal, get_args

from contact_laws import (
    CONTACT_DAMPING_MODELS,
    PHASINGS,
    PRELOAD_ARRANGEMENTS,
    ContactDampingModel,
    Phasing,
    PreloadArrangement,
)

from .beam import BeamTheory
from .checks import check_integer
from .drive import DriveTrain
from .mesh import MeshSpec

#: Lumped contacts per roller and side of the nonlinear runs' default fidelity
#: (docs/performance.md: the first six frequencies within 0.21 % of the per-thread
#: model on the study mesh).  ``None`` would be one contact per thread.
DEFAULT_LUMPED_CONTACTS = 15

#: Normal modes of the reduced screw (``ModelOptions.screw = "reduced"``): the 5
#: rigid-body modes of the free screw and the first two bending pairs (docs/performance.md,
#: convergence study of the reduction size).
DEFAULT_SCREW_MODES = 9
#: Allowed ``ModelOptions.screw_modes`` (at least the free screw's 5 rigid-body modes;
#: far fewer than the beam's coordinates on every mesh in use: 140 to 490).
SCREW_MODES_RANGE = (5, 100)

Form = Literal["study", "roller"]
ScrewKind = Literal["beam", "reduced"]
SCREW_KINDS: tuple[str, ...] = ("beam", "reduced")
SupportKind = Literal["free", "pinned", "clamped", "elastic"]
NutKind = Literal["ground", "rigid", "elastic"]
NUT_KINDS: tuple[str, ...] = get_args(NutKind)
#: Where the calibrated compliance lives (``ModelOptions.compliance``).
Compliance = Literal["in-hertz", "series"]
COMPLIANCES: tuple[str, ...] = get_args(Compliance)
#: How the rig's moving mass is attached to the screw end (``ModelOptions.rig_coupling``).
RigCoupling = Literal["axial", "rigid"]
RIG_COUPLINGS: tuple[str, ...] = get_args(RigCoupling)
#: The thread springs (``ModelOptions.spring_model``).
SpringModel = Literal["flank", "study-literal"]
SPRING_MODELS: tuple[str, ...] = get_args(SpringModel)
#: Where the supports of screw and nut come from (``ModelOptions.supports``).
SupportSource = Literal["options", "design"]
SUPPORT_SOURCES: tuple[str, ...] = get_args(SupportSource)
#: How the Exudyn model reaches its preloaded state (``ModelOptions.preload_state``).
PreloadState = Literal["rigid-body", "assembled"]
PRELOAD_STATES: tuple[str, ...] = get_args(PreloadState)
#: The tooth and ring springs of a model (``ModelOptions.tooth``): the design's choice, or
#: a preset's that overrides it.
ToothChoice = Literal["design", "off", "closed-form"]
TOOTH_CHOICES: tuple[str, ...] = get_args(ToothChoice)
#: The rollers' axial body (``ModelOptions.roller_axial``).
RollerAxial = Literal["rigid", "elastic"]
ROLLER_AXIAL_CHOICES: tuple[str, ...] = get_args(RollerAxial)
#: Axial bar elements of an elastic nut.
NUT_BAR_ELEMENTS = 13


@dataclass(frozen=True)
class EndSupport:
    """Support of one screw end.

    ``free``: nothing; ``pinned``: lateral and axial displacements fixed,
    rotations free; ``clamped``: all five DOF fixed; ``elastic``: springs to
    ground with the given stiffnesses (0 = free in that direction).
    """

    kind: SupportKind = "free"
    lateral_stiffness_n_per_m: float = 0.0
    axial_stiffness_n_per_m: float = 0.0
    rotational_stiffness_n_m_per_rad: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("free", "pinned", "clamped", "elastic"):
            raise ValueError(f"support kind must be free, pinned, clamped or elastic, got {self.kind!r}")
        for name in ("lateral_stiffness_n_per_m", "axial_stiffness_n_per_m", "rotational_stiffness_n_m_per_rad"):
            value = getattr(self, name)
            if not (value >= 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} must be finite and >= 0, got {value}")

    @property
    def dof_stiffnesses(self) -> tuple[float, float, float, float, float]:
        """Spring stiffness on the end node's ``ux, uy, uz, rx, ry`` (``elastic`` only; else 0)."""
        if self.kind != "elastic":
            return (0.0, 0.0, 0.0, 0.0, 0.0)
        kl, ka, kr = self.lateral_stiffness_n_per_m, self.axial_stiffness_n_per_m, self.rotational_stiffness_n_m_per_rad
        return (kl, kl, ka, kr, kr)

    @property
    def fixed_dofs(self) -> tuple[int, ...]:
        """Local node DOF (0..4 = ux, uy, uz, rx, ry) fixed by this support."""
        return {"free": (), "elastic": (), "pinned": (0, 1, 2), "clamped": (0, 1, 2, 3, 4)}[self.kind]


@dataclass(frozen=True)
class DampingSpec:
    """Damping of the dynamic models (all exposed; the presets' defaults and their reasoning in ``docs/frf.md``).

    Attributes
    ----------
    rayleigh_mass_per_s, rayleigh_stiffness_s : float
        Structural Rayleigh damping ``C = a M + b K_beam`` of the screw.
    contact_damping_ratio : float
        Viscous damping of each contact spring, ``c = 2 zeta sqrt(k_t m_ref)``
        expressed through a target ratio at ``contact_reference_hz``:
        ``c = 2 zeta k_t / (2 pi f_ref)`` (stiffness-proportional at f_ref).
    contact_reference_hz : float
    contact_damping_model : {"viscous", "hunt-crossley"}
        How the contact damping acts in the nonlinear models
        (:class:`contact_laws.ContactLawSet`): ``viscous``, ``<k delta^1.5 + c
        delta'>_+`` in contact (the force jumps to ``c delta'`` when a contact
        closes again), or ``hunt-crossley``, ``<k delta^1.5 (1 + c delta' / F0)>_+``
        (the force vanishes continuously at delta = 0).  Both have the same
        small-amplitude damping ``c`` at the preload, so the linear models do not
        depend on this choice; docs/harmonic_balance.md ("The contact damping
        law") measures how much it moves the nonlinear answers (the 300 N axial
        peak +1.9 %, nothing without contact loss).
    """

    rayleigh_mass_per_s: float = 0.0
    rayleigh_stiffness_s: float = 0.0
    contact_damping_ratio: float = 0.0
    contact_reference_hz: float = 500.0
    contact_damping_model: ContactDampingModel = "viscous"

    def __post_init__(self) -> None:
        for name in ("rayleigh_mass_per_s", "rayleigh_stiffness_s", "contact_damping_ratio"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"damping.{name} = {value!r} is out of range; allowed [0, inf)")
        if not (math.isfinite(self.contact_reference_hz) and self.contact_reference_hz > 0.0):
            raise ValueError(f"damping.contact_reference_hz = {self.contact_reference_hz!r} is out of range; allowed (0, inf) Hz")
        if self.contact_damping_model not in CONTACT_DAMPING_MODELS:
            raise ValueError(
                f"damping.contact_damping_model = {self.contact_damping_model!r} is unknown; allowed {', '.join(CONTACT_DAMPING_MODELS)}"
            )

    def contact_damping_n_s_per_m(self, tangent_stiffness_n_per_m: float) -> float:
        """Viscous coefficient of a contact of tangent stiffness k_t [N s/m]."""
        return 2.0 * self.contact_damping_ratio * tangent_stiffness_n_per_m / (2.0 * math.pi * self.contact_reference_hz)


@dataclass(frozen=True)
class ModelOptions:
    """How a design is modelled.

    Attributes
    ----------
    form : {"study", "roller"}
        ``study``: the study's model, rollers and nut as masses lumped on the
        engaged screw nodes and one series (screw + nut side) spring per thread
        to ground.  ``roller``: each roller a rigid body with separate screw-side
        and nut-side contacts (the Exudyn model's topology).
    beam_theory : {"timoshenko", "euler-bernoulli", "exudyn-linear"}
        ``exudyn-linear`` is the linearised element of Exudyn's
        ``ObjectBeamGeometricallyExact`` (:mod:`mbs_models.beam`).
    mesh : MeshSpec
    left_end, right_end : EndSupport
        Supports at z = 0 and z = L_s.
    thread_stiffness_n_per_m : float or None
        User-given series tangent stiffness per thread (normal direction);
        ``None`` = exact Hertz at the design's preload.  In the roller form the
        screw/nut split keeps the Hertz ratio.
    stiffness_scale : float
        Factor on every contact's tangent stiffness (an effective stiffness of the
        support path; 1 = pure Hertz).  For the nonlinear law it scales the Hertz
        coefficient by ``stiffness_scale**1.5`` so that the tangent at the preload
        scales by ``stiffness_scale``.
    added_mass_kg : float or None
        Translational mass lumped uniformly on the engaged screw nodes.  ``None``:
        what the study lumps there and the form does not model as a body --
        rollers plus nut in the study form; the nut in the roller form with a
        grounded nut (as the study does); nothing with a rigid-body nut.
    extra_mass_kg : float
        Further mass lumped on the engaged nodes on top of ``added_mass_kg`` (an
        effective added mass of attached hardware; a calibration scalar).
    nut : {"ground", "rigid", "elastic"}
        ``ground``: the nut is ground and (as in the study) its mass is lumped on
        the screw; ``rigid``: a rigid body (mass and rotary inertia of the tube
        r_n .. r_n,o) on the nut side of the contacts, on mounting springs
        (study form: the series springs act between the screw flank points and
        the nut); ``elastic``: the same body with an elastic axial displacement
        field (an axial bar of ``NUT_BAR_ELEMENTS`` linear elements, E pi
        (r_n,o^2 - r_n^2)), held axially at its supported face (the face at the
        loaded end for ``design.loading = "same-side"``, else the other one) by
        the housing; linear model only.
    nut_mount_stiffness_n_per_m, nut_mount_rotational_stiffness_n_m_per_rad : float
        Mounting springs of a rigid or elastic nut (three directions / three
        rotations, at the nut centre).
    nut_housing_axial_stiffness_n_per_m : float or None
        Axial stiffness of the housing that holds the nut (rigid nut: at its
        centre; elastic nut: at its supported face); ``None`` =
        ``nut_mount_stiffness_n_per_m``.
    nut_mount_spin_stiffness_n_m_per_rad : float or None
        Rotational stiffness of the mount about the screw axis (the nut's
        anti-rotation); ``None`` = ``nut_mount_rotational_stiffness_n_m_per_rad``.
    carrier_stiffness_n_per_m, carrier_rotational_stiffness_n_m_per_rad : float
        Planetary frame and ring gear: springs that hold each roller in the
        directions where the threads give no stiffness (orbit, the flank direction
        in the axial plane -- only with a single flank; opposed flanks hold it --,
        spin, and rotation about the radial axis).
    phasing : {"off", "helical"}
        Axial positions of the contacts (:func:`contact_laws.contact_layout`):
        ``off`` (every roller at the same positions, the study's model) or
        ``helical`` (shifted with the roller azimuth by the screw's multi-start
        helix).  Contacts then lie between the study mesh's nodes.
    preload_arrangement : {"single-flank", "opposed-flanks"}
        ``single-flank``: one loaded flank per thread, preloaded by a dead load
        (today's model: the contacts soften and separate at large amplitude);
        ``opposed-flanks``: a second unilateral contact on the opposite flank of
        every contact (normal mirrored in z), both carrying the preload against
        each other, no net external preload (docs/model.md: small-amplitude
        stiffness doubled, a weakly softening pair that stiffens once a flank
        opens).
    compliance : {"in-hertz", "series"}
        Where the calibrated compliance (``stiffness_scale < 1``) lives:
        ``in-hertz`` (the Hertz law itself is softened: coefficient times
        kappa^1.5, preload approach times 1/kappa), or ``series``: the physical
        Hertz contact (scale 1) in series with a linear spring ``k_L = kappa k_H /
        (1 - kappa)`` (housing, nut body, rig) -- the same tangent stiffness at the
        preload, so the same linear model, but a different amplitude dependence.
    rig_mass_kg : float
        Mass of the rig parts on the screw's axial path (exciter armature, force
        sensor, preload device), a rigid mass at the screw end z = 0.
    rig_coupling : {"axial", "rigid"}
        ``axial``: coupled axially only (a stinger: axially stiff, laterally
        compliant); ``rigid``: rigidly fixed to the screw end, with its lateral
        mass and the rotary inertia ``m k^2`` of ``rig_radius_of_gyration_m``.
    rig_radius_of_gyration_m : float
        Radius of gyration of the rig mass about a transverse axis through the
        screw end (``rigid`` coupling).
    spring_model : {"flank", "study-literal"}
        ``flank``: the thread springs of :mod:`mbs_models.contacts` (along the
        contact normals at the flank points).  ``study-literal``: the study's text
        read literally -- at every engaged thread node ONE spring of the study's
        K_H (its own formula, :func:`contact_laws.study_deflection_m`, secant
        F / delta, screw and nut sides in series, times ``stiffness_scale``),
        acting axially and in both lateral directions on the screw axis; study
        form only, linear model only.
    lumped_contacts : int or None
        ``None`` = one contact per engaged thread (11 x 75 per side); ``N`` = the
        threads of each roller lumped into N springs per side.
    damping : DampingSpec
    bare : bool
        The bare screw: no thread springs, no added masses, no rollers, free ends
        (a verification case).
    screw : {"beam", "reduced"}
        Representation of the screw in the Exudyn model: ``beam``, the geometrically
        exact beam elements (the reference), or ``reduced``, the linear beam of
        ``beam_theory`` on ``mesh`` (with the added masses, supports and Rayleigh
        damping) reduced by component-mode synthesis to ``screw_modes`` normal modes
        plus static correction modes, as one ``ObjectGenericODE2`` on its modal
        coordinates (:mod:`mbs_models.screw_reduction`, docs/exudyn.md).  The linear
        FE model is always the full beam.
    screw_modes : int
        Normal modes of the reduced screw (including its rigid-body modes), in
        :data:`SCREW_MODES_RANGE`; ignored for ``screw = "beam"``.
    tooth : {"design", "off", "closed-form"}
        The tooth and ring springs in series with every contact
        (:func:`mbs_models.tooth_springs.tooth_springs`): ``design`` follows
        ``design.tooth_compliance``; ``off`` or ``closed-form`` is a preset's own
        choice (a design file that says otherwise is refused by the commands).
    supports : {"options", "design"}
        ``options``: the supports are the fields above (``left_end``, ``right_end``,
        the nut's mount and housing), the presets' own choice; ``design``: the
        design's support stiffnesses (:func:`mbs_models.supports.resolve_supports`):
        the screw's thrust bearing at z = 0 as an elastic end support, the far end
        free, the nut as a rigid body (unless elastic) on the housing's axial,
        radial and tilt springs.  Every model (linear, Exudyn, harmonic balance)
        resolves it the same way when it is built.
    support_overrides : tuple of (str, float)
        Design support fields (``screw_bearing_*``, ``nut_housing_*``) that a preset
        identified, replacing the design's values when ``supports = "design"``; the
        preset lists them in its ``fitted_parameters``.
    preload_state : {"rigid-body", "assembled"}
        How the Exudyn model reaches its preloaded state (the linear model and the harmonic
        balance are always at the assembled state: every contact at its share's approach, the
        supports unloaded).  ``rigid-body`` (default, the Exudyn model as it was): the dead
        preload is applied and solved, a single flank reaching its approach by a rigid axial
        translation of screw and rollers (interference only for a non-uniform share's
        offsets).  Where the supports form a load path in parallel with the threads (the
        screw's bearing and the nut's housing of ``supports = "design"``) part of the preload
        then goes through them: 18 % lighter contacts on the ``physical`` preset.
        ``assembled``: the whole approach as interference, so the preloaded state is q = 0
        with the share's contact forces and the supports unloaded, as in the linear model and
        the harmonic balance (the ``physical`` preset's choice; opposed flanks and torsion
        always use it).  Without such a loop both give the same contact forces and tangent.
    torsion : bool
        The screw's torsion as a degree of freedom (one rotation about the axis per
        node, ``G I_p``), coupled to the threads through the leads
        (:mod:`mbs_models.drive`, ``docs/actuator.md``); linear model only.  False
        (default): torsion locked, today's model exactly.
    drive : DriveTrain or None
        The motor, its coupling and the driven member (:class:`mbs_models.drive.DriveTrain`);
        implies ``torsion``.  None (default): no motor.
    roller_axial : {"rigid", "elastic"}
        The rollers' axial body (roller form; :mod:`mbs_models.roller_bars`).  ``rigid``
        (default, the model as it was): each roller one rigid body.  ``elastic``: each roller
        also an axial bar of its root section with a node per thread group, so the screw side
        and the nut side of a thread can carry different loads, the roller stretching between
        them: the three-body share's rollers, and the only rollers on which the harmonic
        balance and the Exudyn model take ``load_share = "three-body"`` without errors (its
        preloaded state is then an equilibrium of the model's own bodies).  Linear model,
        harmonic balance and the Exudyn model with the vectorized Hertz contacts
        (:mod:`mbs_models.exudyn.roller_bars`).
    """

    form: Form = "study"
    beam_theory: BeamTheory = "timoshenko"
    mesh: MeshSpec = field(default_factory=MeshSpec)
    left_end: EndSupport = field(default_factory=EndSupport)
    right_end: EndSupport = field(default_factory=EndSupport)
    thread_stiffness_n_per_m: float | None = None
    stiffness_scale: float = 1.0
    added_mass_kg: float | None = None
    extra_mass_kg: float = 0.0
    nut: NutKind = "ground"
    nut_mount_stiffness_n_per_m: float = 1.0e9
    nut_mount_rotational_stiffness_n_m_per_rad: float = 1.0e6
    carrier_stiffness_n_per_m: float = 1.0e9
    carrier_rotational_stiffness_n_m_per_rad: float = 1.0e5
    nut_housing_axial_stiffness_n_per_m: float | None = None
    nut_mount_spin_stiffness_n_m_per_rad: float | None = None
    phasing: Phasing = "off"
    preload_arrangement: PreloadArrangement = "single-flank"
    compliance: Compliance = "in-hertz"
    rig_mass_kg: float = 0.0
    rig_coupling: RigCoupling = "axial"
    rig_radius_of_gyration_m: float = 0.0
    spring_model: SpringModel = "flank"
    lumped_contacts: int | None = None
    damping: DampingSpec = field(default_factory=DampingSpec)
    bare: bool = False
    screw: ScrewKind = "beam"
    screw_modes: int = DEFAULT_SCREW_MODES
    tooth: ToothChoice = "design"
    supports: SupportSource = "options"
    support_overrides: tuple[tuple[str, float], ...] = ()
    preload_state: PreloadState = "rigid-body"
    torsion: bool = False
    drive: DriveTrain | None = None
    roller_axial: RollerAxial = "rigid"

    def __post_init__(self) -> None:
        if self.form not in ("study", "roller"):
            raise ValueError(f"form must be 'study' or 'roller', got {self.form!r}")
        if self.beam_theory not in get_args(BeamTheory):
            raise ValueError(f"beam_theory must be one of {get_args(BeamTheory)}, got {self.beam_theory!r}")
        if self.nut not in NUT_KINDS:
            raise ValueError(f"nut = {self.nut!r} is unknown; allowed {', '.join(NUT_KINDS)}")
        for name, allowed in (
            ("phasing", PHASINGS),
            ("preload_arrangement", PRELOAD_ARRANGEMENTS),
            ("compliance", COMPLIANCES),
            ("rig_coupling", RIG_COUPLINGS),
            ("spring_model", SPRING_MODELS),
            ("supports", SUPPORT_SOURCES),
            ("preload_state", PRELOAD_STATES),
            ("tooth", TOOTH_CHOICES),
            ("roller_axial", ROLLER_AXIAL_CHOICES),
        ):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} = {getattr(self, name)!r} is unknown; allowed {', '.join(allowed)}")
        if self.compliance == "series" and not self.stiffness_scale < 1.0:
            raise ValueError(
                f"compliance = 'series' needs stiffness_scale < 1 (a linear spring in series with the "
                f"physical Hertz contact), got {self.stiffness_scale!r}; allowed (0, 1)"
            )
        if self.roller_axial == "elastic" and self.form != "roller":
            raise ValueError("roller_axial = 'elastic' (--roller-axial elastic) needs the rollers as bodies; "
                             "allowed form: roller (--form roller)")
        if self.spring_model == "study-literal" and self.form != "study":
            raise ValueError("spring_model = 'study-literal' is a study-form model; allowed form: study")
        for name in ("rig_mass_kg", "rig_radius_of_gyration_m"):
            value = getattr(self, name)
            if not (value >= 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} = {value!r} is out of range; allowed [0, inf)")
        if self.nut_mount_spin_stiffness_n_m_per_rad is not None and not (
            self.nut_mount_spin_stiffness_n_m_per_rad > 0.0 and math.isfinite(self.nut_mount_spin_stiffness_n_m_per_rad)
        ):
            raise ValueError(
                f"nut_mount_spin_stiffness_n_m_per_rad = {self.nut_mount_spin_stiffness_n_m_per_rad!r} is out of "
                "range; allowed (0, inf) N m/rad or None"
            )
        if self.nut_housing_axial_stiffness_n_per_m is not None and not (
            self.nut_housing_axial_stiffness_n_per_m > 0.0 and math.isfinite(self.nut_housing_axial_stiffness_n_per_m)
        ):
            raise ValueError(
                f"nut_housing_axial_stiffness_n_per_m = {self.nut_housing_axial_stiffness_n_per_m!r} is out of range; "
                "allowed (0, inf) N/m or None"
            )
        if self.thread_stiffness_n_per_m is not None and not (
            self.thread_stiffness_n_per_m > 0.0 and math.isfinite(self.thread_stiffness_n_per_m)
        ):
            # no floor here (the CLI's --thread-stiffness and the design files have one,
            # mbs_models.parameter_ranges.MIN_THREAD_STIFFNESS_N_PER_M): limit studies such as a
            # free rod use 1e-30 N/m, and a contact mode below the model's resolution becomes one
            # of its counted rigid-body motions (labels.rigid_body_modes), not a wrong frequency
            raise ValueError(f"thread_stiffness_n_per_m = {self.thread_stiffness_n_per_m!r} is out of range; "
                             "allowed (0, inf) N/m or None")
        if not (self.stiffness_scale > 0.0 and math.isfinite(self.stiffness_scale)):
            raise ValueError(f"stiffness_scale must be > 0, got {self.stiffness_scale}")
        if self.added_mass_kg is not None and not (self.added_mass_kg >= 0.0):
            raise ValueError(f"added_mass_kg must be >= 0, got {self.added_mass_kg}")
        if not (self.extra_mass_kg >= 0.0 and math.isfinite(self.extra_mass_kg)):
            raise ValueError(f"extra_mass_kg must be >= 0, got {self.extra_mass_kg}")
        if self.lumped_contacts is not None and (not isinstance(self.lumped_contacts, int) or self.lumped_contacts < 1):
            raise ValueError(f"lumped_contacts must be None or an integer >= 1, got {self.lumped_contacts!r}")
        if self.screw not in SCREW_KINDS:
            raise ValueError(f"screw = {self.screw!r} is unknown; allowed {', '.join(SCREW_KINDS)}")
        check_integer("screw_modes", self.screw_modes, *SCREW_MODES_RANGE)
        if not isinstance(self.torsion, bool):
            raise ValueError(f"torsion must be True or False, got {self.torsion!r}")
        if self.drive is not None and not isinstance(self.drive, DriveTrain):
            raise ValueError(f"drive must be a DriveTrain or None, got {type(self.drive).__name__}")
        if self.has_torsion and self.spring_model == "study-literal":
            raise ValueError("torsion and drive need spring_model = 'flank' (the study-literal springs act on the "
                             "screw axis, where the lead has no lever); allowed spring_model: flank")
        for name in (
            "nut_mount_stiffness_n_per_m",
            "nut_mount_rotational_stiffness_n_m_per_rad",
            "carrier_stiffness_n_per_m",
            "carrier_rotational_stiffness_n_m_per_rad",
        ):
            if not (getattr(self, name) > 0.0):
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")

    @property
    def has_torsion(self) -> bool:
        """The screw's torsion is a degree of freedom (``torsion`` or a ``drive``)."""
        return self.torsion or self.drive is not None

    @property
    def mount_spin_stiffness_n_m_per_rad(self) -> float:
        """Rotational stiffness of the nut's mount about the screw axis [N m/rad]."""
        value = self.nut_mount_spin_stiffness_n_m_per_rad
        return self.nut_mount_rotational_stiffness_n_m_per_rad if value is None else value

    @property
    def housing_axial_stiffness_n_per_m(self) -> float:
        """Axial stiffness of the nut's housing [N/m] (``nut_housing_axial_stiffness_n_per_m``
        or the mount stiffness)."""
        value = self.nut_housing_axial_stiffness_n_per_m
        return self.nut_mount_stiffness_n_per_m if value is None else value

    def as_bare(self) -> "ModelOptions":
        """The bare-screw variant: study form, no springs or masses, free ends."""
        return replace(self, bare=True, form="study", left_end=EndSupport(), right_end=EndSupport(), roller_axial="rigid")

    def at_contact_fidelity(self, lumped_contacts: int | None) -> "ModelOptions":
        """Copy with ``lumped_contacts`` and the mesh that fidelity needs.

        The one place of the rule: ``N`` lumped contacts get the zone mesh with
        nodes at the lumped contact positions (``MeshSpec(zone_groups=N)``), so
        that every contact sits on a node (the Exudyn model's markers inside
        elements are interpolated inconsistently, docs/performance.md); per-thread
        contacts (``None``) get the study's per-thread zone mesh.  The mesh's
        coarse elements are kept.
        """
        mesh = replace(self.mesh, zone_groups=lumped_contacts, zone_elements=None)
        return replace(self, lumped_contacts=lumped_contacts, mesh=mesh)

    def with_(self, **changes: object) -> "ModelOptions":
        """Copy with changes (``dataclasses.replace``)."""
        return replace(self, **changes)  # type: ignore[arg-type]
