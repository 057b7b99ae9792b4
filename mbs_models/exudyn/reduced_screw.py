"""The reduced screw in Exudyn: one ``ObjectGenericODE2`` on a ``NodeGenericODE2`` of modal coordinates.

The screw's component-mode reduction (:func:`mbs_models.screw_reduction.reduce_screw`,
``u = T eta``) enters Exudyn as the constant reduced matrices ``M_r = T^T M_s T``,
``C_r = T^T C_s T``, ``K_r = T^T K_s T`` of one ``ObjectGenericODE2`` on the R
coordinates ``eta`` of a ``NodeGenericODE2``:

    M_r eta'' + C_r eta' + K_r eta = T^T f,

with ``f`` the contact forces and loads on the screw.  Why not
``ObjectFFRFreducedOrder``: it carries the floating frame of a free body (a
rigid-body node with Euler parameters or rotation vector) and a
configuration-dependent mass matrix with the quadratic-velocity terms, which
are exact for large rotations; the screw's rotations are ~1e-5 rad, the
contacts already use the linearised kinematics, and the FFRF object would add
6 nonlinear coordinates and their mass-matrix assembly every step, while the
linear rigid-body modes in ``T`` represent the screw's small rigid motion
exactly to first order.  The generic object's matrices are constant, so its
Jacobian is exact and cheap.

Loads act on ``eta`` as generalised forces ``T^T N(z)^T F``:

* the contacts and the preload: through the gap map of the vectorized contacts
  (:class:`mbs_models.exudyn.contacts._VectorizedContacts`; the screw ends carry
  the point map ``N(z) T`` as their row, :func:`mbs_models.exudyn.kinematics._reduced_screw_end`);
* the actuation: ``b_r F(t)`` with ``b_r = T^T N(z)^T d``, evaluated by one
  Python call per residual evaluation (:class:`_ModalActuation`).
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np

from ..options import ModelOptions
from ..parameters import PRSADesign
from ..screw_reduction import ReducedScrew, reduce_screw
from .context import _Context
from .system import _eii, _exu


def _dense_container(matrix: np.ndarray) -> Any:
    out = _exu().MatrixContainer()
    out.SetWithDenseMatrix(np.ascontiguousarray(matrix, dtype=float), useDenseMatrix=True)
    return out


def _add_reduced_screw(
    ctx: _Context, design: PRSADesign, options: ModelOptions, load_points_z_m: Sequence[float]
) -> ReducedScrew:
    """The modal node and the object of the reduced screw (stored in ``ctx``)."""
    eii = _eii()
    reduced = reduce_screw(design, options, load_points_z_m)
    size = reduced.size
    zeros = [0.0] * size
    node = ctx.mbs.AddNode(
        eii.NodeGenericODE2(
            numberOfODE2Coordinates=size,
            referenceCoordinates=zeros,
            initialCoordinates=zeros,
            initialCoordinates_t=zeros,
        )
    )
    obj = ctx.mbs.AddObject(
        eii.ObjectGenericODE2(
            nodeNumbers=[node],
            massMatrix=_dense_container(reduced.mass),
            stiffnessMatrix=_dense_container(reduced.stiffness),
            dampingMatrix=_dense_container(reduced.damping),
            visualization=eii.VObjectGenericODE2(show=False),
        )
    )
    ctx.screw_nodes = [node]
    ctx.elements = [obj]
    ctx.reduced = reduced
    ctx.screw_object = obj
    return reduced


class _ModalActuation:
    """Generalised actuation force ``b_r F(t)`` on the modal coordinates, zero unless
    ``state.actuation_on`` (the static solver and the linearisation would otherwise
    evaluate it at their pseudo-times); the force user function of an
    ``ObjectGenericODE2`` without matrices on the modal node."""

    def __init__(self, load: np.ndarray, force_n: Callable[[float], float], state: Any) -> None:
        self.load = np.asarray(load, dtype=float)
        self.force_n = force_n
        self.state = state
        self._zeros = np.zeros(self.load.size)

    def force_function(self, mbs: Any, t: float, item: int, q: Any, q_t: Any) -> np.ndarray:
        if not self.state.actuation_on:
            return self._zeros
        return float(self.force_n(t)) * self.load


def _add_modal_actuation(ctx: _Context, actuation: _ModalActuation) -> int:
    """The actuation as its own ``ObjectGenericODE2`` (no matrices) on the modal node,
    for models without the vectorized Hertz contacts (whose force function evaluates
    it otherwise, :meth:`_VectorizedContacts.add_load`)."""
    import scipy.sparse

    eii = _eii()
    size = actuation.load.size
    empty = _exu().MatrixContainer()
    empty.SetWithSparseMatrix(scipy.sparse.csr_matrix((size, size)), useDenseMatrix=False)
    return ctx.mbs.AddObject(
        eii.ObjectGenericODE2(
            nodeNumbers=[ctx.screw_nodes[0]],
            massMatrix=empty,
            forceUserFunction=actuation.force_function,
            visualization=eii.VObjectGenericODE2(show=False),
        )
    )
