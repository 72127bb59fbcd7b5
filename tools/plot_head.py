#!/usr/bin/python3
"""Draws the head-actuation Fig. 2 (mean localisation reward R after each action of the
kidnapped-robot test, one line per agent, bootstrap 95% interval bands over seeds) from /summary/head_curve of a
run's results.h5, with Table 2's R = 0.8 threshold. A sweep gets one panel per sweep point (its
keys and values as the panel's title), each agent drawn alike in every panel, one legend. Writes
RUN_DIR/head_fig2.png (200 dpi) and .pdf (or --out FILE.png). It reads the stored summary and
recomputes nothing.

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
    # A group is "agent key=value ...": the agent picks the line, the sweep point the panel.
    parts = {g: plot_style.group_parts(g) for g in dict.fromkeys(groups)}
    agents = list(dict.fromkeys(agent for agent, _ in parts.values()))
    points = list(dict.fromkeys(" ".join(f"{k}={v}" for k, v in values) for _, values in parts.values()))
    columns = min(3, len(points))
    rows_of_panels = -(-len(points) // columns)
    width = 7 if columns == 1 else 4.6 * columns
    height = 4.5 if rows_of_panels == 1 else 3.6 * rows_of_panels
    fig, axes = plt.subplots(rows_of_panels, columns, figsize=(width, height), squeeze=False, sharex=True,
                             sharey=True)
    last_action = int(curve["action"].max())
    for p, point in enumerate(points):
        ax = axes[p // columns][p % columns]
        for group, (agent, values) in parts.items():
            if " ".join(f"{k}={v}" for k, v in values) != point:
                continue
            rows = np.array([g == group for g in groups])
            action = curve["action"][rows]
            mean = curve["reward_mean"][rows]
            lo, hi = curve["reward_mean_lo"][rows], curve["reward_mean_hi"][rows]
            (line,) = ax.plot(action, mean, label=agent, linewidth=1.3,
                              **plot_style.line_style(agents.index(agent)))
            ok = ~(np.isnan(lo) | np.isnan(hi))  # one seed has no interval
            ax.fill_between(action[ok], lo[ok], hi[ok], color=line.get_color(), alpha=0.15, linewidth=0)
        ax.axhline(0.8, color="grey", linestyle=":", linewidth=1.2, label="R = 0.8 (Table 2 threshold)")
        ax.set_xticks(range(1, last_action + 1, 1 if columns == 1 else 2))
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
        if point:
            ax.set_title(point, fontsize=9)
        if p // columns == rows_of_panels - 1 or p + columns >= len(points):
            ax.tick_params(labelbottom=True)
            ax.set_xlabel("action number (head actions since the kidnapping)", fontsize=9 if columns > 1 else None)
        if p % columns == 0:
            ax.set_ylabel("mean localisation reward R (eq. 2, 0..1)", fontsize=9 if columns > 1 else None)
    for p in range(len(points), rows_of_panels * columns):
        axes[p // columns][p % columns].set_visible(False)
    heading = f"Kidnapped-robot test, mean over positions, bootstrap 95% interval over {seeds} seeds"
    if len(points) == 1:
        axes[0][0].set_title(heading + (f"\n{points[0]}" if points[0] else ""), fontsize=10)
    else:
        fig.suptitle(heading, fontsize=10)
    # One legend for every panel: each agent is drawn alike in all of them.
    handles, labels = axes[0][0].get_legend_handles_labels()
    for ax in axes.flat[1:len(points)]:
        for h, label in zip(*ax.get_legend_handles_labels()):
            if label not in labels:
                handles.append(h)
                labels.append(label)
    axes[0][columns - 1].legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
                                frameon=False)
    fig.tight_layout()
    out = args.out or os.path.join(args.run_dir, "head_fig2.png")
    for written in plot_style.save(fig, out):
        print(written)


if __name__ == "__main__":
    main()
