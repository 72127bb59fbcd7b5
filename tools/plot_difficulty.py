#!/usr/bin/python3
"""The difficulty map: each head agent's improvement over Uniform (mean R over the 20 test
decisions, paired by seed, 95% CI over seeds) against the sensor difficulty scale, from
/summary/head_table2 of a run that swept humanoid.difficulty_scale (configs/difficulty_map.ini).
Prints the table (markdown) and draws RUN_DIR/difficulty_map.png (200 dpi) and .pdf (or --out
FILE.png), in the look of the other plot tools (tools/plot_style.py). It reads the stored summary
and recomputes nothing.

usage: tools/plot_difficulty.py RUN_DIR [--out FILE.png] [--profile-scale S]
"""
import argparse
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_style  # noqa: E402

KEY = "humanoid.difficulty_scale"


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def mean_ci(mean, half_width, unit=""):
    """'mean ± half-width', or the mean alone where there is no interval (one seed)."""
    if not np.isfinite(half_width):
        return f"{mean:.1f}{unit} (no interval)"
    return f"{mean:.1f} ± {half_width:.1f}{unit}"


def test_positions(f):
    """head.test_positions of the run, from the resolved config it stored (None if absent)."""
    import configparser

    config = configparser.ConfigParser(interpolation=None)
    try:
        config.read_string(text(f.attrs.get("config", "")))
        return config.getint("head", "test_positions")
    except (configparser.Error, ValueError):
        return None


def main():
    parser = argparse.ArgumentParser(description="Plot the difficulty map of a head-task sweep.")
    parser.add_argument("run_dir", help="run folder holding results.h5")
    parser.add_argument("--out", help="PNG to write, a PDF beside it (default RUN_DIR/difficulty_map.png)")
    parser.add_argument("--profile-scale", type=float, default=1.0,
                        help="scale that marks the calibrated profile on the plot (default 1)")
    args = parser.parse_args()
    plot_style.check_png(args.out)
    if not math.isfinite(args.profile_scale):
        plot_style.fail(f"--profile-scale {args.profile_scale:g}: allowed a finite number (a value of {KEY})")
    path = os.path.join(args.run_dir, "results.h5")
    with plot_style.open_results(args.run_dir) as f:
        table = plot_style.summary_table(
            f, path, "head_table2",
            ["group", "cases_r08_within4_mean", "cases_r08_within4_ci95", "actions_to_mean_r08_mean",
             "actions_to_mean_r08_ci95", "seeds_reached", "improvement_over_uniform_pct_mean",
             "improvement_over_uniform_pct_ci95"],
            "was head.enabled true?")
        seeds = int(f.attrs.get("seeds", 0))
        positions = test_positions(f)
    rows = {}
    for row in table:
        group = text(row["group"])
        match = re.search(re.escape(KEY) + r"=([0-9.eE+-]+)", group)
        if not match:
            plot_style.fail(f"{path}: group '{group}' has no {KEY} sweep value (sweep that key)")
        agent = group.split(" ")[0]
        rows[(agent, float(match.group(1)))] = row
    agents = list(dict.fromkeys(a for a, _ in rows))
    if "uniform" not in agents:
        plot_style.fail(f"{path}: no uniform rows: the map is each agent's improvement over Uniform "
                        "(add uniform to head.agents)")
    scales = sorted({s for _, s in rows})
    others = [a for a in agents if a != "uniform"]
    of = f" (of {positions})" if positions else ""
    columns = ["difficulty scale", f"Uniform: cases within 4{of}", "Uniform: actions to mean R > 0.8"]
    columns += [f"{a} vs Uniform" for a in others]
    print("| " + " | ".join(columns) + " |")
    print("|" + " --- |" * len(columns))
    for s in scales:
        u = rows.get(("uniform", s))
        cells = [f"{s:g}"]
        if u is not None:
            cells.append(mean_ci(u['cases_r08_within4_mean'], u['cases_r08_within4_ci95']))
            cells.append(mean_ci(u['actions_to_mean_r08_mean'], u['actions_to_mean_r08_ci95'])
                         + f" ({int(u['seeds_reached'])} reach)")
        else:
            cells += ["–", "–"]
        for a in agents:
            if a == "uniform":
                continue
            r = rows.get((a, s))
            cells.append("–" if r is None else
                         ("+" if r['improvement_over_uniform_pct_mean'] >= 0 else "")
                         + mean_ci(r['improvement_over_uniform_pct_mean'],
                                   r['improvement_over_uniform_pct_ci95'], " %"))
        print("| " + " | ".join(cells) + " |")

    fig, ax = plt.subplots(figsize=(7, 4.5))
    # Each agent keeps its place in the palette (Uniform, first in the run, is the zero line here),
    # as in tools/plot_head.py's Fig. 2 of the same agents.
    # The agents' points at one scale are drawn a little apart, so that their bars stay readable.
    spread = 0.012 * (max(scales) - min(scales) if len(scales) > 1 else 1.0)
    for k, a in enumerate(agents):
        if a == "uniform":
            continue
        xs = [s for s in scales if (a, s) in rows]
        shift = (others.index(a) - (len(others) - 1) / 2.0) * spread
        mean = np.array([rows[(a, s)]["improvement_over_uniform_pct_mean"] for s in xs])
        ci = np.array([rows[(a, s)]["improvement_over_uniform_pct_ci95"] for s in xs])
        ax.errorbar(np.array(xs) + shift, mean, yerr=np.where(np.isfinite(ci), ci, 0.0), capsize=3,
                    linewidth=1.3, label=a, **plot_style.line_style(k))
    ax.axhline(0.0, color="grey", linewidth=1)
    ax.axvline(0.0, color="grey", linestyle=":", linewidth=1)
    ax.axvline(args.profile_scale, color="grey", linestyle="--", linewidth=1)
    ax.text(0.0, ax.get_ylim()[1], " today", va="top", fontsize=8)
    ax.text(args.profile_scale, ax.get_ylim()[1], " robot2012", va="top", fontsize=8)
    ax.set_xlabel(f"sensor difficulty scale ({KEY}; 0 = today's camera, 1 = robot2012)")
    ax.set_ylabel("improvement over Uniform, % of mean R"
                  + (" (95% CI)" if seeds > 1 else " (one seed: no interval)"))
    ax.set_title(f"When head learning pays: kidnapped-robot test, {seeds} seeds per point", fontsize=10)
    if others:
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    ax.grid(alpha=0.3)
    out = args.out or os.path.join(args.run_dir, "difficulty_map.png")
    for written in plot_style.save(fig, out):
        print(written)


if __name__ == "__main__":
    main()
