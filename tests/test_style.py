"""The code is as pyproject.toml's [tool.ruff] says: `ruff check .` finds nothing."""
import subprocess
import sys

from hypember import config as hc


def test_ruff_finds_nothing():
    done = subprocess.run([sys.executable, "-m", "ruff", "check", "."], cwd=hc.project_root(),
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
