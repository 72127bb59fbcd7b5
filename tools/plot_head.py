#!/usr/bin/python3
"""Draws the head-actuation Fig. 2 (mean localisation reward R after each action of the
kidnapped-robot test, one line per agent, 95% CI bands over seeds; the farm-side baselines
rules and infogain dashed) from /summary/head_curve of a run's results.h5. It reads the stored
summary and recomputes nothing.

usage: tools/plot_head.py RUN_DIR [--out FILE.png]
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def main():
    parser = argparse.ArgumentParser(description="Plot Fig. 2 of the head-actuation run.")
    parser.add_argument("run_dir", help="run folder holding results.h5")
    parser.add_argument("--out", help="PNG to write (default RUN_DIR/head_fig2.png)")
    args = parser.parse_args()
    path = os.path.join(args.run_dir, "results.h5")
    if not os.path.exists(path):
        sys.exit(f"{path}: no such file (give the folder of a finished run)")
    with h5py.File(path, "r") as f:
        if "summary/head_curve" not in f:
            sys.exit(f"{path}: no /summary/head_curve (was head.enabled true?)")
        curve = f["summary/head_curve"][()]
        title = text(f["summary/head_curve"].attrs.get("title", "head_curve"))
        seeds = int(f.attrs.get("seeds", 0))
    groups = [text(g) for g in curve["group"]]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for group in dict.fromkeys(groups):
        rows = np.array([g == group for g in groups])
        action = curve["action"][rows]
        mean = curve["reward_mean"][rows]
        ci = np.nan_to_num(curve["reward_ci95"][rows])
        # The farm-side baselines (no learning) dashed, the learners and Uniform solid.
        baseline = group.split(" ")[0] in ("rules", "infogain")
        (line,) = ax.plot(action, mean, marker="o", markersize=3, label=group,
                          linestyle="--" if baseline else "-")
        ax.fill_between(action, mean - ci, mean + ci, color=line.get_color(), alpha=0.2, linewidth=0)
    ax.axhline(0.8, color="grey", linestyle=":", linewidth=1)
    ax.set_xlabel("action number")
    ax.set_ylabel("mean localisation reward R (eq. 2)")
    ax.set_xticks(range(1, int(curve["action"].max()) + 1))
    ax.set_ylim(0, 1)
    ax.set_title(f"Kidnapped-robot test, mean over positions, 95% CI over {seeds} seeds", fontsize=10)
    ax.legend(loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    out = args.out or os.path.join(args.run_dir, "head_fig2.png")
    fig.savefig(out, dpi=120)
    print(f"{out}: {title}")


if __name__ == "__main__":
    main()
