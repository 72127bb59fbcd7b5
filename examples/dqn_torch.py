"""A small DQN on the dribble task with PyTorch (Debian: python3-torch), 8 worlds stepped by
headstart.VectorEnv. Optional: the tests check its command line only (torch may be absent).

    PYTHONPATH=build/release/python python3 examples/dqn_torch.py [STEPS]

STEPS: VectorEnv steps of 8 decisions each (default 20000). The config is the repository's
configs/dribble_imitation.ini, found from this file's place, so any working folder does.
Inputs are the raw observation (ball and goal range and bearing, NaN when not seen) turned into
(seen, range, sin, cos) per object; the state index the tabular learners use is not needed.
"""
import argparse
import pathlib
import sys

import numpy as np

import headstart

try:
    import torch
except ImportError:  # --help and argument errors need no torch; main() says what to install
    torch = None

CONFIG = pathlib.Path(__file__).resolve().parent.parent / "configs" / "dribble_imitation.ini"


def features(raw):
    seen = ~np.isnan(raw[:, 0::2])
    r, b = np.nan_to_num(raw[:, 0::2]), np.nan_to_num(raw[:, 1::2])
    return torch.tensor(np.concatenate([seen, r, np.sin(b), np.cos(b)], axis=1), dtype=torch.float32)


def main(steps):
    # A learner job: its episodes go on over fresh starts (an expert job's test passes end, then cycle).
    envs = headstart.VectorEnv("dribble", num_envs=8, threads=2, config=CONFIG, job="dribble-scratch-s00")
    actions = len(envs.actions)
    net = torch.nn.Sequential(torch.nn.Linear(8, 64), torch.nn.ReLU(), torch.nn.Linear(64, actions))
    target = torch.nn.Sequential(torch.nn.Linear(8, 64), torch.nn.ReLU(), torch.nn.Linear(64, actions))
    target.load_state_dict(net.state_dict())
    optimiser = torch.optim.Adam(net.parameters(), lr=1e-3)
    memory, rng, gamma = [], np.random.default_rng(0), float(headstart.load_config(CONFIG)["dribble.gamma"])
    _, info = envs.reset(seed=11)
    x, restarting, goals, finished = features(info["raw"]), np.zeros(8, bool), 0, 0
    for t in range(steps):
        epsilon = max(0.05, 1.0 - t / (0.5 * steps))
        with torch.no_grad():
            greedy = net(x).masked_fill(~torch.tensor(info["action_mask"]), -1e9).argmax(1).numpy()
        explore = rng.random(8) < epsilon
        a = np.where(explore, rng.integers(actions, size=8), greedy)
        _, reward, terminated, truncated, info = envs.step(a)
        x2 = features(info["raw"])
        for i in np.flatnonzero(~restarting):  # a restarting world's step only reset it
            memory.append((x[i], a[i], reward[i], x2[i], float(terminated[i])))
        goals += int((reward[terminated] > 0).sum())
        finished += int((terminated | truncated).sum())
        x, restarting = x2, terminated | truncated
        memory = memory[-50000:]
        if len(memory) >= 512:
            batch = [memory[k] for k in rng.integers(len(memory), size=128)]
            s, act, r, s2, done = (torch.stack([b[0] for b in batch]), torch.tensor([b[1] for b in batch]),
                                   torch.tensor([b[2] for b in batch], dtype=torch.float32),
                                   torch.stack([b[3] for b in batch]), torch.tensor([b[4] for b in batch]))
            with torch.no_grad():
                y = r + gamma * (1 - done) * target(s2).max(1).values
            loss = torch.nn.functional.smooth_l1_loss(net(s).gather(1, act[:, None]).squeeze(1), y)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
        if t % 500 == 0:
            target.load_state_dict(net.state_dict())
            print(f"step {t}: {finished} episodes, goal rate {goals / max(finished, 1):.2f}")
            goals = finished = 0


def steps_count(text):
    """STEPS as argparse's type: a whole number of 1 or more."""
    try:
        steps = int(text)
    except ValueError:
        steps = 0
    if steps < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: allowed a whole number of 1 or more")
    return steps


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("steps", metavar="STEPS", type=steps_count, nargs="?", default=20000,
                        help="VectorEnv steps to train (8 decisions each; default 20000)")
    args = parser.parse_args()
    if torch is None:
        sys.exit(f"{parser.prog}: needs PyTorch (Debian: apt install python3-torch)")
    main(args.steps)
