#!/usr/bin/python3
"""Draws the dribble learning curves (goal rate per block, mean with 95% CI bands over seeds) from
DIR/results.h5 /summary/dribble_curve, with the experts' greedy goal rates as dashed lines, to
DIR/dribble_curves.png (or --out FILE)."""

import argparse
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("dir", help="run folder holding results.h5")
    parser.add_argument("--out", help="PNG to write (default DIR/dribble_curves.png)")
    args = parser.parse_args()
    path = os.path.join(args.dir, "results.h5")
    if not os.path.exists(path):
        sys.exit(f"{path}: no such file")
    with h5py.File(path, "r") as f:
        if "summary/dribble_curve" not in f:
            sys.exit(f"{path}: no /summary/dribble_curve (did the run enable dribble?)")
        curve = f["summary/dribble_curve"][()]
        experts = f["summary/dribble_experts"][()] if "summary/dribble_experts" in f else None
    groups = []
    for g in curve["group"]:
        if text(g) not in groups:
            groups.append(text(g))
    fig, ax = plt.subplots(figsize=(10, 6))
    for group in groups:
        rows = [r for r in curve if text(r["group"]) == group]
        x = [r["episode_end"] for r in rows]
        mean = [r["goal_rate_mean"] for r in rows]
        ci = [0.0 if r["goal_rate_ci95"] != r["goal_rate_ci95"] else r["goal_rate_ci95"] for r in rows]
        line, = ax.plot(x, mean, label=group)
        ax.fill_between(x, [m - c for m, c in zip(mean, ci)], [m + c for m, c in zip(mean, ci)],
                        color=line.get_color(), alpha=0.15)
    if experts is not None:
        for row in experts:
            ax.axhline(row["goal_rate_mean"], linestyle="--", color="grey", linewidth=1)
            ax.annotate(f"{text(row['group'])} (greedy)", (0, row["goal_rate_mean"]), fontsize=8,
                        color="grey", va="bottom")
    ax.set_xlabel("training episodes")
    ax.set_ylabel("goal rate per block")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title("dribble: learning curves, mean and 95% CI over seeds")
    ax.legend(fontsize=7, loc="best")
    out = args.out or os.path.join(args.dir, "dribble_curves.png")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(out)


if __name__ == "__main__":
    main()
