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
    # One panel per expert (the learners that read it, plus the expert's own training curve), so
    # the comparison a reader makes, learner vs learner under the same expert, sits in one panel.
    def expert_of(group):
        for word in group.split():
            if word.startswith("dribble.expert="):
                return word.split("=", 1)[1]
        return group if " " not in group else "other"

    panels = []
    for group in groups:
        if expert_of(group) not in panels:
            panels.append(expert_of(group))
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 * len(panels), 5.5), squeeze=False,
                             sharey=True)
    colours = plt.get_cmap("tab10")
    expert_rates = {}
    if experts is not None:
        for row in experts:
            expert_rates[text(row["group"])] = (row["goal_rate_mean"], row["goal_rate_ci95"])
    for ax, panel in zip(axes[0], panels):
        members = [g for g in groups if expert_of(g) == panel]
        for k, group in enumerate(members):
            rows = [r for r in curve if text(r["group"]) == group]
            x = [r["episode_end"] for r in rows]
            mean = [r["goal_rate_mean"] for r in rows]
            ci = [0.0 if r["goal_rate_ci95"] != r["goal_rate_ci95"] else r["goal_rate_ci95"]
                  for r in rows]
            label = " ".join(w for w in group.split() if not w.startswith("dribble.expert="))
            label = label.replace("dribble.", "")
            line, = ax.plot(x, mean, label=label, color=colours(k % 10), marker=".")
            ax.fill_between(x, [m - c for m, c in zip(mean, ci)], [m + c for m, c in zip(mean, ci)],
                            color=line.get_color(), alpha=0.12)
        if panel in expert_rates:
            rate, ci = expert_rates[panel]
            ax.axhline(rate, linestyle="--", color="black", linewidth=1,
                       label=f"{panel} expert, greedy ({rate:.2f} ± {ci:.2f})")
        ax.set_xlabel("training episodes")
        ax.set_title(f"expert: {panel}")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    axes[0][0].set_ylabel("goal rate per block (mean, 95% CI over seeds)")
    fig.suptitle("dribble: learning curves")
    out = args.out or os.path.join(args.dir, "dribble_curves.png")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(out)


if __name__ == "__main__":
    main()
