"""What the builders share while a model is assembled: the system, its ground, the collected parts."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..mesh import ScrewMesh
from ..screw_reduction import ReducedScrew
from .points import _Parts
from .system import _eii, _exu


@dataclass
class _Context:
    """What the builders share while a model is assembled."""

    mbs: Any
    parts: _Parts
    ground: int
    ground_coordinate: int
    mesh: ScrewMesh | None = None
    screw_nodes: list[int] = field(default_factory=list)
    elements: list[int] = field(default_factory=list)
    #: the reduced screw (``ModelOptions.screw = "reduced"``): its reduction and its object
    reduced: ReducedScrew | None = None
    screw_object: int | None = None
    #: with torsion (``ModelOptions.has_torsion``): ``h = lead / 2 pi`` of screw, roller
    #: and nut [m/rad], the lead coupling of the contacts (:class:`~.kinematics._End`)
    leads: tuple[float, float, float] | None = None


def _new_system(mesh: ScrewMesh | None) -> tuple[Any, _Context]:
    """A SystemContainer with one system, its ground object and a ground coordinate marker."""
    exu, eii = _exu(), _eii()
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(eii.ObjectGround(visualization=eii.VObjectGround(show=False)))
    ground_node = mbs.AddNode(eii.NodePointGround())
    ground_coordinate = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ground_node, coordinate=0))
    return sc, _Context(mbs, _Parts(), ground, ground_coordinate, mesh)

def _lock(mbs: Any, parts: _Parts, ground_coordinate: int, node: int, coordinate: int) -> None:
    eii = _eii()
    marker = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=coordinate))
    mbs.AddObject(
        eii.ObjectConnectorCoordinate(
            markerNumbers=[ground_coordinate, marker], visualization=eii.VObjectConnectorCoordinate(show=False)
        )
    )
    parts.locked.append((int(node), coordinate))
