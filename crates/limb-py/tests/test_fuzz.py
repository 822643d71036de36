"""Runs the property-based fuzzing of the public API (fuzz_public_api.py)
in its own interpreter: an abort there is a failed test here, not a dead
test run."""

import pathlib
import subprocess
import sys


def test_no_input_aborts_or_panics():
    script = pathlib.Path(__file__).with_name("fuzz_public_api.py")
    r = subprocess.run([sys.executable, str(script), "150"], capture_output=True, text=True, timeout=900)
    # Every target printed "held:", and the count is the script's own.
    held = r.stdout.count("held: ")
    assert r.returncode == 0 and held >= 9 and f"ok {held}" in r.stdout, (
        r.returncode,
        r.stdout[-3000:],
        r.stderr[-3000:],
    )
