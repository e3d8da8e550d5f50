"""Ctrl-C and SIGTERM stop every command at once with one line and exit 130 / 143, keeping what was
written; a reader that stops early (``| head``) and a model script that prints or calls sys.exit
change neither the exit code's meaning nor the JSON.

The signals are sent from inside the wheel–rail Jacobian (WheelRailSet's, its N-th call), where Exudyn
turns the KeyboardInterrupt into its own error: the case that used to be recorded as a failed case
of a study (which then went on and exited 0)."""
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SWEEP = ["sweep", "single_wheelset", "--radius", "inf", "--cant", "0", "--set", "kpsi=1e6",
         "--param", "ky=0.5e6,1e6,2e6,4e6", "--v-min", "100", "--v-max", "300", "--step", "50", "--no-progress"]

# runs railhunt with the wheel–rail Jacobian sending SIGNAL to the process at its CALL-th call
KILLER = """
import os, signal, sys
from wheelrail.wheelset_set import WheelRailSet
jacobian, calls = WheelRailSet.exudyn_jacobian, [0]
def exudyn_jacobian(self, *a):
    calls[0] += 1
    if calls[0] == {call}:
        os.kill(os.getpid(), signal.{signal})
    return jacobian(self, *a)
WheelRailSet.exudyn_jacobian = exudyn_jacobian
from stability.app.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _railhunt(argv, code=None, **kwargs):
    script = ["-c", code] if code else ["-m", "stability.app.cli"]
    return subprocess.run([sys.executable, *script, *argv], capture_output=True, text=True, cwd=ROOT, timeout=120,
                          **kwargs)


@pytest.mark.parametrize("sig, code", [("SIGINT", 130), ("SIGTERM", 143)])
def test_a_signal_inside_exudyn_stops_a_serial_study(tmp_path, sig, code):
    out = tmp_path / "out"
    run = _railhunt([*SWEEP, "--out", str(out)], KILLER.format(call=80, signal=sig))
    assert run.returncode == code, run.stderr
    assert run.stderr.count("\n") == 1 and f"interrupted by {sig}" in run.stderr, run.stderr
    rows = (out / "sweep.csv").read_text().splitlines()[1:]
    assert 1 <= len(rows) < 4 and not any("Error" in r for r in rows)   # the finished cases kept, none failed


def test_a_signal_inside_exudyn_stops_a_single_command():
    run = _railhunt(["critical-speed", "paper_vehicle", "--radius", "6000", "--cant", "0.06"],
                    KILLER.format(call=20, signal="SIGTERM"))
    assert run.returncode == 143, run.stderr
    assert run.stderr.count("\n") == 1 and "interrupted by SIGTERM" in run.stderr, run.stderr
    assert run.stdout == ""


def test_ctrl_c_stops_a_parallel_study_with_one_line(tmp_path):
    out = tmp_path / "out"
    p = subprocess.Popen([sys.executable, "-m", "stability.app.cli", *SWEEP, "--param", "mass=1000,1500", "--jobs", "2",
                          "--out", str(out)], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    csv = out / "sweep.csv"
    deadline = time.monotonic() + 60
    while p.poll() is None and time.monotonic() < deadline and not (csv.exists() and csv.read_text().count("\n") >= 2):
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    start = time.monotonic()
    stdout, stderr = p.communicate(timeout=60)
    assert time.monotonic() - start < 5
    assert p.returncode == 130, stderr
    assert stderr.count("\n") == 1 and "Traceback" not in stderr, stderr
    assert 2 <= csv.read_text().count("\n") < 9


def test_a_closed_stdout_is_no_traceback():
    p = subprocess.Popen([sys.executable, "-m", "stability.app.cli", "critical-speed", "single_wheelset", "--json"],
                         cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()                     # the reader is gone before anything is written (`| head` after its line)
    stderr = p.stderr.read().decode()
    assert p.wait(timeout=60) == 141 and stderr == "", stderr


@pytest.fixture
def scripts(tmp_path):
    base = "from models.single_wheelset import PARAMETERS, build as _build\n"
    (tmp_path / "exits.py").write_text(base + "import sys\n\ndef build(p):\n    sys.exit(0)\n")
    (tmp_path / "prints.py").write_text(base + "print('loading my model')\n\ndef build(p):\n"
                                               "    print('building')\n    return _build(p)\n")
    return tmp_path


def test_a_model_script_calling_sys_exit_is_an_error_naming_it(scripts):
    run = _railhunt(["critical-speed", str(scripts / "exits.py")])
    assert run.returncode == 2 and run.stdout == ""
    assert "exits.py, line 5 (in build): calls sys.exit(0)" in run.stderr, run.stderr


def test_a_model_script_that_prints_leaves_the_json_whole(scripts):
    import json

    run = _railhunt(["critical-speed", str(scripts / "prints.py"), "--v-max", "300", "--json"])
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout)["status"] in ("critical", "stable")
    assert "loading my model" in run.stderr and "building" in run.stderr
