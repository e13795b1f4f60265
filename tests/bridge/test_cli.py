"""The installed ``afcsim`` command: outputs, and one-line errors for bad input."""

from __future__ import annotations

import json
import shutil

import pytest
from cli_helpers import afcsim as run
from cli_helpers import assert_one_line_error

import aircraft


def test_trim_json_has_the_documented_keys():
    result = run("trim", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    for key in (
        "aircraft",
        "jsbsim_root",
        "altitude_ft",
        "throttle",
        "airspeed_kts",
        "alpha_deg",
        "pitch_deg",
        "elevator_cmd_norm",
        "weight_lbf",
        "wingspan_ft",
        "wing_area_ft2",
        "qbar_psf",
        "Cm_alpha",
        "Cn_beta",
        "Cl_beta",
    ):
        assert key in out, key
    assert out["aircraft"] == "afcuas"
    assert out["wingspan_ft"] == 47.5
    assert out["weight_lbf"] == pytest.approx(1700.0)
    assert out["Cm_alpha"] < 0 < out["Cn_beta"] and out["Cl_beta"] < 0
    assert (aircraft.ROOT.resolve() / "aircraft" / "afcuas" / "afcuas.xml").exists()
    assert out["jsbsim_root"] == str(aircraft.ROOT.resolve())
    assert result.stderr == ""  # JSBSim's console output is silenced


def test_fly_level_writes_history_and_summary(tmp_path):
    result = run("fly", "level", "--duration", "20", "--out", str(tmp_path / "run"))
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "completed"
    header = (tmp_path / "run" / "history.csv").read_text().splitlines()[0].split(",")
    for col in (
        "time_s",
        "north_m",
        "east_m",
        "altitude_ft",
        "roll_deg",
        "pitch_deg",
        "heading_deg",
        "airspeed_kts",
    ):
        assert col in header


def test_unknown_aircraft_lists_the_available_ones():
    assert_one_line_error(run("trim", "--aircraft", "cessna"), "cessna", "afcuas")


def test_malformed_xml_reports_jsbsim_reason(tmp_path):
    root = tmp_path / "root"
    shutil.copytree(aircraft.ROOT, root, ignore=shutil.ignore_patterns("*.py", "__pycache__"))
    xml = root / "aircraft" / "afcuas" / "afcuas.xml"
    xml.write_text(xml.read_text()[:4000])
    assert_one_line_error(run("trim", "--root", str(root)), "afcuas", "XML")


def test_missing_root_directory(tmp_path):
    assert_one_line_error(run("trim", "--root", str(tmp_path / "nowhere")), "does not exist")


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (("trim", "--throttle", "abc"), ("throttle", "not a number")),
        (("trim", "--throttle", "1.5"), ("throttle", "outside")),
        (("trim", "--throttle", "nan"), ("throttle", "finite")),
        (("trim", "--altitude-ft", "-100"), ("altitude",)),
        (("fly", "level", "--out", "x", "--duration", "-5"), ("duration",)),
        (("fly", "somersault", "--out", "x"), ("somersault",)),
    ],
)
def test_bad_options_give_one_line_errors(args, words):
    assert_one_line_error(run(*args), *words)


def test_a_trim_that_fails_names_the_reason():
    # 15 % throttle cannot hold level flight at any speed.
    assert_one_line_error(run("trim", "--throttle", "0.15"), "no level-flight trim", "JSBSim")


def test_unwritable_output_directory(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("keep me")
    assert_one_line_error(run("fly", "level", "--out", str(blocker / "sub")), "cannot write")
    assert blocker.read_text() == "keep me"
