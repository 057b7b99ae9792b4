"""Thread-contact stiffness summary (``prsa stiffness``)."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from contact_laws import ContactValidityWarning, HertzContact, assembly_stiffness
from contact_laws.hertz import HertzMethod
from contact_laws.chain import StiffnessChain
from mbs_models.load_share import ThreadShare, thread_load_share
from mbs_models.parameters import PRSADesign
from mbs_models.stiffness_chain import stiffness_chain


@dataclass(frozen=True)
class StiffnessSummary:
    """Per-thread and assembly stiffness of a design at one load.

    Attributes hold SI values; :meth:`to_dict` converts to the JSON units
    (um, MPa, N/um).
    """

    design: PRSADesign
    thread_normal_load_n: float
    axial_load_n: float
    method: str
    sides: dict[str, dict[str, Any]]
    series_tangent_stiffness_n_per_m: float
    series_secant_stiffness_n_per_m: float
    axial_stiffness_n_per_m: float
    radial_stiffness_n_per_m: float
    tilting_stiffness_n_m_per_rad: float
    warnings: list[str] = field(default_factory=list)
    thread_loads_n: np.ndarray | None = None
    load_ratio_max_to_mean: float = 1.0
    arrangement: str = "single-flank"
    share: ThreadShare | None = None
    chain: StiffnessChain | None = None
    #: the three-body geometry options given (``nut_held_at``, ``nut_contacts``, ``roller_rocking``)
    geometry: dict[str, str] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON object of ``prsa stiffness --json`` (public keys)."""

        def side(values: dict[str, Any]) -> dict[str, Any]:
            return {
                "deflection_um": values["deflection_m"] * 1e6,
                "semi_axes_um": [values["semi_axes_m"][0] * 1e6, values["semi_axes_m"][1] * 1e6],
                "max_pressure_mpa": values["max_pressure_pa"] * 1e-6,
                "secant_stiffness_n_per_um": values["secant_n_per_m"] * 1e-6,
                "tangent_stiffness_n_per_um": values["tangent_n_per_m"] * 1e-6,
                "hertz_coefficient_n_per_m1p5": values["coefficient"],
                "curvature_ratio": values["curvature_ratio"],
                "equivalent_radius_mm": values["equivalent_radius_m"] * 1e3,
                "f2": values["f2"],
            }

        return {
            "contact_angle_deg": math.degrees(self.design.contact_angle_rad),
            "roller_radius_mm": self.design.roller_radius_m * 1e3,
            "thread_normal_load_n": self.thread_normal_load_n,
            "screw_side": side(self.sides["screw"]),
            "nut_side": side(self.sides["nut"]),
            "series_tangent_stiffness_n_per_um": self.series_tangent_stiffness_n_per_m * 1e-6,
            "series_secant_stiffness_n_per_um": self.series_secant_stiffness_n_per_m * 1e-6,
            "assembly": {
                "axial_load_n": self.axial_load_n,
                "axial_stiffness_n_per_um": self.axial_stiffness_n_per_m * 1e-6,
                "radial_stiffness_n_per_um": self.radial_stiffness_n_per_m * 1e-6,
                "tilting_stiffness_n_m_per_urad": self.tilting_stiffness_n_m_per_rad * 1e-6,
                "rollers": self.design.roller_count,
                "threads_per_roller": self.design.threads_per_roller,
            },
            "method": self.method,
            "load_share": self.design.load_share,
            "loading": self.design.loading,
            "arrangement": self.arrangement,
            "thread_loads_n": [] if self.thread_loads_n is None else [float(q) for q in self.thread_loads_n],
            "load_ratio_max_to_mean": self.load_ratio_max_to_mean,
            "tooth_compliance": self.design.tooth_compliance,
            **self._three_body_dict(),
            **({} if self.chain is None else {"stiffness_chain": self.chain.to_dict()}),
            "warnings": list(self.warnings),
        }

    def _three_body_dict(self) -> dict[str, Any]:
        """The three-body share's keys (``load_share = "three-body"`` only)."""
        solved = None if self.share is None else self.share.three_body
        if solved is None:
            return {}
        out: dict[str, Any] = {
            "screw_side_thread_loads_n": [float(x) for x in solved.screw_side_thread_loads_n],
            "nut_side_thread_loads_n": [float(x) for x in solved.nut_side_thread_loads_n],
            # of the loaded flank's normal loads (= of the axial loads on a single flank; with opposed
            # flanks at no external load the net axial loads are zero)
            "screw_side_load_ratio_max_to_mean": self.share.screw_side_load_ratio_max_to_mean,
            "nut_side_load_ratio_max_to_mean": self.share.nut_side_load_ratio_max_to_mean,
            "end_to_end_axial_stiffness_n_per_um": solved.axial_stiffness_n_per_m * 1e-6,
            # the geometry the share was solved with (docs/stiffness_chain.md; the defaults: the zone model)
            "three_body_geometry": {"nut_held_at": "end-thread", "nut_contacts": "at-threads", "roller_rocking": "held",
                                    **(self.geometry or {})},
        }
        if not solved.lumped:
            out["per_roller"] = {
                "screw_side_thread_loads_n": solved.screw_side_roller_loads_n.tolist(),
                "nut_side_thread_loads_n": solved.nut_side_roller_loads_n.tolist(),
            }
        return out

    def to_text(self) -> str:
        """Readable table."""
        d = self.to_dict()
        rows = [
            ("deflection", "µm", "deflection_um"),
            ("semi-axis a", "µm", None),
            ("semi-axis b", "µm", None),
            ("max pressure", "MPa", "max_pressure_mpa"),
            ("secant stiffness", "N/µm", "secant_stiffness_n_per_um"),
            ("tangent stiffness", "N/µm", "tangent_stiffness_n_per_um"),
            ("curvature ratio B/A", "-", "curvature_ratio"),
        ]
        lines = [
            f"PRSA thread-contact stiffness ({self.method} Hertz)",
            f"  contact angle {d['contact_angle_deg']:.4g} deg, roller radius {d['roller_radius_mm']:.4g} mm, "
            f"normal load per thread {d['thread_normal_load_n']:.4g} N",
            "",
            f"  {'quantity':<22}{'unit':<7}{'screw side':>12}{'nut side':>12}",
        ]
        for label, unit, key in rows:
            if key is None:
                idx = 0 if label.endswith("a") else 1
                s, n = d["screw_side"]["semi_axes_um"][idx], d["nut_side"]["semi_axes_um"][idx]
            else:
                s, n = d["screw_side"][key], d["nut_side"][key]
            lines.append(f"  {label:<22}{unit:<7}{s:>12.4g}{n:>12.4g}")
        a = d["assembly"]
        lines += [
            "",
            f"  series tangent stiffness per thread  {d['series_tangent_stiffness_n_per_um']:.4g} N/µm",
            f"  assembly ({a['rollers']} rollers x {a['threads_per_roller']} threads, axial load {a['axial_load_n']:.4g} N):",
            f"    axial stiffness    {a['axial_stiffness_n_per_um']:.4g} N/µm",
            f"    radial stiffness   {a['radial_stiffness_n_per_um']:.4g} N/µm",
            f"    tilting stiffness  {a['tilting_stiffness_n_m_per_urad']:.4g} N m/µrad",
            f"  load share {d['load_share']}"
            + (f" ({d['loading']} loading)" if d["load_share"] == "elastic" else "")
            + f", {d['arrangement']}: thread loads {min(d['thread_loads_n']):.4g} .. {max(d['thread_loads_n']):.4g} N "
            f"(max / mean {d['load_ratio_max_to_mean']:.4g}), from the loaded end",
        ]
        for message in self.warnings:
            lines.append(f"  warning: {message}")
        return "\n".join(lines)


def _check_load_floors(thread_load_n: float | None, axial_load_n: float | None) -> None:
    """The loads' floors (:mod:`mbs_models.parameter_ranges`, the same as the CLI's):
    :class:`~mbs_models.parameter_ranges.ParameterError` below them."""
    from mbs_models.parameter_ranges import (
        AXIAL_LOAD_FLOOR_REASON,
        LOAD_FLOOR_REASON,
        MIN_AXIAL_LOAD_N,
        MIN_THREAD_LOAD_N,
        below_floor,
    )

    for name, value, floor, why in (("thread_load_n", thread_load_n, MIN_THREAD_LOAD_N, LOAD_FLOOR_REASON),
                                    ("axial_load_n", axial_load_n, MIN_AXIAL_LOAD_N, AXIAL_LOAD_FLOOR_REASON)):
        error = None if value is None else below_floor(name, value, floor, "N", why=why)
        if error is not None:
            raise error


def stiffness_summary(
    design: PRSADesign,
    thread_load_n: float | None = None,
    axial_load_n: float | None = None,
    method: HertzMethod = "exact",
    arrangement: str = "single-flank",
    with_chain: bool = True,
    geometry: dict[str, str] | None = None,
) -> StiffnessSummary:
    """Stiffness of ``design`` at a thread normal load or a total axial load.

    Parameters
    ----------
    design : PRSADesign
        Its ``load_share`` says how the axial load is shared by the threads
        (``elastic``: :meth:`PRSADesign.thread_load_distribution` with the physical
        Hertz threads, loaded as ``design.loading`` says); the per-side table is at
        the mean normal load, the assembly totals use the per-thread loads.
    thread_load_n : float, optional
        (Mean) normal load on one thread contact [N].
    axial_load_n : float, optional
        Total axial load carried by all contacts [N].  With neither given, the
        design's axial preload is used.
    method : {"exact", "hamrock-brewe"}
    arrangement : {"single-flank", "opposed-flanks"}
        Opposed flanks: a second contact on the opposite flank of every thread,
        both at the preload (the assembly totals count both).
    with_chain : bool
        Solve the stiffness chain too (a three-body share, 10-25 ms); the sweep jobs,
        which report none of its links, leave it out.
    geometry : dict, optional
        The three-body model's geometry options (``nut_held_at``, ``nut_contacts``,
        ``roller_rocking``; :func:`mbs_models.load_share.three_body_from_design`), for the
        share and the chain alike; ``FE_GEOMETRY`` of :mod:`mbs_models.stiffness_chain`
        (with rigid rollers) is the linear FE model's.  None: the zone model.
    """
    if thread_load_n is not None and axial_load_n is not None:
        raise ValueError("give thread_load_n or axial_load_n, not both")
    _check_load_floors(thread_load_n, axial_load_n)
    meshing = design.thread_meshing(method)
    count = design.roller_count * design.threads_per_roller
    sin_b = math.sin(design.contact_angle_rad)
    if thread_load_n is not None:
        q = float(thread_load_n)
        axial = q * sin_b * count
    else:
        axial = float(design.axial_preload_n if axial_load_n is None else axial_load_n)
        q = design.thread_normal_load_n(axial)
    sides: dict[str, dict[str, Any]] = {}
    for name, contact in (("screw", meshing.screw_side), ("nut", meshing.nut_side)):
        sides[name] = _side(contact, q)
    share = thread_load_share(design, axial, arrangement=arrangement, geometry=geometry)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ContactValidityWarning)
        # at the most loaded thread (the mean load for a uniform share)
        peak = max(q, float(np.max(share.screw_side_normal_loads_n)), float(np.max(share.nut_side_normal_loads_n)))
        messages = meshing.validity_messages(peak, design.usable_flank_length_m)
    layout = design.contact_layout(arrangement=arrangement)
    mean = float(np.mean(share.screw_side_normal_loads_n))
    screw_share = share.screw_side_normal_loads_n / mean
    nut_share = share.nut_side_normal_loads_n / mean if share.sides_differ else None
    totals = assembly_stiffness(meshing, layout, axial, screw_share[layout.thread_index],
                                None if nut_share is None else nut_share[layout.thread_index])
    return StiffnessSummary(
        design=design,
        thread_normal_load_n=q,
        axial_load_n=axial,
        method=method,
        sides=sides,
        series_tangent_stiffness_n_per_m=float(meshing.series_tangent_stiffness_n_per_m(q)),
        series_secant_stiffness_n_per_m=float(meshing.series_secant_stiffness_n_per_m(q)),
        axial_stiffness_n_per_m=totals.axial_stiffness_n_per_m,
        radial_stiffness_n_per_m=totals.radial_stiffness_n_per_m,
        tilting_stiffness_n_m_per_rad=totals.tilting_stiffness_n_m_per_rad,
        warnings=messages,
        thread_loads_n=share.screw_side_normal_loads_n,
        load_ratio_max_to_mean=share.screw_side_load_ratio_max_to_mean,
        arrangement=arrangement,
        share=share,
        chain=stiffness_chain(design, axial, arrangement, **(geometry or {})) if with_chain else None,  # type: ignore[arg-type]
        geometry=dict(geometry) if geometry else None,
    )


def _side(contact: HertzContact, load_n: float) -> dict[str, Any]:
    a, b = contact.semi_axes_m(load_n)
    return {
        "deflection_m": float(contact.deflection_m(load_n)),
        "semi_axes_m": (float(a), float(b)),
        "max_pressure_pa": float(contact.max_pressure_pa(load_n)),
        "secant_n_per_m": float(contact.secant_stiffness_n_per_m(load_n)),
        "tangent_n_per_m": float(contact.tangent_stiffness_n_per_m(load_n)),
        "coefficient": contact.stiffness_coefficient_n_per_m1p5,
        "curvature_ratio": contact.curvature_ratio,
        "equivalent_radius_m": contact.equivalent_radius_m,
        "f2": contact.correction_factor_f2(),
    }
