"""Quasi-static friction and efficiency of a design (``prsa efficiency``).

The contact kinematics, the friction law and the power balance are
:mod:`contact_laws.friction` (derivations in ``docs/actuator.md``); this module feeds it
the design's geometry, leads and Hertz contacts and words the result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from contact_laws.friction import Arrangement, EfficiencyResult, efficiency
from mbs_models.drive import thread_leads_m
from mbs_models.parameters import PRSADesign

#: Forward efficiencies the roller-screw literature quotes (catalogues and reviews: 75-90 %).
LITERATURE_EFFICIENCY_BAND = (0.75, 0.90)
DEFAULT_FRICTION_COEFFICIENT = 0.1
DEFAULT_SPEED_RPM = 1000.0

ASSUMPTIONS = (
    "quasi-static (no inertia), rigid bodies: the kinematics of the unloaded thread",
    "contact positions and normals from the helicoid conditions on the pitch circles (docs/actuator.md)",
    "rollers orbit and spin as the ring gears and rolling at both pitch points set them",
    "Coulomb friction, the same coefficient at every contact; Carter's saturation creepage decides rolling, micro-slip and sliding",
    "load shared uniformly by the engaged threads of one flank",
    "no rolling resistance, spin, lubricant or ring-gear and carrier losses",
)


@dataclass(frozen=True, eq=False)
class EfficiencyReport:
    """The efficiency of one design at one load, speed and friction coefficient."""

    design: PRSADesign
    result: EfficiencyResult
    speed_rpm: float

    def to_dict(self) -> dict[str, Any]:
        """JSON object of ``prsa efficiency --json`` (public keys, SI units)."""
        r = self.result
        contacts: dict[str, Any] = {}
        for direction, flow in (("forward", r.forward), ("backdrive", r.backdrive)):
            for item in flow.contacts:
                k = item.kinematics
                entry = contacts.setdefault(k.name, {
                    "slip_velocity_m_s": k.slip_speed_m_s,
                    "slip_direction": [float(v) for v in (k.slip_velocity_m_s / k.slip_speed_m_s if k.slips else np.zeros(3))],
                    "rolling_velocity_m_s": k.rolling_speed_m_s,
                    "slide_roll_ratio": k.slide_roll_ratio if math.isfinite(k.slide_roll_ratio) else None,
                    "saturation_creepage": item.saturation_creepage,
                    "regime": item.regime,
                    "contact_offset_deg": math.degrees(k.contact.offset_rad),
                    "normal": [float(v) for v in k.contact.normal],
                })
                entry[f"{direction}_normal_load_n"] = item.normal_load_n
                entry[f"{direction}_friction_force_n"] = item.friction_force_n
        low, high = LITERATURE_EFFICIENCY_BAND
        return {
            "friction_coefficient": r.friction_coefficient,
            "axial_load_n": r.axial_load_n,
            "speed_rpm": self.speed_rpm,
            "lead_mm": r.lead_m * 1e3,
            "rollers": r.arrangement,
            "forward_efficiency": r.forward_efficiency,
            "backdrive_efficiency": r.backdrive_efficiency,
            "self_locking": r.backdrive.self_locking,
            "ideal_torque_n_m": r.ideal_torque_n_m,
            "drive_torque_n_m": r.forward.screw_torque_n_m,
            "friction_torque_n_m": r.friction_torque_n_m,
            "backdrive_torque_n_m": r.backdrive.screw_torque_n_m,
            "dissipation_w": r.forward.dissipation_w,
            "slip_velocity_m_s": {name: entry["slip_velocity_m_s"] for name, entry in contacts.items()},
            "contacts": contacts,
            "literature_band": [low, high],
            "in_literature_band": bool(low <= r.forward_efficiency <= high),
            "assumptions": list(ASSUMPTIONS),
        }

    def to_text(self) -> str:
        d = self.to_dict()
        lines = [
            f"PRSA efficiency (quasi-static): mu = {d['friction_coefficient']:g}, axial load {d['axial_load_n']:g} N, "
            f"{d['speed_rpm']:g} rpm, lead {d['lead_mm']:.4g} mm, rollers {d['rollers']}",
            f"  forward efficiency    {100 * d['forward_efficiency']:6.2f} %   (literature {100 * d['literature_band'][0]:.0f}"
            f"-{100 * d['literature_band'][1]:.0f} %)",
            f"  back-drive efficiency {100 * d['backdrive_efficiency']:6.2f} %" + ("   self-locking" if d["self_locking"] else ""),
            f"  drive torque {d['drive_torque_n_m']:.4g} N m = ideal {d['ideal_torque_n_m']:.4g} + friction "
            f"{d['friction_torque_n_m']:.4g} N m; {d['dissipation_w']:.4g} W dissipated",
            "",
            f"  {'contact':<14}{'regime':<12}{'slip [m/s]':>12}{'rolling [m/s]':>15}{'slide/roll':>12}{'xi_sat':>10}"
            f"{'Q fwd [N]':>11}{'offset [deg]':>14}",
        ]
        for name, c in d["contacts"].items():
            ratio = "inf" if c["slide_roll_ratio"] is None else f"{c['slide_roll_ratio']:.3g}"
            lines.append(f"  {name:<14}{c['regime']:<12}{c['slip_velocity_m_s']:>12.4g}{c['rolling_velocity_m_s']:>15.4g}"
                         f"{ratio:>12}{c['saturation_creepage']:>10.3g}{c['forward_normal_load_n']:>11.4g}"
                         f"{c['contact_offset_deg']:>14.3g}")
        lines += ["", "  assumptions: " + "; ".join(ASSUMPTIONS)]
        return "\n".join(lines)


def efficiency_report(
    design: PRSADesign,
    axial_load_n: float | None = None,
    friction_coefficient: float = DEFAULT_FRICTION_COEFFICIENT,
    speed_rpm: float = DEFAULT_SPEED_RPM,
    rollers: Arrangement = "planetary",
) -> EfficiencyReport:
    """Efficiency of ``design`` (:func:`contact_laws.friction.efficiency`) at the axial load
    (default: the design's preload), the friction coefficient and the screw speed [rpm]."""
    meshing = design.thread_meshing()
    directions = tuple(
        (np.array(c.direction_a), np.array(c.direction_b)) for c in (meshing.screw_curvature, meshing.nut_curvature)
    )
    load = design.axial_preload_n if axial_load_n is None else float(axial_load_n)
    result = efficiency(
        design.thread_geometry(), thread_leads_m(design), meshing.screw_side, meshing.nut_side, directions,  # type: ignore[arg-type]
        design.roller_count * design.threads_per_roller, load, friction_coefficient,
        2.0 * math.pi * speed_rpm / 60.0, rollers,
    )
    return EfficiencyReport(design, result, float(speed_rpm))
