"""The command line says and does what the certified law is: a design runs on its own car
unless told otherwise (and then says so), every table of a vehicle file is used or refused,
the defaults are the library's, and every bad option is refused before any work, with a
message, never a traceback."""

import dataclasses
import functools
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from suspension import cli, roads, sim, synthesis
from suspension.cli import design as design_command

CAR = """
model = "quarter"
stroke_limit = 0.1

[parameters]
m_s = 600.0
m_u = 60.0
k_s = 35e3
k_t = 300e3
c_s = 2.5e3
"""

RANGES = """
[mass_ranges]
m_s = [540.0, 660.0]
"""


def run(capsys, *argv) -> tuple[int, str, str]:
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def car(tmp_path):
    path = tmp_path / "car.toml"
    path.write_text(CAR)
    return path


@pytest.fixture
def other_car(tmp_path):
    path = tmp_path / "car2.toml"
    path.write_text(CAR.replace("m_s = 600.0", "m_s = 750.0"))
    return path


@pytest.fixture
def design_file(car, tmp_path, capsys):
    path = tmp_path / "d.json"
    code, _, err = run(
        capsys, "design", "state-feedback", "--vehicle", car, "--u-max", 1500, "--out", path
    )
    assert code == 0, err
    return path


# 7. a design runs on its own car


def test_a_design_on_another_vehicle_is_refused(design_file, other_car, capsys):
    code, out, err = run(capsys, "simulate", "--vehicle", other_car, "--design", design_file)
    assert code == 2 and out == ""
    assert "--vehicle: the design in" in err and "m_s = 600.0" in err and "m_s = 750.0" in err
    assert "--on-vehicle" in err


def test_a_design_on_another_model_is_refused(design_file, capsys):
    code, out, err = run(capsys, "simulate", "--model", "quarter", "--design", design_file)
    assert code == 2 and "--model: the design in" in err


def test_a_design_on_its_own_vehicle_runs_on_its_certificate(design_file, car, capsys):
    code, out, err = run(capsys, "simulate", "--vehicle", car, "--design", design_file)
    assert code == 0, err
    assert "off-certificate" not in (out + err).lower()


def test_on_vehicle_runs_off_certificate_and_says_so(design_file, other_car, capsys):
    argv = ["simulate", "--vehicle", other_car, "--design", design_file, "--on-vehicle"]
    code, out, err = run(capsys, *argv)
    assert code == 0, err
    assert "OFF-CERTIFICATE" in err and "OFF-CERTIFICATE" in out
    code, out, err = run(capsys, *argv, "--format", "json")
    assert code == 0 and json.loads(out)["settings"]["off_certificate"] is True


@pytest.mark.parametrize(
    "option, says",
    [(("--u-max", 900), "--u-max 900 N replaces"), (("--stroke-limit", 0.05), "--stroke-limit")],
)
def test_an_option_that_changes_the_certified_loop_marks_it_off_certificate(
    design_file, option, says, capsys
):
    """--u-max or --stroke-limit beside a --design changes the law's limit or its
    normalisation: the run is no longer the certified one, and says so."""
    code, out, err = run(capsys, "simulate", "--design", design_file, *option)
    assert code == 0, err
    assert "OFF-CERTIFICATE" in err and says in err
    code, out, err = run(capsys, "simulate", "--design", design_file, *option, "--format", "json")
    assert code == 0 and json.loads(out)["settings"]["off_certificate"] is True
    code, out, err = run(capsys, "simulate", "--design", design_file, "--u-max", 1500)
    assert code == 0 and "OFF-CERTIFICATE" not in err  # the design's own limit


def test_on_vehicle_needs_a_design_and_a_vehicle(capsys):
    code, out, err = run(capsys, "simulate", "--on-vehicle")
    assert code == 2 and "--on-vehicle: runs a --design on the car of --vehicle or --model" in err


# 8. every table of a vehicle file used, or refused by name


def test_mass_ranges_a_theorem_cannot_use_are_refused(tmp_path, capsys):
    path = tmp_path / "car.toml"
    path.write_text(CAR + RANGES)
    out = tmp_path / "d.json"
    code, _, err = run(
        capsys, "design", "state-feedback", "--vehicle", path, "--u-max", 1500, "--out", out
    )
    assert code == 2 and "[mass_ranges]" in err and "state-feedback" in err
    assert not out.exists()


def test_mass_ranges_are_used_by_the_theorems_that_take_them(tmp_path, capsys):
    path = tmp_path / "car.toml"
    path.write_text(CAR + RANGES)
    out = tmp_path / "d.json"
    argv = ["design", "delay-partitioned", "--vehicle", path, "--out", out]
    code, _, err = run(capsys, *argv, "--delay-min", 1e-3, "--delay-max", 5e-3)
    assert code == 0, err
    assert synthesis.load_design(out).settings["mass_ranges"] == {"m_s": (540.0, 660.0)}


@pytest.mark.parametrize("command", [["simulate", "--duration", "1"], ["model"]])
def test_mass_ranges_a_command_cannot_use_are_refused(tmp_path, capsys, command):
    path = tmp_path / "car.toml"
    path.write_text(CAR + RANGES)
    code, out, err = run(capsys, *command, "--vehicle", path)
    assert code == 2 and "[mass_ranges]" in err and command[0] in err


def test_a_design_checks_the_vehicle_files_settings_too(design_file, tmp_path, capsys):
    path = tmp_path / "car.toml"
    path.write_text(CAR.replace("stroke_limit = 0.1", "stroke_limit = 0.05"))
    code, out, err = run(capsys, "simulate", "--vehicle", path, "--design", design_file)
    assert code == 2 and "stroke_limit" in err and "0.05" in err and "0.1" in err


# 9. the library's defaults


def test_the_defaults_are_the_librarys(capsys):
    code, out, err = run(capsys, "simulate", "--format", "json")
    assert code == 0, err
    settings = json.loads(out)["settings"]
    assert settings["duration"] == sim.DURATION and settings["dt"] == sim.DT
    assert settings["road"] == {"kind": "Bump", **dataclasses.asdict(roads.Bump())}


def test_the_help_says_the_librarys_defaults(capsys):
    assert cli.main(["simulate", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    bump = roads.Bump()
    assert f"s (default {sim.DURATION:g})" in text
    assert f"bump height, m (default {bump.height:g})" in text
    assert f"vehicle speed, km/h (default {bump.speed_kmh:g} on a bump" in text


# 10. bad options refused before any work


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--runs", "0", "argument --runs: expected a positive integer, got 0"),
        ("--runs", "-2", "argument --runs: expected a positive integer, got -2"),
        ("--threads", "0", "argument --threads: expected a positive integer, got 0"),
        ("--dt", "0", "argument --dt: expected a positive number, got 0"),
        ("--dt", "nan", "argument --dt: expected a positive finite number, got nan"),
        ("--duration", "inf", "argument --duration: expected a positive finite number"),
        ("--height", "nan", "argument --height: expected a finite number, got nan"),
        ("--speed-kmh", "0", "argument --speed-kmh: expected a positive number, got 0"),
        ("--u-max", "-1", "argument --u-max: expected a positive number, got -1"),
    ],
)
def test_a_bad_number_is_an_argparse_error(capsys, option, value, message):
    code = cli.main(["simulate", f"{option}={value}"])
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err


@pytest.fixture
def unsolvable(monkeypatch):
    """state-feedback with a solver that fails the test when called."""
    original = design_command.THEOREMS["state-feedback"]

    @functools.wraps(original)
    def never(*args, **kwargs):
        pytest.fail("the design was solved before its output was checked")

    monkeypatch.setitem(design_command.THEOREMS, "state-feedback", never)


@pytest.mark.parametrize(
    ("out", "message"),
    [
        ("", "argument --out: expected a file name, got ''"),
        ("/", "argument --out: expected a file name, got '/'"),
        ("{tmp}", "is a folder"),
        ("{tmp}/none/d.json", "does not exist"),
        ("{tmp}/d.json/", "expected a file name"),
    ],
)
def test_a_bad_output_is_refused_before_solving(unsolvable, tmp_path, capsys, out, message):
    code = cli.main(
        ["design", "state-feedback", "--u-max", "1500", "--out", out.format(tmp=tmp_path)]
    )
    err = capsys.readouterr().err
    assert code == 2 and message in err, err


def test_a_symlink_output_is_refused_before_solving(unsolvable, tmp_path, capsys):
    victim = tmp_path / "victim.json"
    victim.write_text("precious")
    (tmp_path / "d.json").symlink_to(victim)
    code = cli.main(
        ["design", "state-feedback", "--u-max", "1500", "--out", str(tmp_path / "d.json")]
    )
    assert code == 2 and "is a symbolic link" in capsys.readouterr().err
    assert victim.read_text() == "precious"


def strict_json(text: str):
    def refuse(constant):
        raise ValueError(f"not JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


def test_json_output_is_strict_json(capsys):
    code, out, err = run(capsys, "simulate", "--duration", 1, "--format", "json")
    assert code == 0, err
    report = strict_json(out)
    # one run has no spread: its standard deviation is null, not NaN
    std = report["statistics"]["passive"]["summary"]["rms"]["body_acceleration"]["std"]
    assert std is None


def test_a_reader_that_leaves_early_gets_no_traceback():
    command = [sys.executable, "-m", "suspension.cli", "simulate", "--duration", "1"]
    env = {**os.environ, "PYTHONPATH": str(Path(cli.__file__).parents[2])}
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    process.stdout.close()  # as `| head -0` does, before the table is printed
    err = process.stderr.read().decode()
    assert process.wait(timeout=120) == 1 and "Traceback" not in err, err
