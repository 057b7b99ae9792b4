"""Typed results of the time-domain FRF runs (one job = one mode at one force amplitude).

The runs hand these dataclasses to the report and the plots; each knows how to
turn itself into the JSON of the ``prsa frf`` checkpoints and ``--json`` output
and back (:meth:`to_dict` / :meth:`from_dict`; the JSON keys are a public
interface and stay as they are).  SI units inside; the JSON keys say their unit
(``_hz``, ``_n``, ``_um``, ``_s``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal, Sequence

import numpy as np

from comparisons.frf.nonlinear import Envelope

Direction = Literal["up", "down"]
Channel = Literal["lateral", "axial"]
#: What an FRF curve of a run is: the whole-record FFT ratio of a sweep, or the
#: first harmonic of the response per unit force (stepped sine, harmonic balance).
FRFKind = Literal["fft-ratio", "first-harmonic"]


def _opt(x: Any) -> float | None:
    return None if x is None else float(x)


def _exact_preimage(stored: Any, forward: Any, backward: Any) -> np.ndarray:
    """The SI value(s) ``x`` with ``forward(x) == stored`` bit for bit, near ``backward(stored)``.

    The JSON holds values in display units (``response_amplitude_um = 1e6 * m``,
    ``phase_deg = degrees(rad)``).  Reading back with the plain inverse
    (``1e-6 * um``) can land one ulp off, and the resumed run then writes a number
    one ulp off the uninterrupted one.  The value that ``forward`` maps onto the
    stored number exists (the stored number was made that way) and lies within a few
    ulps of the plain inverse: step towards it until the round trip is exact.
    """
    target = np.asarray(stored, dtype=float)
    x = np.asarray(backward(target), dtype=float).copy()
    for _ in range(8):
        image = np.asarray(forward(x), dtype=float)
        off = (image != target) & np.isfinite(target)
        if not off.any():
            break
        x[off] = np.nextafter(x[off], np.where(image[off] < target[off], np.inf, -np.inf))
    return x


def _from_micro(value: Any) -> float:
    """SI value of a ``*_um`` JSON number, exact on the round trip (:func:`_exact_preimage`)."""
    return float(_exact_preimage(float(value), lambda m: 1e6 * m, lambda u: 1e-6 * u))


@dataclass(frozen=True, eq=False)
class FRFCurve:
    """A receptance curve [m/N] of one run (complex, phasor convention ``Re(H e^{i w t})``)."""

    frequency_hz: np.ndarray
    response_per_force: np.ndarray
    kind: FRFKind = "fft-ratio"

    def to_dict(self) -> dict[str, Any]:
        return {
            "frequency_hz": self.frequency_hz.tolist(),
            "real": self.response_per_force.real.tolist(),
            "imag": self.response_per_force.imag.tolist(),
            "kind": self.kind,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "FRFCurve":
        return cls(
            np.asarray(data["frequency_hz"], dtype=float),
            np.asarray(data["real"], dtype=float) + 1j * np.asarray(data["imag"], dtype=float),
            data.get("kind", "fft-ratio"),
        )


def envelope_from_dict(data: dict[str, Any]) -> Envelope:
    """The tracking-filter envelope of a sweep from its JSON (:meth:`Envelope.to_dict`)."""
    freq = np.asarray(data["frequency_hz"], dtype=float)
    phase_rad = _exact_preimage(np.asarray(data["phase_deg"], dtype=float), np.degrees, np.radians)
    return Envelope(freq, np.asarray(data["amplitude"], dtype=float), phase_rad,
                    np.zeros(freq.size), data["direction"])


@dataclass(frozen=True, eq=False)
class SweepResult:
    """One simulated sweep (or stepped sine) of one mode at one force amplitude.

    Attributes
    ----------
    mode : int
        1 = f1 (the swing), 2 = f2 (the axial mode): the run's analysed modes.
    label : str
        The mode's label (:mod:`mbs_models.labels`).
    direction : {"up", "down"}
    amplitude_n : float
    channel : {"lateral", "axial"}
        Response component at the sensor.
    band_hz : (float, float)
    completed : bool
        The integration reached the end (else ``message`` says where and why it stopped).
    message : str
    stopped_at_s : float
    steps : int
    wall_s : float
    contact_loss : bool
        Some thread contact force reached 0 during the run.
    contact_loss_onset_s, contact_loss_onset_hz : float or None
        When and at which excitation frequency the first contact opened.
    min_contact_force_n : float or None
    natural_frequency_hz, damping_ratio : float or None
        Single-mode fit of the FRF (JSON ``frequency_hz``, ``damping_ratio``);
        ``identification`` names the method or why it failed.
    period_corrected_frequency_hz : float or None
        ``natural_frequency_hz`` corrected for the integrator's period error at the
        run's time step (:func:`mbs_models.integrator.period_corrected_frequency_hz`;
        JSON ``frequency_corrected_hz``).
    peak_frequency_hz, response_amplitude_m : float or None
        Peak of the envelope (sweeps) or of the first-harmonic points (stepped):
        frequency and first-harmonic response amplitude.
    frf : FRFCurve or None
    envelope : Envelope or None
    steady_state_points, points : int or None
        Stepped sine: dwells that reached a steady state, and dwells evaluated.
    caveats : tuple of str
        What the numbers of this run do NOT mean (e.g. an FFT ratio across a jump).
    """

    mode: int
    label: str
    direction: Direction
    amplitude_n: float
    channel: Channel
    band_hz: tuple[float, float]
    completed: bool
    message: str
    stopped_at_s: float
    steps: int
    wall_s: float
    contact_loss: bool
    contact_loss_onset_s: float | None
    contact_loss_onset_hz: float | None
    min_contact_force_n: float | None
    natural_frequency_hz: float | None = None
    damping_ratio: float | None = None
    identification: str | None = None
    peak_frequency_hz: float | None = None
    response_amplitude_m: float | None = None
    frf: FRFCurve | None = None
    envelope: Envelope | None = None
    steady_state_points: int | None = None
    points: int | None = None
    caveats: tuple[str, ...] = ()
    period_corrected_frequency_hz: float | None = None

    @property
    def response_amplitude_um(self) -> float | None:
        return None if self.response_amplitude_m is None else 1e6 * self.response_amplitude_m

    @property
    def status(self) -> str:
        """What this sweep's numbers are worth (JSON ``status``, marked in the text):

        * ``ok``: completed, identified;
        * ``aborted``: the integration stopped early (``message`` says where and
          why); no FRF, and ``contact_loss`` covers only the simulated part;
        * ``no result``: completed, but neither a fit nor an envelope peak came out;
        * ``unidentified``: completed, the single-mode fit failed
          (``identification`` says why), the envelope peak stands.
        """
        if not self.completed:
            return "aborted"
        if self.natural_frequency_hz is None and self.peak_frequency_hz is None:
            return "no result"
        if self.natural_frequency_hz is None:
            return "unidentified"
        return "ok"

    def peak_row(self) -> dict[str, Any]:
        """The ``prsa frf --json`` entry of ``peaks`` (public keys)."""
        return {
            "amplitude_n": self.amplitude_n,
            "direction": self.direction,
            "mode": self.mode,
            "label": self.label,
            "frequency_hz": self.natural_frequency_hz,
            "frequency_corrected_hz": self.period_corrected_frequency_hz,
            "damping_ratio": self.damping_ratio,
            "response_amplitude_um": self.response_amplitude_um,
            "contact_loss": self.contact_loss,
            "peak_frequency_hz": self.peak_frequency_hz,
            "identification": self.identification,
            "contact_loss_onset_hz": self.contact_loss_onset_hz,
            "min_contact_force_n": self.min_contact_force_n,
            "completed": self.completed,
            "status": self.status,
            "message": self.message,
            "caveats": list(self.caveats),
        }

    def to_dict(self) -> dict[str, Any]:
        out = {
            **self.peak_row(),
            "channel": self.channel,
            "band_hz": list(self.band_hz),
            "stopped_at_s": self.stopped_at_s,
            "steps": self.steps,
            "wall_s": self.wall_s,
            "contact_loss_onset_s": self.contact_loss_onset_s,
        }
        if self.frf is not None:
            out["frf"] = self.frf.to_dict()
        if self.envelope is not None:
            out["envelope"] = self.envelope.to_dict()
        if self.points is not None:
            out["points"] = self.points
            out["steady_state_points"] = self.steady_state_points
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "SweepResult":
        return cls(
            mode=int(data["mode"]),
            label=str(data.get("label", "")),
            direction=data["direction"],
            amplitude_n=float(data["amplitude_n"]),
            channel=data["channel"],
            band_hz=(float(data["band_hz"][0]), float(data["band_hz"][1])),
            completed=bool(data["completed"]),
            message=str(data["message"]),
            stopped_at_s=float(data["stopped_at_s"]),
            steps=int(data["steps"]),
            wall_s=float(data["wall_s"]),
            contact_loss=bool(data["contact_loss"]),
            contact_loss_onset_s=_opt(data.get("contact_loss_onset_s")),
            contact_loss_onset_hz=_opt(data.get("contact_loss_onset_hz")),
            min_contact_force_n=_opt(data.get("min_contact_force_n")),
            natural_frequency_hz=_opt(data.get("frequency_hz")),
            damping_ratio=_opt(data.get("damping_ratio")),
            identification=data.get("identification"),
            peak_frequency_hz=_opt(data.get("peak_frequency_hz")),
            response_amplitude_m=None if data.get("response_amplitude_um") is None else _from_micro(data["response_amplitude_um"]),
            frf=FRFCurve.from_dict(data["frf"]) if "frf" in data else None,
            envelope=envelope_from_dict(data["envelope"]) if "envelope" in data else None,
            steady_state_points=data.get("steady_state_points"),
            points=data.get("points"),
            caveats=tuple(data.get("caveats", ())),
            period_corrected_frequency_hz=_opt(data.get("frequency_corrected_hz")),
        )


@dataclass(frozen=True)
class PreloadCheck:
    """The Exudyn model's preloaded static state against the contact laws (SI)."""

    displacement_m: float
    expected_displacement_m: float
    force_error: float
    negative_eigenvalues: int

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "PreloadCheck":
        return cls(_from_micro(data["displacement_um"]), _from_micro(data["expected_displacement_um"]),
                   float(data["force_error"]), int(data["negative_eigenvalues"]))

    def to_dict(self) -> dict[str, Any]:
        return {
            "displacement_um": 1e6 * self.displacement_m,
            "expected_displacement_um": 1e6 * self.expected_displacement_m,
            "displacement_error": self.displacement_m / self.expected_displacement_m - 1.0
            if self.expected_displacement_m else math.nan,
            "force_error": self.force_error,
            "negative_eigenvalues": self.negative_eigenvalues,
        }


@dataclass(frozen=True, eq=False)
class JobResult:
    """One job of an FRF run: one mode at one force amplitude, all its sweeps.

    ``exudyn_linear_hz`` / ``exudyn_labels``: the Exudyn model's linearised modes at
    the preload (the time-domain model's own small-amplitude reference).
    ``static_state``: for a design with manufacturing errors, the Exudyn model's static
    state with them (:func:`comparisons.frf.jobs.error_static_state`; None without errors).
    """

    mode: int
    amplitude_n: float
    spec_key: str
    setup_s: float
    wall_s: float
    exudyn_linear_hz: tuple[float, ...]
    exudyn_labels: tuple[str, ...]
    preload: PreloadCheck
    sweeps: tuple[SweepResult, ...] = field(default_factory=tuple)
    static_state: dict[str, Any] | None = None

    @property
    def complete(self) -> bool:
        return all(s.completed for s in self.sweeps)

    def exudyn_frequency_hz(self, label: str | None, near_hz: float | None = None) -> float | None:
        """The Exudyn linearised frequency of the analysed mode: the lowest elastic
        mode (``label=None``) or the lowest mode with this label; with ``near_hz``
        the one (of that label) nearest to it (the analysed mode need not be the
        lowest: modes damped beyond identification are skipped)."""
        if not self.exudyn_linear_hz:
            return None
        matches = [f for f, l in zip(self.exudyn_linear_hz, self.exudyn_labels) if label is None or l == label]
        if not matches:
            return None
        if near_hz is not None:
            return min(matches, key=lambda f: abs(f - near_hz))
        return matches[0]

    def to_dict(self) -> dict[str, Any]:
        return {
            "mode": self.mode,
            "amplitude_n": self.amplitude_n,
            "spec_key": self.spec_key,
            "complete": self.complete,
            "setup_s": self.setup_s,
            "wall_s": self.wall_s,
            "exudyn_linear_hz": list(self.exudyn_linear_hz),
            "exudyn_labels": list(self.exudyn_labels),
            "preload": self.preload.to_dict(),
            "sweeps": [s.to_dict() for s in self.sweeps],
        } | ({} if self.static_state is None else {"static_state": self.static_state})

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "JobResult":
        return cls(
            mode=int(data["mode"]),
            amplitude_n=float(data["amplitude_n"]),
            spec_key=str(data["spec_key"]),
            setup_s=float(data["setup_s"]),
            wall_s=float(data["wall_s"]),
            exudyn_linear_hz=tuple(float(f) for f in data["exudyn_linear_hz"]),
            exudyn_labels=tuple(str(x) for x in data["exudyn_labels"]),
            preload=PreloadCheck.from_dict(data["preload"]),
            sweeps=tuple(SweepResult.from_dict(s) for s in data["sweeps"]),
            static_state=data.get("static_state"),
        )


def sweeps_of(jobs: Sequence[JobResult], mode: int | None = None) -> list[SweepResult]:
    """All sweeps of the jobs (of one mode), in job order."""
    return [s for job in jobs if mode is None or job.mode == mode for s in job.sweeps]
