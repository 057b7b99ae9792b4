"""Bad input to every option of every command: exit 2, one line naming the parameter, no traceback.

The command line runs in-process (``comparisons.cli.main.main`` returns the exit
status), so the table is fast; nothing here may start a simulation -- every case
is refused by the validation layer before any work.  Placeholders in braces are
files made by the ``files`` fixture.
"""

from __future__ import annotations

import json
import os

import pytest

from comparisons.cli.main import main


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad-input")

    def toml(name: str, text: str) -> str:
        path = d / name
        path.write_text(text)
        return str(path)

    out = {
        "dir": str(d),
        "missing": str(d / "missing.toml"),
        "binary": str(d / "binary.toml"),
        "latin1": str(d / "latin1.toml"),
        "nested": toml("nested.toml", "x = " + "[" * 5000 + "]" * 5000 + "\n"),
        "badtoml": toml("bad.toml", "screw_radius_m = = 3\n"),
        "unknown": toml("unknown.toml", "colour = 3\n"),
        "wrongtype": toml("wrongtype.toml", "roller_count = 'eleven'\n"),
        "rr105": toml("rr105.toml", "roller_radius_mm = 10.5\n"),
        "nut16": toml("nut16.toml", "nut_radius_mm = 16\n"),
        "short": toml("short.toml", "screw_length_mm = 20\n"),
        "angle": toml("angle.toml", "contact_angle_deg = 89.3\n"),
        "threads": toml("threads.toml", "threads_per_roller = 100000\n"),
        "rollers": toml("rollers.toml", "roller_count = 1000\n"),
        "contacts": toml("contacts.toml", "roller_count = 1000\nthreads_per_roller = 6000\nroller_length_mm = 120\n"
                                          "nut_length_mm = 130\n"),
        "preload": toml("preload.toml", "axial_preload_n = 1e-300\n"),
        "soft": toml("soft.toml", "[screw_material]\nyoungs_modulus_pa = 1.0\n"),
        "thin_nut": toml("thin_nut.toml", "nut_outer_radius_mm = 18.5\n"),
        "file": toml("plain.txt", "not a directory\n"),
        "csv_cols": toml("cols.csv", "f,h\n1,2\n"),
        "csv_text": toml("text.csv", "frequency_hz,real_m_per_n,imag_m_per_n\n100,abc,0\n"),
        "csv_order": toml("order.csv", "frequency_hz,real_m_per_n,imag_m_per_n\n100,1,0\n100,1,0\n101,1,0\n"),
        "uff_bad": toml("bad.uff", "    -1\n  58\ngarbage\n"),
        "spec_key": toml("spec_key.toml", 'job = "modes"\ncolour = 1\n[sweep]\ncontact_angle_deg = [40, 45]\n'),
        "spec_job": toml("spec_job.toml", 'job = "dance"\n[sweep]\ncontact_angle_deg = [40, 45]\n'),
    }
    (d / "binary.toml").write_bytes(b"\x00\x01\x02\xff\xfe binary")
    (d / "latin1.toml").write_bytes("axial_preload_n = 5000 # Mutter\xe4\n".encode("latin-1"))
    run = d / "old-run"
    run.mkdir()
    (run / "run.json").write_text("{}")
    out["oldrun"] = str(run)
    return out


CASES = [
    # -- prsa itself
    ([], "command"),
    (["nope"], "command"),
    # -- --params (the common option), every kind of bad file, on several commands
    (["stiffness", "--params", "{missing}"], "--params"),
    (["stiffness", "--params", "{dir}"], "--params"),
    (["stiffness", "--params", ""], "--params"),
    (["stiffness", "--params", "{binary}"], "--params"),
    (["stiffness", "--params", "{latin1}"], "--params"),
    (["stiffness", "--params", "{nested}"], "--params"),
    (["stiffness", "--params", "{badtoml}"], "--params"),
    (["stiffness", "--params", "{unknown}"], "colour"),
    (["stiffness", "--params", "{wrongtype}"], "roller_count"),
    (["stiffness", "--params", "{rr105}"], "roller_radius_mm"),
    (["stiffness", "--params", "{nut16}"], "nut_radius_mm"),
    (["stiffness", "--params", "{short}"], "screw_length_mm"),
    (["stiffness", "--params", "{angle}"], "contact_angle_deg"),
    (["stiffness", "--params", "{contacts}"], "roller_count"),
    (["modes", "--params", "{threads}"], "threads_per_roller"),
    (["modes", "--params", "{rollers}", "--form", "roller"], "roller_count"),
    (["modes", "--params", "{preload}"], "axial_preload_n"),
    (["study", "contact-angle", "--params", "{soft}"], "screw_material.youngs_modulus_pa"),
    (["study", "roller-radius", "--params", "{thin_nut}"], "roller_radius"),
    (["crosscheck", "--params", "{short}"], "screw_length_mm"),
    (["frf", "--params", "{preload}"], "axial_preload_n"),
    (["frf", "--params", "{rollers}"], "roller_count"),
    (["report", "--params", "{dir}"], "--params"),
    (["report", "--params", "{rollers}"], "roller_count"),
    (["verify", "hertz-oscillator", "--params", "{rr105}"], "--params"),
    # -- stiffness
    (["stiffness", "--contact-angle", "95"], "--contact-angle"),
    (["stiffness", "--contact-angle", "89.3"], "--contact-angle"),
    (["stiffness", "--contact-angle", "-inf"], "--contact-angle"),
    (["stiffness", "--contact-angle", "nan"], "--contact-angle"),
    (["stiffness", "--contact-angle", "abc"], "--contact-angle"),
    (["stiffness", "--roller-radius", "10.5"], "--roller-radius"),
    (["stiffness", "--roller-radius", "-2"], "--roller-radius"),
    (["stiffness", "--roller-radius", "0.01"], "--roller-radius"),
    (["stiffness", "--thread-load", "-5"], "--thread-load"),
    (["stiffness", "--thread-load", "0"], "--thread-load"),
    (["stiffness", "--axial-load", "inf"], "--axial-load"),
    (["stiffness", "--thread-load", "5", "--axial-load", "5"], "--axial-load"),
    (["stiffness", "--method", "bogus"], "--method"),
    (["stiffness", "--json=yes"], "--json"),
    # -- modes
    (["modes", "--preset", "nope"], "--preset"),
    (["modes", "--form", "bogus"], "--form"),
    (["modes", "--thread-stiffness", "1e15"], "--thread-stiffness"),
    (["modes", "--thread-stiffness", "1e300"], "--thread-stiffness"),
    (["modes", "--thread-stiffness", "-1"], "--thread-stiffness"),
    (["modes", "--n", "0"], "--n"),
    (["modes", "--n", "401"], "--n"),
    (["modes", "--n", "2.5"], "--n"),
    (["modes", "--bare=1"], "--bare"),
    (["modes", "--plot", "m.txt"], "--plot"),
    (["modes", "--plot", ""], "--plot"),
    (["modes", "--plot", "{dir}"], "--plot"),
    (["modes", "--plot", "{file}/m.png"], "--plot"),
    (["modes", "--json", "--plot", "noextension"], "--plot"),
    # -- study
    (["study", "pitch"], "parameter"),
    (["study"], "parameter"),
    (["study", "contact-angle", "--preset", "nope"], "--preset"),
    (["study", "contact-angle", "--plot", "study.txt"], "--plot"),
    # -- crosscheck
    (["crosscheck", "--preset", "nope"], "--preset"),
    (["crosscheck", "--contacts", "lumped:0"], "--contacts"),
    (["crosscheck", "--contacts", "lumped:100000"], "--contacts"),
    (["crosscheck", "--contacts", "bogus"], "--contacts"),
    (["crosscheck", "--n", "0"], "--n"),
    (["crosscheck", "--n", "101"], "--n"),
    # -- verify
    (["verify", "spring"], "case"),
    (["verify"], "case"),
    # -- frf
    (["frf", "--preset", "nope"], "--preset"),
    (["frf", "--amplitudes", "1,,2"], "--amplitudes"),
    (["frf", "--amplitudes", ""], "--amplitudes"),
    (["frf", "--amplitudes", "-inf"], "--amplitudes"),
    (["frf", "--amplitudes", "1,-2"], "--amplitudes"),
    (["frf", "--amplitudes", "abc"], "--amplitudes"),
    (["frf", "--amplitudes", "1,1"], "--amplitudes"),
    (["frf", "--amplitudes", "1e-300", "--modes", "1"], "--amplitudes"),
    (["frf", "--amplitudes", "1e300", "--modes", "1"], "--amplitudes"),
    (["frf", "--band", "800:100"], "--band"),
    (["frf", "--band", "-1:100"], "--band"),
    (["frf", "--band=-1:100"], "--band"),
    (["frf", "--band", "1:1e300"], "--band"),
    (["frf", "--band", "0.001:1", "--modes", "1"], "--band"),
    (["frf", "--band", "181:183", "--modes", "1"], "--band"),
    (["frf", "--band", "170:200"], "--band"),
    (["frf", "--band", "abc"], "--band"),
    (["frf", "--band", "100:1000", "--modes", "1"], "--allow-long"),
    (["frf", "--method", "bogus"], "--method"),
    (["frf", "--direction", "sideways"], "--direction"),
    (["frf", "--modes", "3"], "--modes"),
    (["frf", "--contacts", "lumped:0"], "--contacts"),
    (["frf", "--contacts", "lumped:100"], "--contacts"),
    (["frf", "--workers", "0"], "--workers"),
    (["frf", "--workers", "65"], "--workers"),
    (["frf", "--out", ""], "--out"),
    (["frf", "--out", "{file}"], "--out"),
    (["frf", "--out", "{file}/sub"], "--out"),
    (["frf", "--out", "{oldrun}"], "--out"),
    (["frf", "--resume"], "--resume"),
    (["frf", "--allow-long=1"], "--allow-long"),
    (["frf", "--screw", "shell"], "--screw"),
    (["frf", "--screw", "reduced:0"], "--screw"),
    # -- physics options (modes, study, crosscheck)
    (["modes", "--preload", "0"], "--preload"),
    (["modes", "--preload", "1e9"], "--preload"),
    (["modes", "--phasing", "spiral"], "--phasing"),
    (["modes", "--compliance", "nowhere"], "--compliance"),
    (["modes", "--nut", "floating"], "--nut"),
    (["study", "preload", "--load-share", "elastic", "--arrangement", "opposed-flanks"], "--load-share"),
    (["crosscheck", "--screw", "reduced:100000"], "--screw"),
    # -- hbm
    (["hbm", "--preset", "nope"], "--preset"),
    (["hbm", "--harmonics", "0"], "--harmonics"),
    (["hbm", "--harmonics", "65"], "--harmonics"),
    (["hbm", "--reduction", "0"], "--reduction"),
    (["hbm", "--reduction", "201"], "--reduction"),
    (["hbm", "--band", "10:20"], "--band"),
    (["hbm", "--band", "181:183", "--modes", "1"], "--band"),
    (["hbm", "--amplitudes", "1e-300", "--modes", "1"], "--amplitudes"),
    (["hbm", "--amplitudes", "1,-2"], "--amplitudes"),
    (["hbm", "--contacts", "lumped:100"], "--contacts"),
    (["hbm", "--out", "{file}"], "--out"),
    (["hbm", "--params", "{rollers}"], "roller_count"),
    # -- compare
    (["compare"], "--measured"),
    (["compare", "--measured", "{missing}"], "--measured"),
    (["compare", "--measured", "{dir}"], "--measured"),
    (["compare", "--measured", "{file}"], "--measured"),
    (["compare", "--measured", "{binary}"], "--measured"),
    (["compare", "--measured", "{csv_cols}"], "--measured"),
    (["compare", "--measured", "{csv_text}"], "--measured"),
    (["compare", "--measured", "{csv_order}"], "--measured"),
    (["compare", "--measured", "{uff_bad}"], "--measured"),
    (["compare", "--measured", "{csv_cols}", "--out", "{file}"], "--out"),
    # -- sweep
    (["sweep"], "SPEC.toml"),
    (["sweep", "{missing}"], "spec"),
    (["sweep", "{dir}"], "spec"),
    (["sweep", "{binary}"], "spec"),
    (["sweep", "{spec_key}"], "colour"),
    (["sweep", "{spec_job}"], "job"),
    (["sweep", "{spec_key}", "--out", "{file}"], "--out"),
    (["sweep", "{spec_key}", "--workers", "0"], "--workers"),
    # -- report
    (["report", "--out", ""], "--out"),
    (["report", "--out", "{file}"], "--out"),
    (["report", "--workers", "0"], "--workers"),
    (["report", "--quick=1"], "--quick"),
]


@pytest.mark.parametrize("argv, name", CASES, ids=[" ".join(a) or "(none)" for a, _ in CASES])
def test_bad_input_is_one_line_naming_the_parameter(capsys, files, argv, name):
    argv = [a.format(**files) for a in argv]
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2, (code, err)
    if "--json" in argv:  # the same one line as the one JSON object on stdout
        assert json.loads(out) == {"error": err.strip(), "exit_status": 2}
    else:
        assert out == ""
    assert len(err.strip().splitlines()) == 1, err
    assert name in err, err
    assert "Traceback" not in err


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads every file")
def test_unreadable_params_file(capsys, tmp_path):
    path = tmp_path / "secret.toml"
    path.write_text("axial_preload_n = 5000\n")
    path.chmod(0)
    code = main(["stiffness", "--params", str(path)])
    _, err = capsys.readouterr()
    assert code == 2 and "--params" in err and "permission denied" in err and len(err.strip().splitlines()) == 1


def test_messages_state_the_real_ranges(capsys, files):
    """The derived ranges, not the per-field ones (the issue's examples)."""
    expectations = [
        (["stiffness", "--roller-radius", "10.5"], "allowed [0.063662, 8.25) mm"),
        (["stiffness", "--params", files["rr105"]], "roller_radius_mm = 10.5 mm is out of range; allowed (0, 3.535] mm"),
        (["stiffness", "--params", files["short"]], "screw_length_mm = 20 mm is out of range; allowed [30, 10000] mm"),
        (["stiffness", "--contact-angle", "89.3"], "--contact-angle 89.3 is out of range; allowed (0, 89.07] deg"),
        (["frf", "--band", "-1:100"], "--band -1:100 is out of range; allowed 0 < LOW < HIGH Hz"),
        (["frf", "--amplitudes", "-inf"], "--amplitudes -inf is out of range"),
        (["frf", "--band", "0.001:1", "--modes", "1"], "holds no mode"),
    ]
    for argv, fragment in expectations:
        assert main(argv) == 2
        _, err = capsys.readouterr()
        assert fragment in err, err


def test_report_beyond_the_cost_limit_needs_allow_long(capsys, monkeypatch, tmp_path):
    """The report checks its FRF run's cost first (limit lowered to 1 s to test it fast)."""
    monkeypatch.setattr("comparisons.frf.cost.RUN_TIME_LIMIT_S", 1.0)
    code = main(["report", "--quick", "--out", str(tmp_path / "never-written")])
    _, err = capsys.readouterr()
    assert code == 2 and "--allow-long" in err and "estimated at about" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "never-written").exists()


def test_help_lists_the_exit_statuses(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    out, _ = capsys.readouterr()
    assert info.value.code == 0
    for line in ("2  bad input", "3  the run failed", "130  interrupted", "1  internal error"):
        assert line in out
