"""Timed runs of the Python envs (README, Performance). Not a test: prints numbers.

    PYTHONPATH=build/release/python python3 tests/bench/python_env_bench.py [DECISIONS]

1. Step overhead: the same random dribble decisions (and the resets between episodes) stepped from
   Python through Env.step and in one C++ loop over the same TaskEnv; alternating rounds, medians.
2. VectorEnv decisions and episodes per second with 1 and 2 threads (16 worlds, random actions),
   beside the farm's own scratch learners run on 1 thread (their /jobs/ID/timing and rows).
"""
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import headstart
from headstart import _headstart

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONFIG = str(ROOT / "configs" / "dribble_imitation.ini")
JOB = "dribble-scratch-expertfsm-s00"


def overhead(decisions, rounds=5):
    env = headstart.make("dribble", config=CONFIG, job=JOB)
    actions = np.random.default_rng(3).integers(len(env.actions), size=decisions)
    py, cpp = [], []
    for _ in range(rounds):
        env.reset(seed=11, options={"episode": 0})
        t = time.perf_counter()
        _headstart.step_loop(env._core, actions)
        cpp.append(time.perf_counter() - t)
        env.reset(seed=11, options={"episode": 0})
        t = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(int(a))
            if terminated or truncated:
                env.reset()
        py.append(time.perf_counter() - t)
    c, p = statistics.median(cpp), statistics.median(py)
    print(f"step overhead: {decisions} dribble decisions, C++ loop {c / decisions * 1e6:.1f} us, "
          f"Env.step {p / decisions * 1e6:.1f} us per decision: +{(p / c - 1) * 100:.1f} %")


def vector(threads, steps, worlds=16):
    envs = headstart.VectorEnv("dribble", num_envs=worlds, threads=threads, config=CONFIG, job=JOB)
    rng = np.random.default_rng(5)
    actions = rng.integers(len(envs.actions), size=(steps, worlds))
    envs.reset(seed=11)
    t = time.perf_counter()
    for a in actions:
        envs.step(a)
    wall = time.perf_counter() - t
    records = envs.records()
    decisions = sum(r["decisions"] for r in records)
    return len(records) / wall, decisions / wall


def farm():
    with tempfile.TemporaryDirectory() as out:
        subprocess.run([str(ROOT / "build/release/src/app/headstart"), "run", CONFIG, "--set", "run.seeds=2",
                        "--set", "dribble.agents=fsm,scratch", "--set", "sweep.dribble.expert=fsm",
                        "--set", "sweep.dribble.beta=0.5", "--set", "dribble.expert_episodes=20",
                        "--set", "dribble.eval_episodes=5", "--set", "run.threads=1", "--quiet",
                        "--out", out + "/run"], check=True, capture_output=True)
        run = headstart.open(out + "/run")
        import h5py
        eps = dec = wall = 0.0
        with h5py.File(run.path, "r") as f:
            for job in run.jobs.index[run.jobs["agent"] == "scratch"]:
                w = f["jobs"][job]["timing"].attrs["wall_seconds"]
                rows = run.episodes(job)
                eps, dec, wall = eps + len(rows), dec + rows["decisions"].sum(), wall + w
        return eps / wall, dec / wall


if __name__ == "__main__":
    decisions = int(sys.argv[1]) if len(sys.argv) > 1 else 4000
    overhead(decisions)
    f_eps, f_dec = farm()
    print(f"farm scratch learners, 1 thread: {f_eps:.1f} episodes/s, {f_dec:.0f} decisions/s")
    steps = max(decisions // 16, 50)
    one = vector(1, steps)
    two = vector(2, steps)
    print(f"VectorEnv 16 worlds, 1 thread: {one[0]:.1f} episodes/s, {one[1]:.0f} decisions/s")
    print(f"VectorEnv 16 worlds, 2 threads: {two[0]:.1f} episodes/s, {two[1]:.0f} decisions/s "
          f"({two[1] / one[1]:.2f}x one thread; per core {two[1] / 2 / f_dec:.2f}x the farm's decisions/s)")
