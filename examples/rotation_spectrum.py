"""The excitation that rotation brings: a driven rotation with travelling errors, and its spectra.

The actuator of the driven-rotation tests (``tests/mbs_models/test_exudyn_torsion.py``):
the reduced test design (Table 1 with 5 threads on a 2 mm roller: 11 rollers, 110
contacts), the reduced screw pinned axially at z = 0 and turned there by the motor, the
nut a rigid body held against rotation by its mount and axially by a soft 1e4 N/m
housing.  The motor runs at ``SPEED_HZ`` after a smooth start of ``RAMP_S``, three times:

1. nominal (no errors: no excitation, docs/exudyn.md);
2. a 0.2 um bump on the nut's flanks at one azimuth (``LocalDefect``);
3. an eccentric screw (1 um runout of its thread axis).

The errors travel past the contact points as the screw and the carrier turn
(:mod:`mbs_models.exudyn.travelling_errors`).  Each error run minus the nominal run is
its response; the script prints the largest lines of the nut's axial motion and of one
contact force (rectangular window over exactly 3 carrier and 5 relative revolutions at
10 rev/s, so every kinematic line sits on a bin) next to the kinematic frequencies, and
writes ``rotation_spectrum.png``.

Run:  python examples/rotation_spectrum.py [OUTPUT.png]     (about 20 s)
"""

from __future__ import annotations

import dataclasses
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mbs_models import exudyn as em  # noqa: E402
from mbs_models.drive import DriveTrain  # noqa: E402
from mbs_models.exudyn.driven import DrivenRotationResult, driven_rotation  # noqa: E402
from mbs_models.exudyn.travelling_errors import LocalDefect, pass_frequencies_hz  # noqa: E402
from mbs_models.manufacturing_errors import ManufacturingErrors  # noqa: E402
from mbs_models.options import EndSupport, ModelOptions  # noqa: E402
from mbs_models.parameters import PRSADesign  # noqa: E402

SPEED_HZ = 10.0
RAMP_S = 0.05
WINDOW_S, SAMPLES = 0.8, 640
STEP_S = WINDOW_S / SAMPLES
DESIGN = dataclasses.replace(PRSADesign(), threads_per_roller=5, roller_length_m=2e-3)
OPTIONS = ModelOptions(form="roller", beam_theory="exudyn-linear", screw="reduced", nut="rigid",
                       left_end=EndSupport("pinned"), nut_housing_axial_stiffness_n_per_m=1e4, drive=DriveTrain())


def spectrum(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum of the last ``SAMPLES`` values (rectangular window)."""
    x = np.asarray(x)[-SAMPLES:]
    return np.fft.rfftfreq(SAMPLES, STEP_S), 2.0 * np.abs(np.fft.rfft(x - x.mean())) / SAMPLES


def top_lines(f: np.ndarray, a: np.ndarray, count: int = 4) -> str:
    order = np.argsort(a)[::-1][:count]
    return ", ".join(f"{f[i]:.2f} Hz: {a[i]:.3g}" for i in order)


def main(output: str = "rotation_spectrum.png") -> None:
    model = em.build_exudyn_model(DESIGN, OPTIONS, user_function="vectorized")
    em.solve_preload(model, check_eigenvalues=False)
    lines = pass_frequencies_hz(DESIGN, SPEED_HZ)
    print(f"screw {SPEED_HZ:g} rev/s: carrier f_c = {lines['carrier']:.4g} Hz, relative f_s - f_c = "
          f"{lines['screw_relative']:.4g} Hz, roller pass at the nut n f_c = {lines['nut_pass']:.4g} Hz, "
          f"at the screw n (f_s - f_c) = {lines['screw_pass']:.4g} Hz")

    def run(**errors: object) -> DrivenRotationResult:
        result = driven_rotation(model, 2 * math.pi * SPEED_HZ, RAMP_S + 0.02 + WINDOW_S, STEP_S, ramp_s=RAMP_S,
                                 **errors)  # type: ignore[arg-type]
        if not result.completed:
            raise SystemExit(f"the driven rotation failed: {result.message}")
        return result

    nominal = run()
    defect = run(defects=[LocalDefect("nut", 2e-7, 0.0, 0.5)])
    eccentric = run(errors=ManufacturingErrors(screw_eccentricity_um=1.0))
    count = model.contacts.count  # the nut side of roller 0's first thread
    series = {
        "nut defect: nut axial [nm]": 1e9 * (defect.nut_axial_m - nominal.nut_axial_m),
        "nut defect: one nut-side contact force [N]": defect.contact_forces_n[:, count] - nominal.contact_forces_n[:, count],
        "eccentric screw: nut axial [nm]": 1e9 * (eccentric.nut_axial_m - nominal.nut_axial_m),
        "eccentric screw: one nut-side contact force [N]":
            eccentric.contact_forces_n[:, count] - nominal.contact_forces_n[:, count],
    }
    figure, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for axis, (label, x) in zip(axes.T.ravel(), series.items()):
        f, a = spectrum(x)
        print(f"{label}: {top_lines(f, a)}")
        axis.semilogy(f, np.maximum(a, 1e-12 * max(a.max(), 1e-300)), lw=0.9)
        for name, style in (("nut_pass", "r--"), ("screw_relative", "g:"), ("carrier", "k:")):
            axis.axvline(lines[name], color=style[0], ls=style[1:], lw=0.8, label=f"{name} {lines[name]:.4g} Hz")
        axis.set_title(label, fontsize=9)
        axis.set_xlim(0.0, 200.0)
        axis.set_ylabel("amplitude")
        axis.grid(True, which="both", alpha=0.3)
    for axis in axes[1]:
        axis.set_xlabel("frequency [Hz]")
    axes[0, 0].legend(fontsize=7)
    figure.suptitle(f"Driven rotation at {SPEED_HZ:g} rev/s, errors read along each contact's path "
                    "(run minus the nominal run)", fontsize=10)
    figure.tight_layout()
    figure.savefig(output, dpi=110)
    print(f"wrote {output}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
