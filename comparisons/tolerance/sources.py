"""Which error source moves the load: screw, nut or roller pitch errors of equal size.

Fu et al. (2022, Tribology International 107648) find the screw and nut errors decisive and
the roller errors minor for the load sharing of a roller screw.  :func:`compare_error_sources`
measures the same question on the three-body share of a design, with every source alone:

* deterministic: a cumulative pitch (lead) deviation of ``+size`` and ``-size`` over the
  engaged length, of the screw, of the nut, or of every roller alike;
* random: the same source drawn ``samples`` times from ``N(0, (size/3)^2)`` (independently
  per roller for the rollers), seeded; the P5 / P50 / P95 of the max/mean of the thread loads
  (screw side, nut side) and of the roller loads.

The screw and the nut are shared by all rollers, which the three-body model meshes at the
same thread positions: their pitch errors cannot make the rollers differ (roller max/mean
stays 1).  Only errors that differ from roller to roller can (here: the rollers' own pitch
errors; also the starts of a multi-start screw and nut, :mod:`mbs_models.tolerance_classes`).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from comparisons.tolerance.jobs import share_metrics
from mbs_models.load_share import three_body_from_design
from mbs_models.manufacturing_errors import ManufacturingErrors
from mbs_models.parameters import PRSADesign

SOURCES = ("screw", "nut", "roller")
_METRICS = ("screw_thread_max_to_mean", "nut_thread_max_to_mean", "roller_max_to_mean", "axial_stiffness_n_per_um",
            "open_contacts")


def _errors(source: str, values: np.ndarray) -> ManufacturingErrors:
    if source == "screw":
        return ManufacturingErrors(screw_lead_error_um=float(values[0]))
    if source == "nut":
        return ManufacturingErrors(nut_lead_error_um=float(values[0]))
    return ManufacturingErrors(roller_pitch_error_um=tuple(float(v) for v in values))


def compare_error_sources(design: PRSADesign | None = None, size_um: float = 2.0, samples: int = 200,
                          seed: int = 0, axial_load_n: float | None = None) -> dict[str, Any]:
    """The deterministic and random comparison of the module docstring (a JSON-ready dict)."""
    base = replace(PRSADesign() if design is None else design, load_share="three-body")
    load = base.axial_preload_n if axial_load_n is None else float(axial_load_n)
    n = base.roller_count

    def metrics(errors: ManufacturingErrors) -> dict[str, float]:
        d = replace(base, errors=errors)
        row = share_metrics(d, three_body_from_design(d, load))
        return {k: row[k] for k in _METRICS}

    out: dict[str, Any] = {"size_um": size_um, "samples": samples, "seed": seed, "axial_load_n": load,
                           "nominal": metrics(ManufacturingErrors()), "deterministic": {}, "random": {}}
    for source in SOURCES:
        count = n if source == "roller" else 1
        out["deterministic"][source] = {sign: metrics(_errors(source, np.full(count, value)))
                                        for sign, value in (("+", size_um), ("-", -size_um))}
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(SOURCES.index(source),)))
        rows = [metrics(_errors(source, rng.normal(0.0, size_um / 3.0, count))) for _ in range(samples)]
        out["random"][source] = {
            k: {f"p{p}": float(np.percentile([r[k] for r in rows], p)) for p in (5, 50, 95)} for k in _METRICS
        }
    return out


def comparison_text(result: dict[str, Any]) -> str:
    """The comparison as a Markdown table (docs/tolerance.md)."""
    lines = [
        f"equal-size pitch errors, {result['size_um']:g} µm over the engaged length, {result['axial_load_n']:g} N",
        "",
        "| source | case | thread max/mean, screw side | thread max/mean, nut side | roller max/mean | K [N/µm] | open contacts |",
        "|---|---|---|---|---|---|---|",
    ]
    nominal = result["nominal"]
    lines.append(f"| none | nominal | {nominal['screw_thread_max_to_mean']:.3f} | {nominal['nut_thread_max_to_mean']:.3f} | "
                 f"{nominal['roller_max_to_mean']:.3f} | {nominal['axial_stiffness_n_per_um']:.0f} | {nominal['open_contacts']} |")
    for source in SOURCES:
        for sign, row in result["deterministic"][source].items():
            lines.append(f"| {source} | {sign}{result['size_um']:g} µm | {row['screw_thread_max_to_mean']:.3f} | "
                         f"{row['nut_thread_max_to_mean']:.3f} | {row['roller_max_to_mean']:.3f} | "
                         f"{row['axial_stiffness_n_per_um']:.0f} | {row['open_contacts']} |")
    for source in SOURCES:
        r = result["random"][source]

        def span(key: str, digits: int = 3, r: dict[str, Any] = r) -> str:
            return f"{r[key]['p5']:.{digits}f} / {r[key]['p50']:.{digits}f} / {r[key]['p95']:.{digits}f}"

        lines.append(f"| {source} | random, sigma {result['size_um'] / 3:.3g} µm (P5 / P50 / P95) | "
                     f"{span('screw_thread_max_to_mean')} | {span('nut_thread_max_to_mean')} | "
                     f"{span('roller_max_to_mean')} | {span('axial_stiffness_n_per_um', 0)} | {span('open_contacts', 0)} |")
    return "\n".join(lines)
