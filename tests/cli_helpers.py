"""Running the installed ``afcsim`` command in tests, and checking its one-line errors."""

from __future__ import annotations

import shutil
import subprocess
import sys

AFCSIM = shutil.which("afcsim")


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
