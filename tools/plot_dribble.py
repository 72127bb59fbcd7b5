#!/usr/bin/python3
"""Draws the dribble learning curves from DIR/results.h5 /summary/dribble_curve (goal rate per
block of training episodes, mean with 95% bootstrap bands over seeds): one panel per expert with the
learners that read it, the expert's own goal rate as a dashed line, the greedy rate of the Qhat it
hands over as a dotted one and uniform play's as a grey dash-dotted one, and the experts' own
training curves in a panel of their own. Writes DIR/dribble_curves.png (200 dpi) and .pdf (or
--out FILE.png). It reads the stored summary and recomputes nothing."""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_style  # noqa: E402


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def key_value(group, key):
    return dict(plot_style.group_parts(group)[1]).get(key)


def short_label(group, drop=("dribble.expert",)):
    agent, values = plot_style.group_parts(group)
    words = [agent]
    for key, value in values:
        if key in drop:
            continue
        key = key.split(".")[-1]
        words.append(("β" if key == "beta" else key) + "=" + value)
    return " ".join(words)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("dir", help="run folder holding results.h5")
    parser.add_argument("--out", help="PNG to write, a PDF beside it (default DIR/dribble_curves.png)")
    args = parser.parse_args()
    plot_style.check_png(args.out)
    path = os.path.join(args.dir, "results.h5")
    with plot_style.open_results(args.dir) as f:
        curve = plot_style.summary_table(
            f, path, "dribble_curve",
            ["group", "episode_end", "goal_rate_mean", "goal_rate_mean_lo", "goal_rate_mean_hi"],
            "did the run enable dribble?")
        experts = (plot_style.summary_table(f, path, "dribble_experts", ["group"], "")
                   if "summary/dribble_experts" in f else None)
        seeds = int(f.attrs.get("seeds", 0))
    groups = list(dict.fromkeys(text(g) for g in curve["group"]))
    expert_groups = [text(g) for g in experts["group"]] if experts is not None else []
    expert_rates = {}
    names = experts.dtype.names if experts is not None else ()
    if experts is not None:
        for row in experts:
            expert_rates[text(row["group"])] = {
                rate: (row[rate + "_mean"], row[rate + "_mean_lo"], row[rate + "_mean_hi"])
                for rate in ("goal_rate", "qhat_goal_rate", "random_goal_rate")
                if rate + "_mean" in names}
    learners = [g for g in groups if g not in expert_groups]

    def agrees(group, expert_group):
        """Whether the expert GROUP reads was swept to EXPERT_GROUP's values: the learners of
        dribble.robot=humanoid read the humanoid's expert, with dribble.expert_robot=other the
        RoboSapien's."""
        values = dict(plot_style.group_parts(group)[1])
        if values.get("dribble.expert_robot") == "other" and "dribble.robot" in values:
            values["dribble.robot"] = {"humanoid": "robosapien",
                                       "robosapien": "humanoid"}.get(values["dribble.robot"])
        return all(values.get(k, v) == v for k, v in plot_style.group_parts(expert_group)[1])

    def expert_of(group):
        """The expert group a learner reads: its dribble.expert (or the run's one expert when that
        is not swept) among the experts whose swept values agree with its own; None if not one."""
        wanted = key_value(group, "dribble.expert")
        found = [e for e in expert_groups
                 if (wanted is None or plot_style.group_parts(e)[0] == wanted) and agrees(group, e)]
        return found[0] if len(found) == 1 else None

    # One panel per expert a learner reads, with the learners that read it and those that read
    # none (scratch) of the same swept values as the baseline. The experts' training curves get
    # their own panel.
    readers = [g for g in learners if plot_style.group_parts(g)[0] != "scratch"]
    panels = list(dict.fromkeys(expert_of(g) for g in readers))
    if not panels and learners:
        panels = [None]
    trained_experts = [g for g in groups if g in expert_groups]
    count = len(panels) + (1 if trained_experts else 0)
    fig, axes = plt.subplots(1, count, figsize=(5.2 * count, 4.6), squeeze=False, sharey=True)
    axes = list(axes[0])

    def draw(ax, members, drop):
        for k, group in enumerate(members):
            rows = [r for r in curve if text(r["group"]) == group]
            x = [r["episode_end"] for r in rows]
            mean = [r["goal_rate_mean"] for r in rows]
            # Bootstrap bounds; a single seed has none (NaN), then the band is the line itself.
            lo = [m if lo != lo else lo for m, lo in zip(mean, (r["goal_rate_mean_lo"] for r in rows))]
            hi = [m if hi != hi else hi for m, hi in zip(mean, (r["goal_rate_mean_hi"] for r in rows))]
            (line,) = ax.plot(x, mean, label=short_label(group, drop), linewidth=1.3, **plot_style.line_style(k))
            ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.12, linewidth=0)
        ax.set_xlabel("training episodes (count)")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)

    def legend_below(ax):
        """The panel's legend under it: two columns while its labels fit half a panel, else one
        (two columns of long labels ran into the next panel's legend)."""
        labels = ax.get_legend_handles_labels()[1]
        ncol = 2 if max((len(label) for label in labels), default=0) <= 40 else 1
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=ncol, frameon=False)

    for ax, panel in zip(axes, panels):
        members = [g for g in learners
                   if (expert_of(g) == panel if g in readers else panel is None or agrees(g, panel))]
        draw(ax, members, ("dribble.expert",))
        key = panel if panel in expert_rates else None
        lines = (("goal_rate", "--", "black", "expert's own play"),
                 ("qhat_goal_rate", ":", "black", "its Qhat, greedy"),
                 ("random_goal_rate", "-.", "grey", "uniform play"))
        for rate_name, style, colour, what in lines if key is not None else ():
            if rate_name not in expert_rates[key]:
                continue
            rate, lo, hi = expert_rates[key][rate_name]
            if rate != rate:
                continue
            interval = "" if lo != lo else f" [{lo:.2f}, {hi:.2f}]"
            ax.axhline(rate, linestyle=style, color=colour, linewidth=1,
                       label=f"{short_label(key, ())}: {what} ({rate:.2f}{interval})")
        expert = short_label(panel, ()) if panel is not None else None
        ax.set_title(f"learners, expert: {expert}" if expert else "learners", fontsize=10)
        legend_below(ax)
    if trained_experts:
        ax = axes[-1]
        draw(ax, trained_experts, ())
        ax.set_title("experts' own training", fontsize=10)
        legend_below(ax)
    axes[0].set_ylabel("goal rate per block (goals per episode)")
    fig.suptitle(f"dribble: learning curves, mean and 95% bootstrap interval over {seeds} seeds", fontsize=11)
    out = args.out or os.path.join(args.dir, "dribble_curves.png")
    for written in plot_style.save(fig, out):
        print(written)


if __name__ == "__main__":
    main()
