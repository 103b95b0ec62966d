"""Running ../shared/tools/usdskel_check.py on files the tests write."""
import subprocess
import sys

import pytest

from realdata import DATA

CHECKER = DATA.parent / "tools" / "usdskel_check.py"


def assert_valid_usdskel(path):
    """The file passes usdskel_check with no error and no warning."""
    if not CHECKER.is_file():
        pytest.skip(f"{CHECKER} not found (clone ../shared beside the project)")
    done = subprocess.run([sys.executable, str(CHECKER), str(path), "--strict"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "0 error(s), 0 warning(s)" in done.stdout, done.stdout
