"""Shared fixtures: the built package on sys.path and one small run of both methods.

ctest runs the run once (test python_fixture_run, a FIXTURES_SETUP) and hands its folder over in
HEADSTART_TEST_RUN; run by hand (`pytest tests/python` with PYTHONPATH=build/release/python), the
fixture makes the run itself in a temporary folder.
"""

import os
import pathlib
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(__file__).resolve().parents[2]
BINARY_DIR = pathlib.Path(os.environ.get("HEADSTART_BINARY_DIR", SOURCE_DIR / "build" / "release"))
EXECUTABLE = BINARY_DIR / "src" / "app" / "headstart"
SMALL_RUN_INI = SOURCE_DIR / "tests" / "python" / "small_run.ini"


def make_small_run(out):
    """Runs tests/python/small_run.ini into `out` and exports two policies; returns `out`."""
    out = pathlib.Path(out)
    subprocess.run([str(EXECUTABLE), "run", str(SMALL_RUN_INI), "--quiet", "--out", str(out)],
                   check=True, capture_output=True, timeout=600)
    for job, name in (("dribble-rl-s00", "dribble.policy"), ("head-rl-s00", "head.policy")):
        subprocess.run([str(EXECUTABLE), "export", str(out / "results.h5"), "--job", job,
                        "--out", str(out / name)], check=True, capture_output=True, timeout=60)
    return out


@pytest.fixture(scope="session")
def small_run(tmp_path_factory):
    given = os.environ.get("HEADSTART_TEST_RUN")
    if given and (pathlib.Path(given) / "head.policy").exists():
        return pathlib.Path(given)
    return make_small_run(tmp_path_factory.mktemp("small_run"))


@pytest.fixture(scope="session")
def results_path(small_run):
    return small_run / "results.h5"
