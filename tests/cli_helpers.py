"""Shared test helpers: the installed ``afcsim`` command, its one-line errors, and the
summary keys the issues require."""

from __future__ import annotations

import shutil
import subprocess
import sys

AFCSIM = shutil.which("afcsim")

SUMMARY_KEYS = (
    "status",
    "metering",
    "cut_in_psig",
    "maneuver",
    "rise_time_s",
    "actuation_time_s",
    "duty_cycle",
    "total_cmu_s",
    "specific_cmu_per_J",
    "compressor_on_time_s",
    "centerline_drift_m",
    "overpressure_events",
    "max_plenum_psig",
    "min_altitude_ft",
)
"""The run-summary keys issue 4 asks for, stated here independently of the code."""


def afcsim(*args: str, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    """Run the installed console command (or the module, if the script is not on PATH)."""
    cmd = [AFCSIM, *args] if AFCSIM else [sys.executable, "-m", "jsbsim_bridge.cli", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)


def assert_one_line_error(result: subprocess.CompletedProcess[str], *words: str) -> None:
    """Exit status 2 and one ``afcsim...`` line on stderr naming ``words``, no traceback."""
    assert result.returncode == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    assert lines[0].startswith("afcsim")
    for w in words:
        assert w in lines[0], lines[0]
