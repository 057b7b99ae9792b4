"""What every checkpoint and cache key covers.

Keys of the package:

* ``FRFRunSpec.key(design)`` + ``jobs.job_key`` -- the checkpoints of ``prsa frf`` (resume);
* the sweep point key (``SweepPoint.key``) and the manifest fingerprint
  (``SweepSpec.fingerprint``) -- ``prsa sweep --resume``, with ``SweepStore.read_point``;
* ``comparisons.hbm.check._MODELS`` -- the Exudyn model cache of the HB time-domain check;
* ``mbs_models.beam._element_matrices`` (``functools.lru_cache``).

For each: changing any input that changes the result (every design field, every spec
field that matters, the preset, the physics options) changes the key; what does not
change the result (workers, output directory, the spec's name, where the base design
file lives) leaves it.  The keys cover the preset's modelling options themselves (a
re-calibrated preset recomputes), and the time-domain check of an HB run carries that run's
model changes.
"""

from __future__ import annotations

import dataclasses
import math
import shutil
from dataclasses import fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from comparisons.frf import jobs, runs
from comparisons.frf.results import JobResult, PreloadCheck, SweepResult
from comparisons.frf.spec import FRFRunSpec, model_options
from comparisons.runtime.checkpoints import write_checkpoint
from contact_laws import Material
from mbs_models.design_files import design_from_dict, design_to_toml
from mbs_models.options import DampingSpec
from mbs_models.parameter_ranges import CHOICES, ParameterError
from mbs_models.parameters import PRSADesign
from mbs_models import presets as P

BASE = PRSADesign()


def _changed_value(name: str, value: Any) -> list[Any]:
    """Candidate changed values of a design field (the first valid one is used)."""
    if name in CHOICES:
        return [c for c in CHOICES[name] if c != value]
    if dataclasses.is_dataclass(value) and not isinstance(value, Material):  # e.g. the manufacturing errors
        numeric = [f.name for f in dataclasses.fields(value) if isinstance(getattr(value, f.name), float)]
        return [replace(value, **{name: 0.5}) for name in numeric]
    if isinstance(value, Material):
        return [replace(value, youngs_modulus_pa=value.youngs_modulus_pa * 1.01),
                replace(value, density_kg_per_m3=value.density_kg_per_m3 * 1.01)]
    if value is None:
        return [1.0e-3 * k for k in (10.0, 5.0, 2.0, 1.0, 0.5)]
    if isinstance(value, bool):
        return [not value]
    if isinstance(value, int):
        return [value + 1, value - 1]
    if value == 0.0:
        return [0.1, 1e-3]
    return [value * f for f in (1.001, 0.999, 1.05, 0.95)]


def design_variants() -> dict[str, PRSADesign]:
    """One valid design per field, differing from the default in that field only."""
    out = {}
    for f in fields(PRSADesign):
        for candidate in _changed_value(f.name, getattr(BASE, f.name)):
            try:
                out[f.name] = replace(BASE, **{f.name: candidate})
                break
            except (ParameterError, ValueError):
                continue
    return out


VARIANTS = design_variants()


def test_every_design_field_has_a_variant():
    assert set(VARIANTS) == {f.name for f in fields(PRSADesign)}


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_design_toml_and_back_keeps_every_field(name):
    """The keys hash ``design_to_toml``: it must hold every field, and read back the same design."""
    design = VARIANTS[name]
    import tomllib

    assert design_to_toml(design) != design_to_toml(BASE)
    assert design_from_dict(tomllib.loads(design_to_toml(design))) == design


# -- prsa frf -----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_frf_key_covers_every_design_field(name):
    spec = FRFRunSpec()
    assert spec.key(VARIANTS[name]) != spec.key(BASE)


SPEC_CHANGES = {
    "preset": "study",
    "band_hz": (150.0, 200.0),
    "amplitude_fractions": (0.5,),
    "method": "stepped",
    "directions": ("up",),
    "lumped_contacts": 5,
    "band_fraction": 0.1,
    "rate_factor": 0.5,
    "tail_time_constants": 5.0,
    "omega_h": 0.2,
    "samples_per_cycle": 20.0,
    "force_z_m": 0.01,
    "force_direction": (0.0, 1.0, 0.0),
    "stepped_points": 11,
    "damping": DampingSpec(rayleigh_mass_per_s=10.0),
    "screw": "beam",
    "screw_modes": 12,
    "newton_relative_tolerance": 1e-4,
    "model_changes": (("compliance", "series"),),
}
#: Fields that do not change a job's result: another amplitude is another job (its own
#: key), and the number of analysed modes does not change mode 1 (or 2).
SPEC_FREE = {"amplitudes_n": (1.0, 2.0), "modes": 1}


def test_every_spec_field_is_classified():
    assert set(SPEC_CHANGES) | set(SPEC_FREE) == {f.name for f in fields(FRFRunSpec)}


@pytest.mark.parametrize("name", sorted(SPEC_CHANGES))
def test_frf_key_covers_every_spec_field_that_changes_a_job(name):
    assert replace(FRFRunSpec(), **{name: SPEC_CHANGES[name]}).key(BASE) != FRFRunSpec().key(BASE)


@pytest.mark.parametrize("name", sorted(SPEC_FREE))
def test_frf_key_ignores_amplitudes_and_mode_count(name):
    assert replace(FRFRunSpec(), **{name: SPEC_FREE[name]}).key(BASE) == FRFRunSpec().key(BASE)


def test_damping_field_by_field_changes_the_key():
    base = FRFRunSpec(damping=P.DEFAULT_DAMPING)
    for f in fields(DampingSpec):
        value = getattr(P.DEFAULT_DAMPING, f.name)
        changed = "hunt-crossley" if isinstance(value, str) else value * 1.5 + 1e-3
        assert replace(base, damping=replace(P.DEFAULT_DAMPING, **{f.name: changed})).key(BASE) != base.key(BASE)


def test_job_key_covers_mode_and_exact_amplitude():
    key = FRFRunSpec().key(BASE)
    assert jobs.job_key(key, 1, 1.0) != jobs.job_key(key, 2, 1.0)
    assert jobs.job_key(key, 1, 1.0) != jobs.job_key(key, 1, math.nextafter(1.0, 2.0))
    assert jobs.job_key(key, 1, 1.0) != jobs.job_key(FRFRunSpec(preset="study").key(BASE), 1, 1.0)
    assert jobs.job_tag(1, 1.0) != jobs.job_tag(1, math.nextafter(1.0, 2.0))
    assert jobs.job_tag(1, 1.0) != jobs.job_tag(2, 1.0)


def test_frf_key_covers_the_presets_model_options(monkeypatch):
    before = FRFRunSpec().key(BASE)
    preset = P.PRESETS[P.DEFAULT_PRESET]
    monkeypatch.setitem(P.PRESETS, P.DEFAULT_PRESET, replace(preset, options=replace(preset.options, extra_mass_kg=1.0)))
    assert model_options(FRFRunSpec()).extra_mass_kg == 1.0  # the run would model this
    assert FRFRunSpec().key(BASE) != before


# -- resume at run level (a fake job: the key logic of run_frf, no simulation) --------------------
RUN_CALLS: list[tuple[float, str]] = []


def _fake_run_job(design_toml, spec, plan, amplitude_n, out_dir, progress=None):
    import tomllib

    design = design_from_dict(tomllib.loads(design_toml))
    RUN_CALLS.append((amplitude_n, design_toml))
    sweep = SweepResult(
        mode=plan.mode, label=plan.label, direction="up", amplitude_n=float(amplitude_n), channel=plan.channel,
        band_hz=(plan.low_hz, plan.high_hz), completed=True, message="completed", stopped_at_s=1.0, steps=10,
        wall_s=0.0, contact_loss=False, contact_loss_onset_s=None, contact_loss_onset_hz=None, min_contact_force_n=1.0,
        natural_frequency_hz=plan.linear_hz, damping_ratio=0.01, identification="sdof-fit",
        peak_frequency_hz=plan.linear_hz, response_amplitude_m=1e-6,
    )
    result = JobResult(plan.mode, float(amplitude_n), spec.key(design), 0.0, 0.0, (plan.linear_hz,), (plan.label,),
                       PreloadCheck(1e-6, 1e-6, 0.0, 0), (sweep,))
    if out_dir is not None:
        write_checkpoint(out_dir, jobs.job_tag(plan.mode, amplitude_n), jobs.job_key(result.spec_key, plan.mode, amplitude_n),
                         result.to_dict())
    return result


@pytest.fixture
def fake_runs(monkeypatch):
    from tests.reduced import REDUCED

    RUN_CALLS.clear()
    monkeypatch.setattr(runs, "run_job", _fake_run_job)
    return REDUCED


SMALL = FRFRunSpec(modes=1, amplitudes_n=(1.0, 2.0), directions=("up",), lumped_contacts=None)


def test_resume_after_a_design_change_recomputes_every_job(fake_runs, tmp_path):
    design = fake_runs
    runs.run_frf(design, SMALL, tmp_path, workers=1)
    assert len(RUN_CALLS) == 2
    RUN_CALLS.clear()
    runs.run_frf(design, SMALL, tmp_path, resume=True, workers=1)
    assert RUN_CALLS == []  # same design: all reused
    changed = replace(design, axial_preload_n=4000.0)
    result = runs.run_frf(changed, SMALL, tmp_path, resume=True, workers=1)
    assert [a for a, _ in RUN_CALLS] == [1.0, 2.0]
    assert all(text == design_to_toml(changed) for _, text in RUN_CALLS)
    assert result.reused == 0 and len(result.rejected_checkpoints) == 2
    assert all("another spec, design or amplitude" in note for note in result.rejected_checkpoints)


def test_resume_after_a_spec_change_recomputes_and_an_added_amplitude_reuses(fake_runs, tmp_path):
    design = fake_runs
    runs.run_frf(design, SMALL, tmp_path, workers=1)
    RUN_CALLS.clear()
    more = replace(SMALL, amplitudes_n=(1.0, 2.0, 3.0))
    result = runs.run_frf(design, more, tmp_path, resume=True, workers=1)
    assert [a for a, _ in RUN_CALLS] == [3.0] and result.reused == 2
    RUN_CALLS.clear()
    damped = replace(more, damping=DampingSpec(rayleigh_mass_per_s=30.0, contact_damping_ratio=0.02))
    result = runs.run_frf(design, damped, tmp_path, resume=True, workers=1)
    assert [a for a, _ in RUN_CALLS] == [1.0, 2.0, 3.0] and result.reused == 0


def test_output_directory_and_workers_are_not_in_the_key(fake_runs, tmp_path):
    design = fake_runs
    runs.run_frf(design, SMALL, tmp_path / "a", workers=1)
    shutil.copytree(tmp_path / "a", tmp_path / "b", ignore=shutil.ignore_patterns(".prsa-lock"))
    RUN_CALLS.clear()
    result = runs.run_frf(design, SMALL, tmp_path / "b", resume=True, workers=4)
    assert RUN_CALLS == [] and result.reused == 2


# -- prsa sweep -----------------------------------------------------------------------------------
def _spec(text: str, name: str = "sweep", base_dir: Path | None = None):
    import tomllib

    from comparisons.sweeps.spec import parse_sweep_spec

    return parse_sweep_spec(tomllib.loads(text), base_dir or Path("."), name)


SWEEP = '[sweep]\naxial_preload_n = [4000, 5000]\n'


@pytest.mark.parametrize("job", ["stiffness", "modes", "frf"])
@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_sweep_point_key_covers_every_design_field(job, name):
    """A base-design field changed through [design] changes every point's key (and the fingerprint)."""
    design = VARIANTS[name]
    if name == "axial_preload_n":
        design = replace(BASE, contact_angle_rad=BASE.contact_angle_rad * 1.001)  # the swept field itself
    import tomllib

    table = {k: v for k, v in tomllib.loads(design_to_toml(design)).items()}
    base = _spec(f'job = "{job}"\n' + SWEEP)
    with_design = _spec_from(dict(job=job, sweep={"axial_preload_n": [4000, 5000]}, design=table))
    assert all(a.key != b.key for a, b in zip(base.points, with_design.points))
    assert base.fingerprint() != with_design.fingerprint()


def _spec_from(data: dict, name: str = "sweep"):
    from comparisons.sweeps.spec import parse_sweep_spec

    return parse_sweep_spec(data, Path("."), name)


def test_sweep_point_keys_differ_between_points_and_jobs():
    for job in ("stiffness", "modes", "frf"):
        spec = _spec(f'job = "{job}"\n' + SWEEP)
        assert spec.points[0].key != spec.points[1].key
    keys = {job: _spec(f'job = "{job}"\n' + SWEEP).points[0].key for job in ("stiffness", "modes", "frf")}
    assert len(set(keys.values())) == 3


JOB_OPTIONS = {
    "stiffness": ['method = "hamrock-brewe"', "thread_load_n = 10.0", "axial_load_n = 4000.0"],
    "modes": ['form = "roller"', "count = 8"],
    "frf": ["amplitudes_n = [1.0]", "band_hz = [150.0, 200.0]", 'method = "stepped"', 'direction = "up"', "modes = 1",
            'contacts = "lumped:5"', "band_fraction = 0.1", "rate_factor = 0.5", "tail_time_constants = 5.0",
            "omega_h = 0.2", "samples_per_cycle = 20.0", "stepped_points = 11", "force_z_mm = 10.0",
            "damping = { rayleigh_mass_per_s = 10.0 }"],
}


@pytest.mark.parametrize("job,line", [(j, line) for j, lines in JOB_OPTIONS.items() for line in lines])
def test_sweep_point_key_covers_every_job_option(job, line):
    base = _spec(f'job = "{job}"\n' + SWEEP)
    changed = _spec(f'job = "{job}"\n' + SWEEP + f"[{job}]\n{line}\n")
    assert all(a.key != b.key for a, b in zip(base.points, changed.points))
    assert base.fingerprint() != changed.fingerprint()


def test_every_option_field_of_every_job_is_exercised():
    from comparisons.sweeps.jobs import ModesJobOptions, StiffnessJobOptions, _FRF_KEYS

    assert {line.split("=")[0].strip() for line in JOB_OPTIONS["stiffness"]} == {f.name for f in fields(StiffnessJobOptions)}
    assert {line.split("=")[0].strip() for line in JOB_OPTIONS["modes"]} == {f.name for f in fields(ModesJobOptions)}
    assert {line.split("=")[0].strip() for line in JOB_OPTIONS["frf"]} == set(_FRF_KEYS)


@pytest.mark.parametrize("job", ["modes", "frf"])
def test_sweep_point_key_covers_the_preset(job):
    base = _spec(f'job = "{job}"\n' + SWEEP)
    other = _spec(f'job = "{job}"\npreset = "study"\n' + SWEEP)
    assert all(a.key != b.key for a, b in zip(base.points, other.points))
    assert base.fingerprint() != other.fingerprint()


def test_sweep_point_key_covers_the_presets_model_options(monkeypatch):
    before = _spec('job = "modes"\n' + SWEEP).points[0].key
    preset = P.PRESETS[P.DEFAULT_PRESET]
    monkeypatch.setitem(P.PRESETS, P.DEFAULT_PRESET, replace(preset, options=replace(preset.options, extra_mass_kg=1.0)))
    assert _spec('job = "modes"\n' + SWEEP).points[0].key != before


def test_sweep_key_ignores_name_base_file_location_and_engine(tmp_path):
    from mbs_models.design_files import save_design

    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    design = replace(BASE, contact_angle_rad=math.radians(40.0))
    save_design(design, tmp_path / "a" / "one.toml")
    save_design(design, tmp_path / "b" / "two.toml")
    first = _spec('job = "modes"\nparams = "one.toml"\n' + SWEEP, "first", tmp_path / "a")
    second = _spec('job = "modes"\nparams = "two.toml"\n' + SWEEP, "second", tmp_path / "b")
    assert [p.key for p in first.points] == [p.key for p in second.points]
    assert first.fingerprint() == second.fingerprint()
    # the same design given inline is the same computation
    inline = _spec_from({"job": "modes", "design": {"contact_angle_deg": 40.0}, "sweep": {"axial_preload_n": [4000, 5000]}})
    assert [p.key for p in inline.points] == [p.key for p in first.points]


def test_sweep_fingerprint_covers_values_combine_and_order_of_points():
    a = _spec('job = "modes"\n[sweep]\naxial_preload_n = [4000, 5000]\ncontact_angle_deg = [40, 45]\n')
    b = _spec('job = "modes"\n[sweep]\naxial_preload_n = [4000, 6000]\ncontact_angle_deg = [40, 45]\n')
    c = _spec('job = "modes"\ncombine = "zip"\n[sweep]\naxial_preload_n = [4000, 5000]\ncontact_angle_deg = [40, 45]\n')
    assert len({a.fingerprint(), b.fingerprint(), c.fingerprint()}) == 3
    # a point's key is its design's, whatever its index
    d = _spec('job = "modes"\n[sweep]\naxial_preload_n = [5000, 4000]\ncontact_angle_deg = [40, 45]\n')
    assert {p.key for p in a.points} == {p.key for p in d.points}


def test_sweep_store_refuses_a_point_of_another_key(tmp_path):
    from comparisons.sweeps.store import SweepStore

    store = SweepStore(tmp_path, 2)
    (tmp_path / "points").mkdir()
    path = store.write_point(0, "aaaa", {"axial_preload_n": 4000}, {"status": "done", "result": {"f1_hz": 1.0}})
    assert store.read_point(path, 0, "aaaa")[0] is not None
    payload, reason = store.read_point(path, 0, "bbbb")
    assert payload is None and "another design or job" in reason
    payload, reason = store.read_point(path, 1, "aaaa")
    assert payload is None and "not this point" in reason


def test_sweep_resume_after_a_base_design_change_recomputes(tmp_path):
    """The manifest refuses a resume of a changed spec (the base design is part of it)."""
    from comparisons.sweeps.jobs import SweepSpecError
    from comparisons.sweeps.spec import manifest_of
    from comparisons.sweeps.store import SweepStore

    spec = _spec('job = "stiffness"\n' + SWEEP)
    store = SweepStore(tmp_path, spec.point_count)
    store.write_manifest(manifest_of(spec))
    changed = _spec_from({"job": "stiffness", "design": {"contact_angle_deg": 40.0}, "sweep": {"axial_preload_n": [4000, 5000]}})
    with pytest.raises(SweepSpecError, match="base_design_sha256"):
        store.open(manifest_of(changed), [p.key for p in changed.points], resume=True)
    state = store.open(manifest_of(spec), [p.key for p in spec.points], resume=True)
    assert state.resumed


# -- the HB check's Exudyn model cache -----------------------------------------------------------
@pytest.fixture
def counted_builds(monkeypatch):
    pytest.importorskip("exudyn")
    import mbs_models.exudyn as exu
    from comparisons.hbm import check

    built: list[Any] = []

    def build(design, options, **kwargs):
        built.append((design, options))
        return object()

    monkeypatch.setattr(exu, "build_exudyn_model", build)
    monkeypatch.setattr(exu, "solve_preload", lambda model, **kw: None)
    monkeypatch.setattr(exu, "quiet_console", lambda: None)
    monkeypatch.setattr(check, "_MODELS", {})
    return built


def _task(design: PRSADesign = BASE, spec: FRFRunSpec = FRFRunSpec(), mode: int = 1):
    from comparisons.hbm.check import _Task

    class _Plan:
        pass

    plan = _Plan()
    plan.mode = mode
    plan.force_direction = (1.0, 0.0, 0.0) if mode == 1 else (0.0, 0.0, 1.0)
    return _Task(design_toml=design_to_toml(design), frf_spec=spec, plan=plan, amplitude_n=1.0, frequency_hz=100.0,  # type: ignore[arg-type]
                 displacement=np.zeros(1), velocity=np.zeros(1), periods=1.0, measure_periods=1, steps_per_period=8)


def test_check_model_cache_rebuilds_for_design_spec_and_mode(counted_builds):
    from comparisons.hbm.check import _model_for

    _model_for(_task())
    _model_for(_task())
    assert len(counted_builds) == 1
    for task in (_task(VARIANTS["axial_preload_n"]), _task(spec=FRFRunSpec(damping=DampingSpec(rayleigh_mass_per_s=1.0))),
                 _task(spec=FRFRunSpec(preset="study")), _task(mode=2)):
        before = len(counted_builds)
        _model_for(task)
        assert len(counted_builds) == before + 1
    design, options = counted_builds[-1]
    assert design == BASE and options == model_options(FRFRunSpec())


def test_check_models_carry_the_hb_runs_model_changes(monkeypatch):
    from comparisons.hbm import check
    from comparisons.hbm.solve import HBMSpec
    import mbs_models.linear as linear

    seen: list[Any] = []
    real = linear.build_linear_model

    def capture(design, options=None):
        seen.append(options)
        return real(design, options)

    monkeypatch.setattr(linear, "build_linear_model", capture)

    class _Result:
        spec = HBMSpec(model_changes=(("compliance", "series"),))
        plans: tuple = ()

    check.run_check(BASE, _Result())  # type: ignore[arg-type]
    assert seen and seen[-1].compliance == "series"


# -- the beam element cache -----------------------------------------------------------------------
def test_beam_element_cache_key_covers_length_section_material_and_theory():
    from mbs_models.beam import BeamSection, beam_element_matrices

    steel = BASE.screw_material
    base = beam_element_matrices(0.01, BeamSection(0.0105, steel), "timoshenko")
    for other in (
        beam_element_matrices(0.011, BeamSection(0.0105, steel), "timoshenko"),
        beam_element_matrices(0.01, BeamSection(0.011, steel), "timoshenko"),
        beam_element_matrices(0.01, BeamSection(0.0105, replace(steel, youngs_modulus_pa=2.0e11)), "timoshenko"),
        beam_element_matrices(0.01, BeamSection(0.0105, replace(steel, poisson_ratio=0.25)), "timoshenko"),
        beam_element_matrices(0.01, BeamSection(0.0105, steel), "euler-bernoulli"),
    ):
        assert not np.array_equal(other[0], base[0])
    heavier = beam_element_matrices(0.01, BeamSection(0.0105, replace(steel, density_kg_per_m3=8000.0)), "timoshenko")
    assert np.array_equal(heavier[0], base[0]) and not np.array_equal(heavier[1], base[1])
