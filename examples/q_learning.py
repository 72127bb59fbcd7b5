"""Tabular Q-learning on the dribble task in numpy, as the farm's scratch learner does it
(src/agents/dribble_agents.cpp): epsilon-greedy, alpha (or 1/n(s,a)) and epsilon linear over
decay_episodes, no bootstrap after a goal or the ball out, bootstrap after the time limit.

    PYTHONPATH=build/release/python python3 examples/q_learning.py RUN_DIR [GROUP]

RUN_DIR is a farm run with dribble learners (configs/dribble_imitation.ini, or any smaller one);
the script trains one numpy learner per seed of GROUP (a group of /summary/dribble_curve, e.g.
"scratch"; default: the first scratch group) in the run's own config and prints
its goal rate per block beside the farm's (mean and 95% interval over seeds). Same starts and
world noise, its own exploration stream.
"""
import argparse
import pathlib

import numpy as np

import headstart


def learn(env, c, rng, act=None):
    """One learner's training episodes; returns the goal rate per block. `c`: the job's row of
    run.jobs (its resolved keys, sweep point included); `act(q, n, s)` gives the values to be
    greedy on (default: the learner's own Q)."""
    seed_index = int(c["seed_index"])
    gamma, decay = float(c["dribble.gamma"]), max(int(c["dribble.decay_episodes"]), 1)
    episodes, block = int(c["dribble.episodes"]), int(c["dribble.block"])
    inverse = c["dribble.alpha_rule"] == "inverse_count"
    linear = lambda key, e: float(c[key]) + (float(c[key + "_final"]) - float(c[key])) * min(e, decay) / decay
    q = np.zeros((env.observation_space.n, env.action_space.n))
    n = np.zeros(env.observation_space.n)  # state visits c(s)
    pairs = np.zeros_like(q)               # n(s, a)
    goals = []
    for e in range(episodes):
        s, info = env.reset(options={"seed_index": seed_index, "episode": e})
        alpha, epsilon, done = linear("dribble.alpha", e), linear("dribble.epsilon", e), False
        while not done:
            values = np.where(info["action_mask"], q[s] if act is None else act(q, n, s), -np.inf)
            a = rng.choice(np.flatnonzero(info["action_mask"])) if rng.random() < epsilon else np.argmax(values)
            s2, r, terminated, truncated, info = env.step(int(a))
            n[s], pairs[s, a] = n[s] + 1, pairs[s, a] + 1
            step = 1.0 / pairs[s, a] if inverse else alpha
            q[s, a] += step * ((r if terminated else r + gamma * q[s2].max()) - q[s, a])
            s, done = s2, terminated or truncated
        goals.append(info["record"]["goals"] > 0)
    return np.array([np.mean(goals[b:b + block]) for b in range(0, episodes, block)])


def group_of(run, job):
    """The summary tables' group label of a job: its agent and sweep point (farm::GroupLabel)."""
    row = run.jobs.loc[job]
    sweep = [f"{k[len('sweep:'):]}={row[k]}" for k in run.jobs.columns if k.startswith("sweep:") and isinstance(row[k], str)]
    return frozenset([row["agent"], *sweep])


def setup(run_dir, agent, group=None):
    """The run, the chosen /summary/dribble_curve group of `agent` jobs (default: the first) and
    one env per job of it (in the run's own config.ini, following that job's protocol)."""
    run = headstart.open(run_dir)
    groups = [g for g in dict.fromkeys(run.summary("dribble_curve")["group"]) if g.split(" ")[0] == agent]
    if not groups:
        raise ValueError(f"{run_dir}: no dribble {agent} jobs")
    group = group or groups[0]
    if group not in groups:
        raise ValueError(f"{run_dir}: no {agent} group {group!r} (groups: {', '.join(groups)})")
    jobs = run.jobs[(run.jobs["task"] == "dribble") & (run.jobs["agent"] == agent)].index
    ids = [j for j in jobs if group_of(run, j) == frozenset(group.split(" "))]
    config = str(pathlib.Path(run.path).parent / "config.ini")
    return run, group, {j: headstart.make("dribble", config=config, job=j) for j in ids}


def command_line(doc, agent):
    """Parses RUN_DIR [GROUP] and returns setup()'s run, group and envs; --help prints `doc`, and
    a missing or bad argument (no such run, no such group) exits 2 with a one-line message."""
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", metavar="RUN_DIR",
                        help="a farm run with dribble learners (its folder or its results.h5)")
    parser.add_argument("group", metavar="GROUP", nargs="?",
                        help=f"one of the run's {agent} groups in /summary/dribble_curve (default: the first)")
    args = parser.parse_args()
    try:
        return setup(args.run_dir, agent, args.group)
    except (OSError, KeyError, ValueError) as error:
        # KeyError's str() quotes its message; the message itself names the run and what it has.
        parser.error(error.args[0] if isinstance(error, KeyError) and error.args else str(error))


def compare(curves, run, group):
    """Prints the numpy curve beside the farm's /summary/dribble_curve rows of `group`; returns
    how many blocks fall inside the farm's interval."""
    farm = run.summary("dribble_curve").query("group == @group")
    mean = np.mean(curves, axis=0)
    lo, hi = farm["goal_rate_mean_lo"].to_numpy(), farm["goal_rate_mean_hi"].to_numpy()
    # One seed has no interval (NaN bounds): such a block is shown but not judged (the numpy
    # learner explores with its own random stream, so its curve is not the farm's run itself).
    judged = ~(np.isnan(lo) | np.isnan(hi))
    inside = judged & (mean >= lo) & (mean <= hi)
    for row, m, ok, has in zip(farm.itertuples(), mean, inside, judged):
        bounds = f"[{row.goal_rate_mean_lo:.2f}, {row.goal_rate_mean_hi:.2f}]" if has else "(no interval)"
        verdict = ("inside" if ok else "OUTSIDE") if has else "-"
        print(f"{row.episode_end:5d}  numpy {m:.2f}  farm {row.goal_rate_mean:.2f} {bounds}  {verdict}")
    if not judged.any():
        print(f"no block has an interval to compare with ({group}, {len(curves)} seed): run 2 or more seeds")
    else:
        print(f"{inside.sum()} of {judged.sum()} blocks inside the farm's 95% interval ({group}, "
              f"{len(curves)} seeds)")
    return int(inside.sum())


if __name__ == "__main__":
    run, group, envs = command_line(__doc__, "scratch")
    rng = np.random.default_rng(2012)
    compare([learn(env, run.jobs.loc[job], rng) for job, env in envs.items()], run, group)
