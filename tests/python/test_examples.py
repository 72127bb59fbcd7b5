"""examples/q_learning.py and imitative.py run against the small run and print one line per block
of the farm's /summary/dribble_curve (the numpy learners' curve beside the farm's)."""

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
    assert done.returncode != 0 and "no scratch group 'nope' (groups: scratch)" in done.stderr
