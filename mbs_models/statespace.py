"""The linearised preloaded actuator as a state-space model for control design.

``x' = A x + B u``, ``y = C x + D u`` from the linear FE model with a drive
(``ModelOptions.drive``, :mod:`mbs_models.drive`), on its modal coordinates: with the
mass-normalised modes ``Phi`` of the free DOF (``Phi^T M Phi = I``, ``Phi^T K Phi =
Lambda``) and ``q = Phi eta``, the state ``x = [eta; eta']`` has::

    A = [[0, I], [-Lambda, -Phi^T C Phi]],   B = [[0], [Phi^T b]],
    C = [[c Phi, 0]] (displacements) or [[0, c Phi]] (velocities),   D = 0.

With every mode (full order) this is the FE model exactly: its frequency response is
``c (K - w^2 M + i w C)^-1 b`` (:func:`mbs_models.receptance.direct_receptance`) and
its poles are the eigenvalues of the damped model (``+- i w_r`` undamped).  The
reduced order keeps the N lowest modes that the chosen inputs and outputs see
(:data:`SEEN_MODE_TOLERANCE`: the lateral modes of the axisymmetric model do not enter
an axial-torsional transfer function) and the static correction of all the others,
``D = sum_(r dropped) (c phi_r)(phi_r^T b) / w_r^2`` on the displacement outputs (exact
at DC; the damping that couples kept and dropped modes is dropped), and says its
error against the full order at DC and at its band edge, the highest kept mode's
frequency (:func:`reduction_errors`).

Inputs (generalised forces, SI): ``motor-torque`` on the rotor [N m],
``axial-force`` on the nut body along +z [N], ``screw-force`` along +z on the screw
at z = 0 [N].  Outputs: ``nut-position`` (the nut body's axial displacement) [m],
``motor-angle`` [rad], ``motor-speed`` [rad/s], ``screw-angle`` (the screw's rotation
at the drive end) [rad], ``screw-position`` (axial, at z = 0) [m], ``nut-velocity``
[m/s].  Files: ``.npz`` (numpy) and ``.mat`` (MATLAB, :func:`scipy.io.savemat`) with
the names and units; :meth:`StateSpaceModel.to_control` gives a python-control
``StateSpace`` (``pip install '.[control]'``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg
import threadpoolctl

from .linear import LinearModel

#: input name -> unit
INPUTS: dict[str, str] = {"motor-torque": "N m", "axial-force": "N", "screw-force": "N"}
#: output name -> unit
OUTPUTS: dict[str, str] = {
    "nut-position": "m", "motor-angle": "rad", "motor-speed": "rad/s", "screw-angle": "rad",
    "screw-position": "m", "nut-velocity": "m/s",
}
_VELOCITY_OUTPUTS = ("motor-speed", "nut-velocity")
STATE_SPACE_FORMATS = (".npz", ".mat")
#: A mode is seen by the inputs and outputs when its participation ``max_ij |c_i phi| |phi^T
#: b_j|`` (mass-normalised shapes) exceeds this fraction of the largest mode's: above the
#: round-off at which the symmetric model's lateral modes enter an axial or torsional signal.
SEEN_MODE_TOLERANCE = 1e-12


def _unit_vector(model: LinearModel, index: int) -> np.ndarray:
    out = np.zeros(model.layout.total)
    out[index] = 1.0
    return out


def signal_map(model: LinearModel, name: str) -> np.ndarray:
    """The full-DOF row vector of an input (its generalised force) or output (its
    displacement or, for velocity outputs, the displacement it differentiates).

    ValueError (naming the signal and what it needs) if the model lacks the body."""
    layout = model.layout
    drive = model.options.drive
    if name not in INPUTS and name not in OUTPUTS:
        raise ValueError(f"signal {name!r} is unknown; allowed inputs {', '.join(INPUTS)}, outputs {', '.join(OUTPUTS)}")
    if name in ("motor-torque", "motor-angle", "motor-speed"):
        if layout.motor_index is None:
            raise ValueError(f"{name} needs a drive (a motor); allowed: set drive (--drive screw|nut)")
        return _unit_vector(model, layout.motor_index)
    if name in ("axial-force", "nut-position", "nut-velocity"):
        if not layout.rigid_nut:
            raise ValueError(f"{name} needs the nut as a body; allowed nut: rigid, elastic")
        return _unit_vector(model, layout.nut_slice.start + 2)
    if name in ("screw-force", "screw-position"):
        return _unit_vector(model, 2)  # node 0, uz
    if not layout.torsion_nodes:  # screw-angle
        raise ValueError("screw-angle needs the screw's torsion; allowed: set drive or torsion")
    end = 0 if drive is None or drive.end == "left" else layout.torsion_nodes - 1
    return _unit_vector(model, layout.torsion_slice.start + end)


@dataclass(frozen=True, eq=False)
class StateSpaceModel:
    """``x' = A x + B u``, ``y = C x + D u`` with named, unit-carrying signals.

    Attributes
    ----------
    order : int
        Modes kept (the state has ``2 order`` entries).
    mode_indices : ndarray of int
        Which modes of the model (ascending frequency, 0-based) are kept.
    full_order : bool
        Every mode kept (then ``D = 0`` and the model is the FE model exactly).
    modal_frequencies_hz : ndarray
        Undamped frequencies of the kept modes (0 for rigid-body modes).
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    order: int
    full_order: bool
    modal_frequencies_hz: np.ndarray
    state_names: tuple[str, ...] = field(default=())
    mode_indices: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    @property
    def input_units(self) -> tuple[str, ...]:
        return tuple(INPUTS[n] for n in self.input_names)

    @property
    def output_units(self) -> tuple[str, ...]:
        return tuple(OUTPUTS[n] for n in self.output_names)

    @property
    def states(self) -> int:
        return int(self.a.shape[0])

    def poles(self) -> np.ndarray:
        """Eigenvalues of A [1/s]."""
        with threadpoolctl.threadpool_limits(1):
            return scipy.linalg.eigvals(self.a)

    def frequency_response(self, frequency_hz: np.ndarray | float) -> np.ndarray:
        """``H(i w) = C (i w I - A)^-1 B + D``, shape (frequencies, outputs, inputs).

        Uses the second-order modal form ``(Lambda - w^2 I + i w Z)^-1`` (the same
        matrix, half the size)."""
        n = self.order
        lam = -self.a[n:, :n]
        damping = -self.a[n:, n:]
        forcing = self.b[n:]
        c_disp, c_vel = self.c[:, :n], self.c[:, n:]
        freqs = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        out = np.empty((freqs.size, self.c.shape[0], self.b.shape[1]), dtype=complex)
        with threadpoolctl.threadpool_limits(1):
            for i, f in enumerate(freqs):
                w = 2.0 * math.pi * f
                eta = np.linalg.solve(lam - w**2 * np.eye(n) + 1j * w * damping, forcing)
                out[i] = (c_disp + 1j * w * c_vel) @ eta + self.d
        return out

    def to_arrays(self) -> dict[str, Any]:
        """The arrays and names of the ``.npz`` / ``.mat`` files."""
        return {
            "A": self.a, "B": self.b, "C": self.c, "D": self.d,
            "input_names": np.array(self.input_names, dtype=object),
            "input_units": np.array(self.input_units, dtype=object),
            "output_names": np.array(self.output_names, dtype=object),
            "output_units": np.array(self.output_units, dtype=object),
            "state_names": np.array(self.state_names, dtype=object),
            "modal_frequencies_hz": self.modal_frequencies_hz,
            "full_order": np.array(self.full_order),
        }

    def save(self, path: str | Path) -> Path:
        """Write ``.npz`` (numpy) or ``.mat`` (MATLAB 5, scipy.io) by the file's suffix."""
        path = Path(path)
        suffix = path.suffix.lower()
        arrays = self.to_arrays()
        if suffix == ".npz":
            # names as plain unicode arrays: np.load needs no allow_pickle
            plain = {k: (np.array(v.tolist(), dtype=str) if getattr(v, "dtype", None) == object else v)
                     for k, v in arrays.items()}
            np.savez(path, **plain)
        elif suffix == ".mat":
            import scipy.io

            scipy.io.savemat(path, arrays, do_compression=True)
        else:
            raise ValueError(f"state-space file {path}: unsupported format {suffix or '(none)'}; "
                             f"allowed {', '.join(STATE_SPACE_FORMATS)}")
        return path

    def to_control(self) -> Any:
        """A python-control ``StateSpace`` with the signal names (``pip install '.[control]'``)."""
        try:
            import control
        except ImportError:
            raise ImportError("python-control is not installed; allowed: pip install '.[control]'") from None
        return control.ss(self.a, self.b, self.c, self.d, inputs=list(self.input_names),
                          outputs=list(self.output_names), states=list(self.state_names) or None)


@dataclass(frozen=True, eq=False)
class _ModalBasis:
    frequencies_hz: np.ndarray
    shapes: np.ndarray  # (free DOF, modes), mass-normalised
    modal_damping: np.ndarray


def modal_basis(model: LinearModel) -> _ModalBasis:
    """Every mode of the free DOF (``scipy.linalg.eigh``), the rigid-body modes' eigenvalues
    set to 0 (:func:`mbs_models.labels.rigid_body_modes`: as many as the model's boundary
    conditions leave rigid motions free, below its round-off level), and the modal
    damping matrix ``Phi^T C Phi``."""
    from .rigid_motions import zero_stiffness_motion_count
    from .labels import rigid_body_limit_hz, rigid_body_modes
    from .linear import refine_low_modes

    m_red, k_red = model.reduced()
    with threadpoolctl.threadpool_limits(1):
        eigenvalues, vectors = scipy.linalg.eigh(k_red, m_red, check_finite=False)
    limit_hz = rigid_body_limit_hz(np.diag(k_red), np.diag(m_red))
    limit = (2.0 * math.pi * limit_hz) ** 2
    if np.any(eigenvalues < -limit):
        raise RuntimeError(f"negative eigenvalue {eigenvalues.min():.3g}: the stiffness matrix is not positive semi-definite")
    rigid_count = zero_stiffness_motion_count(model)
    eigenvalues, vectors = refine_low_modes(k_red, m_red, eigenvalues, vectors, rigid_count, limit)
    rigid = rigid_body_modes(eigenvalues, rigid_count, limit_hz)
    eigenvalues = np.where(rigid, 0.0, np.maximum(eigenvalues, 0.0))
    c_red = model.reduced_damping()
    return _ModalBasis(np.sqrt(eigenvalues) / (2.0 * math.pi), vectors, vectors.T @ c_red @ vectors)


def build_state_space(
    model: LinearModel,
    inputs: tuple[str, ...] | list[str] = ("motor-torque", "axial-force"),
    outputs: tuple[str, ...] | list[str] = ("nut-position", "motor-angle"),
    modes: int | None = None,
    _basis: _ModalBasis | None = None,
) -> StateSpaceModel:
    """The state-space model of ``model`` (module docstring): full order (every mode of
    the free DOF) when ``modes`` is None, else the ``modes`` lowest modes that the
    inputs and outputs see, with the static correction of the others.  ValueError for
    an unknown or unavailable signal (or one a support fixes), or ``modes`` outside
    [1, the modes seen]."""
    inputs, outputs = tuple(inputs), tuple(outputs)
    for kind, names, allowed in (("input", inputs, INPUTS), ("output", outputs, OUTPUTS)):
        if not names:
            raise ValueError(f"no {kind}s given; allowed {', '.join(allowed)}")
        for name in names:
            if name not in allowed:
                raise ValueError(f"{kind} {name!r} is unknown; allowed {', '.join(allowed)}")
    total = model.dof_count
    free = model.free
    for name in inputs + outputs:
        row = signal_map(model, name)
        if not np.any(row[free]):
            raise ValueError(f"{name}: the supports fix the DOF it acts on; allowed: a signal on a free DOF")
    b_full = np.stack([signal_map(model, name)[free] for name in inputs], axis=1)
    c_full = np.stack([signal_map(model, name)[free] for name in outputs], axis=0)
    basis = modal_basis(model) if _basis is None else _basis
    seen = seen_modes(basis, b_full, c_full)
    if modes is not None and not (isinstance(modes, (int, np.integer)) and 1 <= modes <= seen.size):
        raise ValueError(f"modes = {modes!r} is out of range; allowed integers [1, {seen.size}] (the modes these "
                         f"inputs and outputs see, of {total})")
    kept = np.arange(total) if modes is None else seen[: int(modes)]
    n = kept.size
    phi = basis.shapes[:, kept]
    lam = (2.0 * math.pi * basis.frequencies_hz[kept]) ** 2
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -np.diag(lam)
    a[n:, n:] = -basis.modal_damping[np.ix_(kept, kept)]
    b = np.zeros((2 * n, len(inputs)))
    b[n:] = phi.T @ b_full
    c = np.zeros((len(outputs), 2 * n))
    velocity = np.array([name in _VELOCITY_OUTPUTS for name in outputs])
    c[~velocity, :n] = c_full[~velocity] @ phi
    c[velocity, n:] = c_full[velocity] @ phi
    d = np.zeros((len(outputs), len(inputs)))
    if n < total:  # static correction of the dropped (elastic) modes on the displacement outputs
        dropped = np.setdiff1d(np.arange(total), kept)
        rest = basis.shapes[:, dropped]
        w2 = (2.0 * math.pi * basis.frequencies_hz[dropped]) ** 2
        keep = w2 > 0.0
        residual = (c_full[~velocity] @ rest[:, keep]) / w2[keep] @ (rest[:, keep].T @ b_full)
        d[~velocity] = residual
    states = tuple(f"q{k + 1}" for k in range(n)) + tuple(f"dq{k + 1}" for k in range(n))
    return StateSpaceModel(a, b, c, d, inputs, outputs, n, n == total, basis.frequencies_hz[kept].copy(), states, kept)


def seen_modes(basis: _ModalBasis, b_full: np.ndarray, c_full: np.ndarray) -> np.ndarray:
    """Indices (ascending frequency) of the modes the inputs ``b_full`` (free DOF x inputs)
    and outputs ``c_full`` (outputs x free DOF) see (:data:`SEEN_MODE_TOLERANCE`)."""
    controls = np.abs(basis.shapes.T @ b_full)  # (modes, inputs)
    observes = np.abs(c_full @ basis.shapes).T  # (modes, outputs)
    pair = np.max(observes[:, :, None] * controls[:, None, :], axis=(1, 2))
    return np.flatnonzero(pair > SEEN_MODE_TOLERANCE * pair.max())


def reduction_errors(full: StateSpaceModel, reduced: StateSpaceModel) -> dict[str, Any]:
    """Error of a reduced model against the full order, ``max |H_r - H| / max |H|`` over
    the input-output pairs (each pair normalised by its own full-order magnitude), at DC
    and at the band edge (the highest kept mode's frequency; the first elastic mode's if
    every kept mode is rigid).  With rigid-body modes the response at DC is unbounded:
    "DC" is then 1e-3 of the lowest elastic frequency."""
    freqs = reduced.modal_frequencies_hz
    elastic = full.modal_frequencies_hz[full.modal_frequencies_hz > 0.0]
    edge = float(freqs.max()) if freqs.max() > 0.0 else float(elastic[0])
    rigid = bool(np.any(full.modal_frequencies_hz == 0.0))
    dc = 1e-3 * float(elastic[0]) if rigid else 0.0

    def error(f: float) -> float:
        h, h_r = full.frequency_response(f)[0], reduced.frequency_response(f)[0]
        scale = np.where(np.abs(h) > 0.0, np.abs(h), 1.0)
        return float(np.max(np.abs(h_r - h) / scale))

    return {"dc_hz": dc, "dc_relative_error": error(dc), "band_edge_hz": edge, "band_edge_relative_error": error(edge),
            "rigid_body_modes": int(np.count_nonzero(full.modal_frequencies_hz == 0.0))}
