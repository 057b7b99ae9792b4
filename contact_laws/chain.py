"""The axial stiffness chain of a roller screw: its links and how they add up (SI units).

A catalogue gives the axial stiffness of a screw drive as a series chain,
``1 / K = sum_i 1 / K_i``: thread contacts, nut, screw shaft, bearings, housing.  Inside
the engaged zone this is only an estimate: the screw, the rollers and the nut are bars
that the threads join all along the zone (shear lag), so the zone's stiffness comes
from the solved load distribution (:func:`contact_laws.three_body.three_body_load_distribution`,
``axial_stiffness_n_per_m``), and only the links outside it (shaft, bearings, housing)
are truly in series with it.

:class:`StiffnessChain` keeps both: every link with its own stiffness, whether it
depends on the load (the Hertz contacts, ``K ~ F^(1/3)``) and whether it is in series
with the rest; the catalogue sum of the zone's links (:attr:`StiffnessChain.catalogue_zone_n_per_m`);
the solved zone (:attr:`StiffnessChain.zone_n_per_m`); and the whole path
(:attr:`StiffnessChain.total_n_per_m`) = the solved zone in series with the series links.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np


def series_stiffness_n_per_m(*stiffnesses_n_per_m: float) -> float:
    """Springs in series, ``(sum 1/k_i)^-1`` [N/m]; ``inf`` is a rigid link (no compliance).

    Raises ValueError for a non-positive or NaN stiffness.
    """
    compliance = 0.0
    for k in stiffnesses_n_per_m:
        k = float(k)
        if not k > 0.0:
            raise ValueError(f"a stiffness in series must be > 0, got {k!r}; allowed (0, inf]")
        compliance += 0.0 if math.isinf(k) else 1.0 / k
    return math.inf if compliance == 0.0 else 1.0 / compliance


def parallel_axial_stiffness_n_per_m(normal_stiffness_n_per_m: np.ndarray | float, contact_angle_rad: float,
                                     count: int = 1) -> float:
    """Axial stiffness of contacts in parallel, ``count * sum_i k_i sin^2(beta)`` [N/m].

    A contact of normal stiffness ``k`` along ``n = cos b e_r + sin b e_z`` approaches by
    ``w sin b`` under an axial relative displacement ``w`` and pushes back axially with
    ``k sin^2(b) w`` (:mod:`contact_laws.assembly`); the radial components of the
    rollers cancel around the screw.
    """
    k = np.asarray(normal_stiffness_n_per_m, dtype=float)
    if np.any(~(k > 0.0)):
        raise ValueError("a contact's normal stiffness must be > 0; allowed (0, inf]")
    return float(count * np.sum(k) * math.sin(contact_angle_rad) ** 2)


@dataclass(frozen=True)
class ChainLink:
    """One link of the stiffness chain.

    Attributes
    ----------
    name : str
        ``hertz_threads``, ``teeth``, ``screw_body``, ``roller_bodies``, ``nut_body``,
        ``screw_shaft``, ``screw_support``, ``nut_support``.
    stiffness_n_per_m : float
        Axial stiffness of the link [N/m]; ``inf``: rigid (the link is off).
    load_dependent : bool
        True for the Hertz contacts (tangent stiffness grows as ``F^(1/3)``).
    in_series : bool
        True when the link is in series with the engaged zone (outside it); False for
        the zone's own links, which the threads join in parallel along the zone.
    description : str
    """

    name: str
    stiffness_n_per_m: float
    load_dependent: bool
    in_series: bool
    description: str

    def to_dict(self) -> dict[str, Any]:
        k = self.stiffness_n_per_m
        return {
            "name": self.name,
            "stiffness_n_per_um": None if math.isinf(k) else k * 1e-6,
            "rigid": math.isinf(k),
            "load_dependent": self.load_dependent,
            "in_series": self.in_series,
            "description": self.description,
        }


@dataclass(frozen=True)
class StiffnessChain:
    """The links of the axial path and their totals at one axial load.

    Attributes
    ----------
    axial_load_n : float
    links : tuple of ChainLink
    zone_n_per_m : float
        The engaged zone (threads, teeth and bodies together) from the solved load
        distribution: ``dF/du`` between the screw at the first engaged thread and the
        nut at the face where it is held [N/m].
    zone_source : str
        Which solution gave :attr:`zone_n_per_m` (e.g. ``"three-body"``).
    """

    axial_load_n: float
    links: tuple[ChainLink, ...]
    zone_n_per_m: float
    zone_source: str

    def link(self, name: str) -> ChainLink:
        for item in self.links:
            if item.name == name:
                return item
        raise KeyError(f"no link {name!r}; links: {', '.join(item.name for item in self.links)}")

    @property
    def catalogue_zone_n_per_m(self) -> float:
        """The zone's links summed as a series chain (the catalogue form) [N/m]: an
        estimate that treats each body as a bar over the whole engaged length."""
        return series_stiffness_n_per_m(*(item.stiffness_n_per_m for item in self.links if not item.in_series))

    @property
    def series_n_per_m(self) -> float:
        """The links outside the zone, in series with each other [N/m]."""
        return series_stiffness_n_per_m(*(item.stiffness_n_per_m for item in self.links if item.in_series))

    @property
    def total_n_per_m(self) -> float:
        """The whole path: the solved zone in series with the links outside it [N/m]."""
        return series_stiffness_n_per_m(self.zone_n_per_m, self.series_n_per_m)

    def to_dict(self) -> dict[str, Any]:
        """JSON (stiffnesses in N/µm)."""
        return {
            "axial_load_n": self.axial_load_n,
            "links": [item.to_dict() for item in self.links],
            "zone_n_per_um": self.zone_n_per_m * 1e-6,
            "zone_source": self.zone_source,
            "catalogue_zone_n_per_um": self.catalogue_zone_n_per_m * 1e-6,
            "series_links_n_per_um": None if math.isinf(self.series_n_per_m) else self.series_n_per_m * 1e-6,
            "total": self.total_n_per_m * 1e-6,
            "unit": "N/um",
        }
