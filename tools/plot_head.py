#!/usr/bin/python3
"""Draws the head-actuation Fig. 2 (mean localisation reward R after each action of the
kidnapped-robot test, one line per agent, bootstrap 95% interval bands over seeds) from /summary/head_curve of a
run's results.h5, with Table 2's R = 0.8 threshold. Writes RUN_DIR/head_fig2.png (200 dpi) and
.pdf (or --out FILE.png). It reads the stored summary and recomputes nothing.

usage: tools/plot_head.py RUN_DIR [--out FILE.png]
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_style  # noqa: E402


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def main():
    parser = argparse.ArgumentParser(description="Plot Fig. 2 of the head-actuation run.")
    parser.add_argument("run_dir", help="run folder holding results.h5")
    parser.add_argument("--out", help="PNG to write, a PDF beside it (default RUN_DIR/head_fig2.png)")
    args = parser.parse_args()
    plot_style.check_png(args.out)
    path = os.path.join(args.run_dir, "results.h5")
    with plot_style.open_results(args.run_dir) as f:
        curve = plot_style.summary_table(
            f, path, "head_curve", ["group", "action", "reward_mean", "reward_mean_lo", "reward_mean_hi"],
            "was head.enabled true?")
        seeds = int(f.attrs.get("seeds", 0))
    groups = [text(g) for g in curve["group"]]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k, group in enumerate(dict.fromkeys(groups)):
        rows = np.array([g == group for g in groups])
        action = curve["action"][rows]
        mean = curve["reward_mean"][rows]
        lo, hi = curve["reward_mean_lo"][rows], curve["reward_mean_hi"][rows]
        (line,) = ax.plot(action, mean, label=group, linewidth=1.3, **plot_style.line_style(k))
        ok = ~(np.isnan(lo) | np.isnan(hi))  # one seed has no interval
        ax.fill_between(action[ok], lo[ok], hi[ok], color=line.get_color(), alpha=0.15, linewidth=0)
    ax.axhline(0.8, color="grey", linestyle=":", linewidth=1.2, label="R = 0.8 (Table 2 threshold)")
    ax.set_xlabel("action number (head actions since the kidnapping)")
    ax.set_ylabel("mean localisation reward R (eq. 2, 0..1)")
    ax.set_xticks(range(1, int(curve["action"].max()) + 1))
    ax.set_ylim(0, 1)
    ax.set_title(f"Kidnapped-robot test, mean over positions, bootstrap 95% interval over {seeds} seeds", fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    ax.grid(alpha=0.3)
    out = args.out or os.path.join(args.run_dir, "head_fig2.png")
    for written in plot_style.save(fig, out):
        print(written)


if __name__ == "__main__":
    main()
