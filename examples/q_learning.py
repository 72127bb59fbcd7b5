"""Tabular Q-learning on the dribble task in numpy, as the farm's scratch learner does it
(src/agents/dribble_agents.cpp): epsilon-greedy, alpha and epsilon linear over decay_episodes,
no bootstrap after a goal or the ball out, bootstrap after the time limit.

    PYTHONPATH=build/release/python python3 examples/q_learning.py RUN_DIR [SEEDS]

RUN_DIR is a farm run of configs/dribble_imitation.ini; the script prints its curve beside the
farm's scratch learners' (mean and 95% CI over seeds). Same starts, its own exploration stream.
"""
import sys

import numpy as np

import headstart

CONFIG = "configs/dribble_imitation.ini"


def learn(env, seed_index, c, rng, act=None):
    """One learner's training episodes; returns the goal rate per block. `act(q, n, s)` gives the
    values to be greedy on (default: the learner's own Q)."""
    gamma, decay = float(c["dribble.gamma"]), int(c["dribble.decay_episodes"])
    episodes, block = int(c["dribble.episodes"]), int(c["dribble.block"])
    linear = lambda key, e: float(c[key]) + (float(c[key + "_final"]) - float(c[key])) * min(e, decay) / decay
    q = np.zeros((env.observation_space.n, env.action_space.n))
    n = np.zeros(env.observation_space.n)  # state visits c(s)
    goals = []
    for e in range(episodes):
        s, info = env.reset(options={"seed_index": seed_index, "episode": e})
        alpha, epsilon, done = linear("dribble.alpha", e), linear("dribble.epsilon", e), False
        while not done:
            values = np.where(info["action_mask"], q[s] if act is None else act(q, n, s), -np.inf)
            a = rng.choice(np.flatnonzero(info["action_mask"])) if rng.random() < epsilon else np.argmax(values)
            s2, r, terminated, truncated, info = env.step(int(a))
            n[s] += 1
            q[s, a] += alpha * ((r if terminated else r + gamma * q[s2].max()) - q[s, a])
            s, done = s2, terminated or truncated
        goals.append(info["record"]["goals"] > 0)
    return np.array([np.mean(goals[b:b + block]) for b in range(0, episodes, block)])


def compare(curves, run_dir, group):
    farm = headstart.open(run_dir).summary("dribble_curve").query("group == @group")
    mean = np.mean(curves, axis=0)
    inside = np.abs(mean - farm["goal_rate_mean"].to_numpy()) <= farm["goal_rate_ci95"].to_numpy()
    for row, m, ok in zip(farm.itertuples(), mean, inside):
        print(f"{row.episode_end:4d}  numpy {m:.2f}  farm {row.goal_rate_mean:.2f} ± {row.goal_rate_ci95:.2f}"
              f"  {'inside' if ok else 'OUTSIDE'}")
    print(f"{inside.sum()} of {len(inside)} blocks inside the farm's 95% CI ({group})")


if __name__ == "__main__":
    run_dir, seeds = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 10
    c = headstart.load_config(CONFIG).values
    env = headstart.make("dribble", config=CONFIG, job="dribble-scratch-expertfsm-s00")
    rng = np.random.default_rng(2012)
    compare([learn(env, s, c, rng) for s in range(seeds)], run_dir, "scratch-expertfsm")
