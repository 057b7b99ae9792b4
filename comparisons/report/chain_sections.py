"""The report's stiffness-chain section: the axial path's links with and without the
closed-form teeth, the three-body load share beside the two-bar one, and the ``physical``
preset's f1 / f2 against the study's experiment (docs/stiffness_chain.md).

The section also sets the chain against the linear FE model's static axial response at both
loadings, the default chain and the chain with the FE's physics
(:data:`mbs_models.stiffness_chain.FE_GEOMETRY`; docs/stiffness_chain.md).

:func:`compute_chain` returns the typed :class:`ChainReport` (about a second: one
eigen-solution and two FE static solves); :func:`chain_section` writes ``stiffness_chain.json`` and
``stiffness_chain.png`` and returns the Markdown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from contact_laws.chain import StiffnessChain
from mbs_models.load_share import ThreadShare, thread_load_share
from mbs_models.parameter_ranges import ParameterError
from mbs_models.parameters import PRSADesign
from mbs_models.presets import PHYSICAL_IDENTIFIED_UNAVAILABLE, STUDY_EXPERIMENT_HZ, get_preset, swing_and_axial_hz
from mbs_models.stiffness_chain import FE_GEOMETRY, fe_static_axial_stiffness_n_per_m, stiffness_chain

from comparisons.output.tables import fixed, markdown_table, number, percent, yes_no

#: The preset without fitted scalars whose f1 / f2 the section sets against the experiment.
PHYSICAL_PRESET = "physical"


@dataclass(frozen=True)
class FECheck:
    """The chain's zone against the linear FE model's static axial response at one loading
    (:func:`mbs_models.stiffness_chain.fe_static_axial_stiffness_n_per_m`) [N/m]: the default
    chain, and the chain with the FE's physics (:data:`mbs_models.stiffness_chain.FE_GEOMETRY`)."""

    loading: str
    chain_default_n_per_m: float
    chain_fe_geometry_n_per_m: float
    linear_fe_n_per_m: float

    def to_dict(self) -> dict[str, Any]:
        return {"loading": self.loading, "chain_default_zone_n_per_um": self.chain_default_n_per_m * 1e-6,
                "chain_fe_geometry_zone_n_per_um": self.chain_fe_geometry_n_per_m * 1e-6,
                "linear_fe_n_per_um": self.linear_fe_n_per_m * 1e-6,
                "fe_geometry_vs_fe": self.chain_fe_geometry_n_per_m / self.linear_fe_n_per_m - 1.0}


@dataclass(frozen=True, eq=False)
class ChainReport:
    """The stiffness chain of a design at its preload, typed (SI units).

    Attributes
    ----------
    chain : StiffnessChain
        :func:`mbs_models.stiffness_chain.stiffness_chain` of the design (its own
        ``tooth_compliance``) at ``design.axial_preload_n``.
    closed_form_chain : StiffnessChain
        The same with ``tooth_compliance = "closed-form"``.
    two_bar, three_body : ThreadShare or None
        :func:`mbs_models.load_share.thread_load_share` with ``load_share = "elastic"``
        (the two-bar model; None when the design's errors refuse it, ``two_bar_note``
        says why) and ``"three-body"``.
    physical_hz : tuple of float or None
        (f1, f2) of the ``physical`` preset (:func:`mbs_models.presets.swing_and_axial_hz`);
        None when the model has no swing or no axial mode (``physical_note``).
    """

    design: PRSADesign
    chain: StiffnessChain
    closed_form_chain: StiffnessChain
    two_bar: ThreadShare | None
    three_body: ThreadShare
    physical_hz: tuple[float, float] | None
    two_bar_note: str | None = None
    physical_note: str | None = None
    fe_check: tuple[FECheck, ...] = ()
    fe_note: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """``stiffness_chain.json`` (stiffnesses in N/µm)."""

        def share(s: ThreadShare | None) -> dict[str, Any] | None:
            if s is None:
                return None
            return {"screw_side_max_to_mean": s.screw_side_load_ratio_max_to_mean,
                    "nut_side_max_to_mean": s.nut_side_load_ratio_max_to_mean,
                    "screw_side_normal_loads_n": [float(q) for q in s.screw_side_normal_loads_n],
                    "nut_side_normal_loads_n": [float(q) for q in s.nut_side_normal_loads_n]}

        f = self.physical_hz
        return {
            "axial_load_n": self.chain.axial_load_n,
            "design_tooth_compliance": self.design.tooth_compliance,
            "chain": self.chain.to_dict(),
            "closed_form_teeth_chain": self.closed_form_chain.to_dict(),
            "load_share": {"loading": self.design.loading, "two_bar": share(self.two_bar), "two_bar_note": self.two_bar_note,
                           "three_body": share(self.three_body)},
            "physical_preset": {
                "preset": PHYSICAL_PRESET,
                "f1_hz": None if f is None else f[0], "f2_hz": None if f is None else f[1],
                "study_experiment_hz": list(STUDY_EXPERIMENT_HZ),
                "f1_vs_experiment": None if f is None else f[0] / STUDY_EXPERIMENT_HZ[0] - 1.0,
                "f2_vs_experiment": None if f is None else f[1] / STUDY_EXPERIMENT_HZ[1] - 1.0,
                "note": self.physical_note,
            },
            "physical_identified": PHYSICAL_IDENTIFIED_UNAVAILABLE,
            "against_linear_fe": {"fe_geometry_options": {k: (None if isinstance(v, float) and math.isinf(v) else v)
                                                          for k, v in FE_GEOMETRY.items()},
                                  "rigid_rollers": True,
                                  "rows": [row.to_dict() for row in self.fe_check], "note": self.fe_note},
        }


def compute_chain(design: PRSADesign) -> ChainReport:
    """The chain, the shares and the physical preset's modes of ``design`` (module docstring)."""
    load = design.axial_preload_n
    chain = stiffness_chain(design, load)
    closed = stiffness_chain(replace(design, tooth_compliance="closed-form"), load)
    three = thread_load_share(replace(design, load_share="three-body"), load)
    two, two_note = None, None
    try:
        two = thread_load_share(replace(design, load_share="elastic"), load)
    except ParameterError as exc:  # the design's manufacturing errors: no per-contact gaps in the two-bar model
        two_note = str(exc)
    physical, physical_note = None, None
    try:
        physical = swing_and_axial_hz(design, get_preset(PHYSICAL_PRESET).options)
    except RuntimeError as exc:
        physical_note = str(exc)
    fe_check, fe_note = _fe_check(design, load)
    return ChainReport(design, chain, closed, two, three, physical, two_note, physical_note, fe_check, fe_note)


def _fe_check(design: PRSADesign, load: float) -> tuple[tuple[FECheck, ...], str | None]:
    """The chain against the linear FE model at both loadings (about 0.4 s per FE solve)."""
    rows = []
    try:
        for loading in ("same-side", "opposite-side"):
            loaded = replace(design, loading=loading)
            rows.append(FECheck(loading, stiffness_chain(loaded, load).zone_n_per_m,
                                stiffness_chain(loaded, load, **FE_GEOMETRY).zone_n_per_m,  # type: ignore[arg-type]
                                fe_static_axial_stiffness_n_per_m(design, load, loading)))
    except (ValueError, ParameterError) as exc:  # e.g. a nut too short for its contacts on the line of action
        return tuple(rows), str(exc)
    return tuple(rows), None


def _n_per_um(k: float) -> str:
    """A stiffness [N/m] in N/µm: 5 significant digits, whole numbers from 10^4 N/µm on."""
    if math.isinf(k):
        return "rigid"
    return f"{k * 1e-6:.0f}" if k * 1e-6 >= 1e4 else number(k * 1e-6, 5)


def plot_chain(report: ChainReport, path: Any) -> Any:
    """The links and the totals of both chains as horizontal bars on a log axis."""
    import matplotlib.pyplot as plt
    import numpy as np

    from comparisons.output.figures import save_figure

    chains = ((report.chain, f"teeth {report.design.tooth_compliance} (the design)"),
              (report.closed_form_chain, "closed-form teeth"))
    names = [link.name for link in report.chain.links] + ["zone (solved three-body)", "catalogue series sum of the zone",
                                                          "total"]
    y = np.arange(len(names))[::-1].astype(float)
    fig, ax = plt.subplots(figsize=(8.5, 5.2))
    height = 0.38
    values = [[link.stiffness_n_per_m * 1e-6 for link in chain.links]
              + [chain.zone_n_per_m * 1e-6, chain.catalogue_zone_n_per_m * 1e-6, chain.total_n_per_m * 1e-6]
              for chain, _ in chains]
    left = 10.0 ** math.floor(math.log10(0.8 * min(v for row in values for v in row if math.isfinite(v))))
    for k, ((_, label), row) in enumerate(zip(chains, values)):
        offset = (0.5 - k) * height
        ax.barh(y + offset, [v if math.isfinite(v) else np.nan for v in row], height=height, color=f"C{k}", label=label)
        for yy, v in zip(y + offset, row):
            if not math.isfinite(v):
                ax.text(left, yy, " rigid (off)", va="center", fontsize=7, color=f"C{k}")
    series = [link.in_series for link in report.chain.links] + [False, False, False]
    ax.set_yticks(y)
    ax.set_yticklabels([n + (" (in series)" if s else "") for n, s in zip(names, series)], fontsize=8)
    ax.axhline(y[len(report.chain.links) - 1] - 0.5, color="0.5", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlim(left=left)
    ax.set_xlabel("axial stiffness [N/µm]")
    ax.set_title(f"stiffness chain at {number(report.chain.axial_load_n)} N (links above the line, totals below)", fontsize=10)
    ax.grid(True, axis="x", which="both", alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


def _fe_text(r: ChainReport) -> str:
    """The chain's zone against the linear FE model (docs/stiffness_chain.md)."""
    rows = [[row.loading, fixed(1e-6 * row.chain_default_n_per_m, 1), fixed(1e-6 * row.chain_fe_geometry_n_per_m, 1),
             fixed(1e-6 * row.linear_fe_n_per_m, 1), percent(row.chain_fe_geometry_n_per_m / row.linear_fe_n_per_m - 1.0, 2)]
            for row in r.fe_check]
    text = (f"**Against the linear FE model** at {number(r.chain.axial_load_n)} N: the FE (roller form, elastic nut held "
            "at its face, contacts linearised at the three-body share) has physics the default zone lacks: the nut body "
            "to its held face, the nut-side contacts on the line of action 2 r_r tan β along the nut, the rollers' "
            "rocking in their axial plane (its carrier does not hold it), and rigid rollers. The chain with those "
            "options (`nut_held_at = \"face\"`, `nut_contacts = \"line-of-action\"`, `roller_rocking = \"free\"`, "
            "rigid rollers; `mbs_models.stiffness_chain.FE_GEOMETRY`) against the FE's static axial response:\n\n")
    if rows:
        text += markdown_table(["loading", "chain zone, default [N/µm]", "chain zone, FE options [N/µm]",
                                "linear FE [N/µm]", "FE options vs FE"], rows)
    if r.fe_note:
        text += ("\n\n" if rows else "") + f"The FE check could not be completed: {r.fe_note}."
    return text


def chain_section(data: Any, files: Any) -> str:
    """The stiffness-chain section (module docstring)."""
    r: ChainReport = data.chain
    files.json("stiffness_chain.json", "the stiffness chain with the design's and closed-form teeth, the two-bar and "
               "three-body shares, the physical preset's f1 / f2 (N/µm, Hz)", r.to_dict())
    plot_chain(r, files.path("stiffness_chain.png"))
    own = r.design.tooth_compliance
    rows = [[f"`{a.name}`", yes_no(a.load_dependent), yes_no(a.in_series), _n_per_um(a.stiffness_n_per_m),
             _n_per_um(b.stiffness_n_per_m)] for a, b in zip(r.chain.links, r.closed_form_chain.links)]
    rows += [
        ["**zone (solved three-body)**", "", "", f"**{_n_per_um(r.chain.zone_n_per_m)}**",
         f"**{_n_per_um(r.closed_form_chain.zone_n_per_m)}**"],
        ["catalogue series sum of the zone's links", "", "", _n_per_um(r.chain.catalogue_zone_n_per_m),
         _n_per_um(r.closed_form_chain.catalogue_zone_n_per_m)],
        ["**total** (zone in series with the series links)", "", "", f"**{_n_per_um(r.chain.total_n_per_m)}**",
         f"**{_n_per_um(r.closed_form_chain.total_n_per_m)}**"],
    ]
    c = r.chain
    ratio = c.zone_n_per_m / c.catalogue_zone_n_per_m
    share_rows = []
    if r.two_bar is not None:
        share_rows.append(["two-bar (`elastic`)", number(r.two_bar.screw_side_load_ratio_max_to_mean, 5),
                           number(r.two_bar.nut_side_load_ratio_max_to_mean, 5)])
    t = r.three_body
    share_rows.append(["three-body", number(t.screw_side_load_ratio_max_to_mean, 5)
                       + ("" if r.two_bar is None else f" ({percent(t.screw_side_load_ratio_max_to_mean / r.two_bar.screw_side_load_ratio_max_to_mean - 1, 1)})"),
                       number(t.nut_side_load_ratio_max_to_mean, 5)
                       + ("" if r.two_bar is None else f" ({percent(t.nut_side_load_ratio_max_to_mean / r.two_bar.nut_side_load_ratio_max_to_mean - 1, 1)})")])
    if r.physical_hz is not None:
        f1, f2 = r.physical_hz
        physical = (f"The `{PHYSICAL_PRESET}` preset (no fitted scalar: rollers and nut as bodies, physical Hertz contacts in "
                    "series with the closed-form teeth and rings, the design's supports) predicts "
                    f"**f1 = {number(f1, 5)} Hz** (the lowest swing or lateral mode of the screw) and **f2 = {number(f2, 5)} Hz** "
                    f"(the lowest axial mode), against the study's measured {STUDY_EXPERIMENT_HZ[0]:g} / {STUDY_EXPERIMENT_HZ[1]:g} Hz: "
                    f"{percent(f1 / STUDY_EXPERIMENT_HZ[0] - 1, 1)} and {percent(f2 / STUDY_EXPERIMENT_HZ[1] - 1, 1)}.")
    else:
        physical = f"The `{PHYSICAL_PRESET}` preset's f1 / f2 could not be read: {r.physical_note}."
    reason = PHYSICAL_IDENTIFIED_UNAVAILABLE.split("; use --preset")[0]
    reason = reason.split(": ", 1)[1] if ": " in reason else reason
    default = r.design == PRSADesign()
    return (
        "## Stiffness chain (threads to supports)\n\n"
        f"The axial path at the preload {number(c.axial_load_n)} N (`mbs_models.stiffness_chain`, docs/stiffness_chain.md): "
        "the zone's links (threads, teeth, the three bodies over the engaged length) are joined in parallel along the "
        "zone by the threads, so the zone is the end-to-end dF/du of the solved three-body model; the links in series "
        "(screw shaft from its thrust bearing, nut body to its held face, bearing, housing) add to it as springs in series. "
        f"Column 4: the design's teeth (`{own}`); column 5: `tooth_compliance = \"closed-form\"`.\n\n"
        + markdown_table(["link", "load-dependent", "in series", f"teeth {own} [N/µm]", "closed-form teeth [N/µm]"], rows)
        + f"\n\nWith the design's teeth the solved zone is {number(ratio, 3)} times the catalogue series sum of its links, "
        f"and the whole path has {number(100 * c.total_n_per_m / c.zone_n_per_m, 3)} % of the zone's stiffness.\n\n"
        + files.figure("stiffness_chain.png", "stiffness chain links and totals (log axis)")
        + f"\n\n**Load share** at {number(c.axial_load_n)} N ({r.design.loading} loading): max/mean of the per-thread normal "
        "loads (`mbs_models.load_share.thread_load_share`); in the two-bar model a roller thread is a massless link "
        "(equal sides), in the three-body model each roller is an axial bar (in brackets: against the two-bar value).\n\n"
        + markdown_table(["share", "screw side max/mean", "nut side max/mean"], share_rows)
        + (f"\n\nThe two-bar share is not computed: {r.two_bar_note}." if r.two_bar_note else "")
        + "\n\n" + _fe_text(r)
        + "\n\n" + physical
        + " `physical-identified` (one support parameter identified from one measured frequency, the other predicted) "
        f"is not offered: {reason}"
        + ("" if default else "; this statement was measured on the study's Table 1, not on this design") + "."
    )
