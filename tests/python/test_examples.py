"""examples/q_learning.py and imitative.py run against the small run and print one line per block
of the farm's /summary/dribble_curve (the numpy learners' curve beside the farm's); every example's
command line (--help, bad arguments) and dqn_torch.py's few steps where torch is installed."""

import importlib.util
import os
import re
import subprocess
import sys

import pytest

import headstart
from conftest import SOURCE_DIR


@pytest.mark.parametrize("example, group", [("q_learning", "scratch"), ("imitative", "imitative")])
def test_example_prints_the_curve_beside_the_farms(example, group, small_run):
    out = subprocess.run([sys.executable, str(SOURCE_DIR / "examples" / f"{example}.py"), str(small_run)],
                         cwd=SOURCE_DIR / "examples", env=dict(os.environ), capture_output=True,
                         text=True, timeout=300, check=True).stdout
    farm = headstart.open(small_run).summary("dribble_curve").query("group == @group")
    rows = re.findall(r"^\s*(\d+)  numpy (\d\.\d\d)  farm (\d\.\d\d) \[", out, re.M)
    assert [int(r[0]) for r in rows] == list(farm["episode_end"]), out
    assert [float(r[2]) for r in rows] == [round(v, 2) for v in farm["goal_rate_mean"]], out
    assert all(0.0 <= float(r[1]) <= 1.0 for r in rows), out
    assert re.search(rf"of {len(farm)} blocks inside the farm's 95% interval \({group}, 2 seeds\)", out), out


def test_example_names_a_missing_group(small_run):
    done = subprocess.run([sys.executable, str(SOURCE_DIR / "examples" / "q_learning.py"), str(small_run), "nope"],
                          cwd=SOURCE_DIR / "examples", env=dict(os.environ), capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 2 and "no scratch group 'nope' (groups: scratch)" in done.stderr


def run_example(name, *args, cwd):
    return subprocess.run([sys.executable, str(SOURCE_DIR / "examples" / f"{name}.py"), *map(str, args)],
                          cwd=cwd, env=dict(os.environ), capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("example, usage", [("q_learning", "RUN_DIR [GROUP]"), ("imitative", "RUN_DIR [GROUP]"),
                                            ("dqn_torch", "[STEPS]")])
def test_example_help_prints_usage(example, usage, tmp_path):
    # dqn_torch's --help needs no torch; from another folder, as any script's --help should work.
    done = run_example(example, "--help", cwd=tmp_path)
    assert done.returncode == 0 and done.stderr == "", done.stderr
    assert done.stdout.startswith(f"usage: {example}.py [-h] {usage}"), done.stdout


@pytest.mark.parametrize("example, args, message", [
    ("q_learning", [], "the following arguments are required: RUN_DIR"),
    ("imitative", [], "the following arguments are required: RUN_DIR"),
    ("q_learning", ["{tmp}/no_run"], "{tmp}/no_run: no such results file"),
    ("imitative", ["{run}", "nope"], "{run}: no imitative group 'nope' (groups: imitative)"),
    ("q_learning", ["{run}", "scratch", "extra"], "unrecognized arguments: extra"),
    ("dqn_torch", ["many"], "argument STEPS: 'many': allowed a whole number of 1 or more"),
    ("dqn_torch", ["0"], "argument STEPS: '0': allowed a whole number of 1 or more"),
])
def test_example_bad_arguments_exit_2_with_a_one_line_error(example, args, message, small_run, tmp_path):
    args = [a.format(tmp=tmp_path, run=small_run) for a in args]
    message = message.format(tmp=tmp_path, run=small_run)
    done = run_example(example, *args, cwd=tmp_path)
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    usage, error = done.stderr.strip().split("\n")  # argparse's usage line, then the error
    assert usage.startswith(f"usage: {example}.py") and error == f"{example}.py: error: {message}", done.stderr


def test_dqn_torch_runs_from_any_folder(tmp_path):
    done = run_example("dqn_torch", "3", cwd=tmp_path)
    if importlib.util.find_spec("torch") is None:
        # Debian's python3-torch is optional: the script says so in one line.
        assert done.returncode == 1 and done.stderr.strip() == \
            "dqn_torch.py: needs PyTorch (Debian: apt install python3-torch)", done.stderr
    else:
        assert done.returncode == 0 and done.stdout.startswith("step 0: "), done.stderr
