"""The imitative learner (docs/methods.md, method 2) in numpy: act greedily on the mixture
lambda Q(s) + (1 - lambda) Qhat(s), lambda = c(s) / (1 + c(s) + beta chat(s)), where Qhat and chat
are the expert's values and visit counts (the farm's expert job of the same seed, read from
RUN_DIR), and learn Q by Q-learning as examples/q_learning.py does.

    PYTHONPATH=build/release/python python3 examples/imitative.py RUN_DIR [GROUP]
"""
import numpy as np

from q_learning import command_line, compare, learn


def imitate(expert_q, expert_visits, beta):
    def values(q, n, s):
        lam = n[s] / (1.0 + n[s] + beta * expert_visits[s])
        return lam * q[s] + (1.0 - lam) * expert_q[s]
    return values


if __name__ == "__main__":
    run, group, envs = command_line(__doc__, "imitative")
    rng = np.random.default_rng(2012)
    curves = []
    for job, env in envs.items():
        c = run.jobs.loc[job]
        act = imitate(run.array(c["expert"], "q/q"), run.array(c["expert"], "q/visits"), float(c["dribble.beta"]))
        curves.append(learn(env, c, rng, act))
    compare(curves, run, group)
