"""headstart.load_policy: the robot-side reader against the job's values in results.h5."""

import math
import os
import shutil

import h5py
import numpy as np
import pytest

import headstart
from conftest import SMALL_RUN_INI


def text(v):
    return v.decode() if isinstance(v, bytes) else v


@pytest.fixture(scope="module")
def dribble(small_run):
    return headstart.load_policy(small_run / "dribble.policy")


def encoding(results_path, job):
    """The stored state encoding: [(name, edges, not_seen)] from its text form."""
    with h5py.File(results_path, "r") as f:
        lines = text(f["jobs"][job]["q"].attrs["state_encoding"]).strip().splitlines()
    dims = []
    for line in lines:
        words = line.split()
        assert words[0] == "bins"
        not_seen = words[-1] == "not_seen"
        dims.append((words[1], [float(w) for w in words[2:len(words) - not_seen]], not_seen))
    return dims


def state_of(dims, obs):
    """Mixed-radix state index of raw values, first dimension most significant."""
    state = 0
    for (_, edges, not_seen), x in zip(dims, obs):
        regular = len(edges) - 1
        b = regular if math.isnan(x) else int(np.searchsorted(edges[1:-1], x, side="right"))
        state = state * (regular + not_seen) + b
    return state


def test_tabular_policy_holds_the_jobs_table(dribble, results_path):
    with h5py.File(results_path, "r") as f:
        group = f["jobs"]["dribble-rl-s00"]["q"]
        q, visits = group["q"][()], group["visits"][()]
        actions = text(group.attrs["actions"]).split(",")
    assert dribble.kind == "tabular" and dribble.job == "dribble-rl-s00"
    assert dribble.robot == "robosapien" and dribble.task == "dribble"
    assert dribble.actions == actions
    assert dribble.states == q.shape[0]
    np.testing.assert_array_equal(dribble.values, q)
    np.testing.assert_array_equal(dribble.visits, visits)
    assert "tabular" in repr(dribble)
    # Format version 2 names the run that learned the values (the results file's /provenance).
    with h5py.File(results_path, "r") as f:
        commit = text(f["provenance"].attrs["git_commit"])
    assert dribble.version == 2 and f"git_commit = {commit}\n" in dribble.provenance


def test_q_values_and_greedy_follow_the_stored_encoding(dribble, results_path):
    dims = encoding(results_path, "dribble-rl-s00")
    assert dribble.dimensions == [name for name, _, _ in dims]
    rng = np.random.default_rng(3)
    rows = np.column_stack([rng.uniform(-3.3, 3.3, 64), rng.uniform(-0.1, 3, 64),
                            rng.uniform(-3.3, 3.3, 64)])
    rows[::5, 0:2] = np.nan  # ball not seen
    rows[::7, 2] = np.nan    # goal not seen
    batch = dribble.q_values(rows)
    assert batch.shape == (64, len(dribble.actions)) and batch.dtype == np.float64
    mask = np.ones(len(dribble.actions), dtype=bool)
    mask[0] = False
    for row, q in zip(rows, batch):
        s = state_of(dims, row)
        assert dribble.state(row) == s
        np.testing.assert_array_equal(dribble.q_values(row), dribble.values[s])
        np.testing.assert_array_equal(q, dribble.values[s])
        assert dribble.greedy(row) == int(np.argmax(q))  # argmax: first of ties, as Greedy
        assert dribble.greedy(row, mask) == 1 + int(np.argmax(q[1:]))
    np.testing.assert_array_equal(dribble.greedy(rows, np.tile(mask, (64, 1))),
                                  [1 + int(np.argmax(q[1:])) for q in batch])


def test_an_envs_raw_observation_reordered_as_the_readme_says_gives_its_state(dribble):
    """A dribble env's info["raw"] is (ball range, ball bearing, goal range, goal bearing); the
    policy's inputs are (ball bearing, ball distance, goal bearing): the README's reorder gives the
    env's own state, the raw order does not (here with 3 dimensions it would be refused)."""
    assert dribble.dimensions == ["ball_bearing", "ball_distance", "goal_bearing"]
    env = headstart.make("dribble", config=SMALL_RUN_INI)
    assert env.raw_names == ["ball_range_m", "ball_bearing_rad", "goal_range_m", "goal_bearing_rad"]
    obs, info = env.reset(seed=4)
    for _ in range(60):
        raw = info["raw"]
        assert dribble.state(list(raw[[1, 0, 3, 2][:len(dribble.dimensions)]])) == obs
        obs, _, terminated, truncated, info = env.step(int(np.flatnonzero(info["action_mask"])[-1]))
        if terminated or truncated:
            obs, info = env.reset()


def test_fourier_policy(small_run):
    head = headstart.load_policy(small_run / "head.policy")
    assert head.kind == "fourier" and head.order == 6 and head.features == 10 * 6 + 1
    assert head.actions == ["post1", "post2", "post3", "post4", "ball"]
    assert head.values.shape == (5, head.features)
    obs = np.linspace(0.1, 3.0, head.inputs)
    q = head.q_values(obs)
    assert q.shape == (5,) and np.isfinite(q).all()
    assert head.greedy(obs) == int(np.argmax(q))
    np.testing.assert_array_equal(head.q_values(np.vstack([obs, obs]))[1], q)


def test_bad_input_raises_value_errors(dribble, small_run, tmp_path):
    with pytest.raises(ValueError, match="observation has 2 values, the state has 3 dimensions"):
        dribble.q_values([0.1, 0.2])
    with pytest.raises(ValueError, match="mask must hold one flag per action"):
        dribble.greedy([0.1, 0.5, 0.0], [True, False])
    with pytest.raises(ValueError, match="no action is allowed"):
        dribble.greedy([0.1, 0.5, 0.0], np.zeros(len(dribble.actions), dtype=bool))
    with pytest.raises(FileNotFoundError, match="no such policy file"):
        headstart.load_policy(tmp_path / "missing.policy")
    damaged = bytearray((small_run / "dribble.policy").read_bytes())
    damaged[100] ^= 0xFF
    (tmp_path / "damaged.policy").write_bytes(bytes(damaged))
    with pytest.raises(headstart.PolicyError, match="checksum mismatch"):
        headstart.load_policy(tmp_path / "damaged.policy")
    assert issubclass(headstart.PolicyError, ValueError)


def test_paths_whose_names_are_not_utf8_open(small_run, tmp_path):
    # Python holds such a name's bytes as surrogates; the file system gets the bytes back.
    folder = tmp_path / os.fsdecode(b"run-\xff")
    folder.mkdir()
    shutil.copy(small_run / "dribble.policy", folder / "dribble.policy")
    shutil.copy(small_run / "results.h5", folder / "results.h5")
    (folder / "small.ini").write_text((SMALL_RUN_INI).read_text())
    assert headstart.load_policy(folder / "dribble.policy").job == "dribble-rl-s00"
    assert headstart.Policy.load(os.fsencode(folder / "dribble.policy")).job == "dribble-rl-s00"
    assert len(headstart.open(folder).jobs) == len(headstart.open(small_run).jobs)
    assert len(headstart.load_config(folder / "small.ini").jobs) > 0
    (folder / "bad.policy").write_bytes(b"junk")
    with pytest.raises(headstart.PolicyError, match=r"run-\\xff"):
        headstart.load_policy(folder / "bad.policy")
