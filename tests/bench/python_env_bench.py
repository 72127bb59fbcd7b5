"""Timed runs of the Python envs (README, Performance). Not a test: prints numbers.

    PYTHONPATH=build/release/python python3 tests/bench/python_env_bench.py [DECISIONS]

1. Step overhead: the same random dribble decisions (and the resets between episodes) stepped from
   Python through Env.step and in one C++ loop over the same TaskEnv; alternating rounds, medians
   of the process's CPU time (wall time beside it).
2. VectorEnv decisions and episodes per second with 1 and 2 threads (16 worlds, random actions),
   beside the farm's own scratch learners run on 1 thread: per CPU second (what a core does,
   whatever else loads the machine) and per wall second (the thread speed-up, meaningful only on
   an otherwise idle machine; the load average is printed).
"""
import os
import resource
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
JOB = "dribble-scratch-s00"


def overhead(decisions, rounds=5):
    env = headstart.make("dribble", config=CONFIG, job=JOB)
    actions = np.random.default_rng(3).integers(len(env.actions), size=decisions)
    py, cpp, py_wall, cpp_wall = [], [], [], []
    for _ in range(rounds):
        env.reset(seed=11, options={"episode": 0})
        t, w = time.process_time(), time.perf_counter()
        _headstart.step_loop(env._core, actions)
        cpp.append(time.process_time() - t)
        cpp_wall.append(time.perf_counter() - w)
        env.reset(seed=11, options={"episode": 0})
        t, w = time.process_time(), time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(int(a))
            if terminated or truncated:
                env.reset()
        py.append(time.process_time() - t)
        py_wall.append(time.perf_counter() - w)
    c, p = statistics.median(cpp), statistics.median(py)
    cw, pw = statistics.median(cpp_wall), statistics.median(py_wall)
    print(f"step overhead: {decisions} dribble decisions, CPU per decision: C++ loop {c / decisions * 1e6:.1f} us, "
          f"Env.step {p / decisions * 1e6:.1f} us: +{(p / c - 1) * 100:.1f} % "
          f"(wall: {cw / decisions * 1e6:.1f} us vs {pw / decisions * 1e6:.1f} us, +{(pw / cw - 1) * 100:.1f} %)")


def vector(threads, steps, worlds=16):
    envs = headstart.VectorEnv("dribble", num_envs=worlds, threads=threads, config=CONFIG, job=JOB)
    rng = np.random.default_rng(5)
    actions = rng.integers(len(envs.actions), size=(steps, worlds))
    envs.reset(seed=11)
    t, c = time.perf_counter(), time.process_time()
    for a in actions:
        envs.step(a)
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    records = envs.records()
    decisions = sum(r["decisions"] for r in records)
    return {"episodes/s": len(records) / wall, "decisions/s": decisions / wall,
            "episodes/cpu s": len(records) / cpu, "decisions/cpu s": decisions / cpu}


def farm():
    """The farm's scratch learners on 1 thread: rates per wall second of their jobs and per CPU
    second of the whole run (which also holds the FSM experts they learn beside)."""
    with tempfile.TemporaryDirectory() as out:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run([str(ROOT / "build/release/src/app/headstart"), "run", CONFIG, "--set", "run.seeds=2",
                        "--set", "dribble.agents=fsm,scratch", "--set", "sweep.dribble.expert=fsm",
                        "--set", "sweep.dribble.beta=0.5", "--set", "dribble.expert_episodes=20",
                        "--set", "dribble.eval_episodes=5", "--set", "run.threads=1", "--quiet",
                        "--out", out + "/run"], check=True, capture_output=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
        run = headstart.open(out + "/run")
        import h5py
        eps = dec = wall = 0.0
        with h5py.File(run.path, "r") as f:
            for job in run.jobs.index[run.jobs["agent"] == "scratch"]:
                w = f["jobs"][job]["timing"].attrs["wall_seconds"]
                rows = run.episodes(job)
                eps, dec, wall = eps + len(rows), dec + rows["decisions"].sum(), wall + w
        every = run.episodes(task="dribble")
        return {"episodes/s": eps / wall, "decisions/s": dec / wall,
                "episodes/cpu s": len(every) / cpu, "decisions/cpu s": every["decisions"].sum() / cpu}


def show(name, r):
    print(f"{name}: {r['episodes/s']:.1f} episodes/s, {r['decisions/s']:.0f} decisions/s; per CPU second "
          f"{r['episodes/cpu s']:.1f} episodes, {r['decisions/cpu s']:.0f} decisions")


if __name__ == "__main__":
    decisions = int(sys.argv[1]) if len(sys.argv) > 1 else 4000
    print(f"load average before: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    overhead(decisions)
    f = farm()
    show("farm scratch learners, 1 thread", f)
    steps = max(decisions // 16, 50)
    one, two = vector(1, steps), vector(2, steps)
    show("VectorEnv 16 worlds, 1 thread", one)
    show("VectorEnv 16 worlds, 2 threads", two)
    print(f"2 threads / 1 thread (wall decisions/s): {two['decisions/s'] / one['decisions/s']:.2f}x; "
          f"VectorEnv 2 threads per CPU second / the farm's: {two['decisions/cpu s'] / f['decisions/cpu s']:.2f}x "
          f"(per wall second per thread / the farm's 1 thread: {two['decisions/s'] / 2 / f['decisions/s']:.2f}x)")
    print(f"load average after: {os.getloadavg()[0]:.1f}")
