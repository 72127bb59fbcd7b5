"""Timed runs of the Python envs (README, Performance). Not a test: prints numbers.

    PYTHONPATH=build/release/python python3 tests/bench/python_env_bench.py [DECISIONS]

1. Step overhead: the same random dribble decisions (and the resets between episodes) stepped from
   Python through Env.step and in one C++ loop over the same TaskEnv; alternating rounds, medians
   of the process's CPU time (wall time beside it).
2. VectorEnv episodes, decisions and simulated seconds per second with 1 and 2 threads (16 worlds,
   random actions), beside the farm's own dribble run (FSM experts and scratch learners) on 1 and
   2 threads. Each VectorEnv run is a process of its own; rounds alternate 1 thread, 2 threads and
   two 1-thread processes at once, which is what this machine's two cores give when both are busy
   (the ceiling of any 2-thread speed-up here); medians over the rounds. Simulated seconds compare
   the farm with random actions fairly: a random episode's decisions are not a learner's. The load
   average is printed: only a run on an otherwise idle machine says anything about threads.
"""
import json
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
    """Totals of one VectorEnv run: episodes, decisions and simulated seconds finished, its wall and
    CPU seconds."""
    envs = headstart.VectorEnv("dribble", num_envs=worlds, threads=threads, config=CONFIG, job=JOB)
    rng = np.random.default_rng(5)
    actions = rng.integers(len(envs.actions), size=(steps, worlds))
    envs.reset(seed=11)
    t, c = time.perf_counter(), time.process_time()
    for a in actions:
        envs.step(a)
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    records = envs.records()
    return {"episodes": len(records), "decisions": sum(r["decisions"] for r in records),
            "sim": sum(r["sim_seconds"] for r in records), "wall": wall, "cpu": cpu}


def rates(t):
    return {"episodes/s": t["episodes"] / t["wall"], "decisions/s": t["decisions"] / t["wall"],
            "sim s/s": t["sim"] / t["wall"], "episodes/cpu s": t["episodes"] / t["cpu"],
            "decisions/cpu s": t["decisions"] / t["cpu"], "sim s/cpu s": t["sim"] / t["cpu"]}


def vector_processes(threads_each, steps):
    """One VectorEnv per entry of threads_each, each in a process of its own, all started at once;
    their totals summed over the wall time of the slowest."""
    procs = [subprocess.Popen([sys.executable, __file__, "--vector", str(t), str(steps)],
                              stdout=subprocess.PIPE, text=True) for t in threads_each]
    runs = [json.loads(p.communicate()[0]) for p in procs]
    total = {k: sum(r[k] for r in runs) for k in ("episodes", "decisions", "sim", "cpu")}
    total["wall"] = max(r["wall"] for r in runs)
    return rates(total)


def median_rates(runs):
    return {k: statistics.median(r[k] for r in runs) for k in runs[0]}


def farm(threads):
    """The farm's own dribble run (FSM experts and scratch learners, 2 seeds) on `threads` threads:
    every dribble episode it ran, over the process's wall and CPU time."""
    with tempfile.TemporaryDirectory() as out:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run([str(ROOT / "build/release/src/app/headstart"), "run", CONFIG, "--set", "run.seeds=2",
                        "--set", "dribble.agents=fsm,scratch", "--set", "sweep.dribble.expert=fsm",
                        "--set", "sweep.dribble.beta=0.5", "--set", "dribble.expert_episodes=20",
                        "--set", "dribble.eval_episodes=5", "--set", f"run.threads={threads}", "--quiet",
                        "--out", out + "/run"], check=True, capture_output=True)
        wall = time.perf_counter() - t
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
        every = headstart.open(out + "/run").episodes(task="dribble")
        return rates({"episodes": len(every), "decisions": every["decisions"].sum(),
                      "sim": every["sim_seconds"].sum(), "wall": wall, "cpu": cpu})


def show(name, r):
    print(f"{name}: {r['episodes/s']:.1f} episodes/s, {r['decisions/s']:.0f} decisions/s, {r['sim s/s']:.0f} "
          f"simulated s/s; per CPU second {r['episodes/cpu s']:.1f} episodes, {r['decisions/cpu s']:.0f} "
          f"decisions, {r['sim s/cpu s']:.0f} simulated s")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--vector"]:
        print(json.dumps(vector(int(sys.argv[2]), int(sys.argv[3]))))
        sys.exit(0)
    decisions = int(sys.argv[1]) if len(sys.argv) > 1 else 4000
    rounds = 3
    print(f"load average before: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    overhead(decisions)
    farm1, farm2 = farm(1), farm(2)
    show("farm (FSM experts + scratch learners), 1 thread", farm1)
    show("farm (FSM experts + scratch learners), 2 threads", farm2)
    steps = max(decisions // 16, 50)
    one, two, pair = [], [], []
    for _ in range(rounds):
        one.append(vector_processes([1], steps))
        two.append(vector_processes([2], steps))
        pair.append(vector_processes([1, 1], steps))
    one, two, pair = median_rates(one), median_rates(two), median_rates(pair)
    show(f"VectorEnv 16 worlds, 1 thread (median of {rounds})", one)
    show(f"VectorEnv 16 worlds, 2 threads (median of {rounds})", two)
    show(f"two 1-thread VectorEnv processes at once (median of {rounds})", pair)
    print(f"2 threads / 1 thread (wall simulated s/s): {two['sim s/s'] / one['sim s/s']:.2f}x; "
          f"two processes / 1 thread: {pair['sim s/s'] / one['sim s/s']:.2f}x (what two busy cores give "
          f"here); 2 threads / two processes: {two['sim s/s'] / pair['sim s/s']:.2f}x; "
          f"the farm's 2 threads / 1 thread: {farm2['sim s/s'] / farm1['sim s/s']:.2f}x")
    print(f"per core, simulated s per wall s: VectorEnv 2 threads / the farm's 2 threads "
          f"{two['sim s/s'] / farm2['sim s/s']:.2f}x; VectorEnv 1 thread / the farm's 1 thread "
          f"{one['sim s/s'] / farm1['sim s/s']:.2f}x")
    print(f"load average after: {os.getloadavg()[0]:.1f}")
