"""The imitative learner (methods.md, method 2) in numpy: act greedily on the mixture
lambda Q(s) + (1 - lambda) Qhat(s), lambda = c(s) / (1 + c(s) + beta chat(s)), where Qhat and chat
are the expert's values and visit counts (here: the farm's RL expert of the same seed, read from
RUN_DIR), and learn Q by Q-learning as examples/q_learning.py does.

    PYTHONPATH=build/release/python python3 examples/imitative.py RUN_DIR [SEEDS]
"""
import sys

import numpy as np

import headstart
from q_learning import CONFIG, compare, learn


def imitate(expert_q, expert_visits, beta):
    def values(q, n, s):
        lam = n[s] / (1.0 + n[s] + beta * expert_visits[s])
        return lam * q[s] + (1.0 - lam) * expert_q[s]
    return values


if __name__ == "__main__":
    run_dir, seeds = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 10
    run = headstart.open(run_dir)
    beta = float(run.jobs.filter(like="imitative", axis=0)["dribble.beta"].iloc[0])
    c = headstart.load_config(CONFIG, {"sweep.dribble.beta": beta}).values
    env = headstart.make("dribble", config=CONFIG, overrides={"sweep.dribble.beta": beta},
                         job=f"dribble-imitative-beta{beta:g}-expertrl-s00")
    rng = np.random.default_rng(2012)
    curves = []
    for s in range(seeds):
        expert = f"dribble-rl-s{s:02d}"
        act = imitate(run.array(expert, "q/q"), run.array(expert, "q/visits"), beta)
        curves.append(learn(env, s, c, rng, act))
    compare(curves, run_dir, f"imitative-beta{beta:g}-expertrl")
