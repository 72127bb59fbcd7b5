#!/usr/bin/python3
"""Selects the difficulty scale of a sensor profile from a calibration sweep of the Uniform head
agent, and writes the calibrated profile.

The sweep (configs/calibration/robot2012_sweep.ini) runs only the Uniform agent of the head task
over humanoid.difficulty_scale with the profile's nominal effect magnitudes. The Uniform agent
looks at a uniformly chosen object, so its Table 2 row measures the robot's perception, not a
policy: it is the only row of seed 000's Table 2 used here (10 of 15 positions with R > 0.8
within 4 actions; mean R > 0.8 only after about 18 actions). The RL, Motivated and Combined rows
are never read.

The chosen scale s minimises ((cases - 10) / 1.5)^2 + ((actions - 18) / 3)^2 over the swept levels,
refined by linear interpolation of both figures between the levels next to the best one. The
profile written holds every key of the nominal file at default + s (nominal - default) (clamped
to the key's range, as headstart's difficulty_scale does), today's defaults read from
`headstart run --help`, so that the profile is robot2012 at difficulty_scale = 1 and today's
camera at 0; the calibration table follows as comments.

usage: tools/calibrate_profile.py SWEEP_RUN_DIR --nominal NOMINAL.ini --out PROFILE.ini [--headstart BIN]

Bad input (a missing, damaged or unreadable run, nominal file or executable, a nominal file
whose values are not the ones the sweep ran with, an --out that cannot be written) is one message
and exit code 2, as for the plot tools and the farm's own commands; then
nothing is written.
"""
import subprocess
import argparse
import os
import re
import shutil
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import plot_style  # noqa: E402  (its fail(): one message, exit code 2)
from plot_style import fail  # noqa: E402

# The build of the source tree this script belongs to, wherever it is started from.
DEFAULT_HEADSTART = os.path.join(HERE, os.pardir, "build", "release", "src", "app", "headstart")

PAPER_CASES = 10.0
PAPER_ACTIONS = 18.0
CASES_SCALE = 1.5
ACTIONS_SCALE = 3.0
KEY = "humanoid.difficulty_scale"


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def loss(cases, actions):
    return ((cases - PAPER_CASES) / CASES_SCALE) ** 2 + ((actions - PAPER_ACTIONS) / ACTIONS_SCALE) ** 2


COLUMNS = ("group", "cases_r08_within4_mean", "cases_r08_within4_ci95", "actions_to_mean_r08_mean",
           "actions_to_mean_r08_ci95", "seeds_reached")


def read_levels(run_dir):
    path = os.path.join(run_dir, "results.h5")
    with plot_style.open_results(run_dir) as f:
        if "summary/head_table2" not in f:
            fail(f"{path}: no /summary/head_table2 (was the head task enabled?)")
        table = f["summary/head_table2"][()]
        seeds = int(f.attrs.get("seeds", 0))
        config = text(f.attrs.get("config", ""))
    missing = [c for c in COLUMNS if c not in (table.dtype.names or ())]
    if missing:
        fail(f"{path}: /summary/head_table2 has no column {', '.join(missing)} "
             "(written by another version of headstart?)")
    levels = []
    for row in table:
        group = text(row["group"])
        agent = group.split(" ")[0]
        if agent != "uniform":
            continue  # only the Uniform row calibrates; other agents are never read
        match = re.search(re.escape(KEY) + r"=([0-9.eE+-]+)", group)
        if not match:
            fail(f"{path}: group '{group}' has no {KEY} sweep value")
        try:
            scale = float(match.group(1))
        except ValueError:
            fail(f"{path}: group '{group}': {KEY}={match.group(1)} is not a number")
        levels.append((scale, float(row["cases_r08_within4_mean"]),
                       float(row["cases_r08_within4_ci95"]), float(row["actions_to_mean_r08_mean"]),
                       float(row["actions_to_mean_r08_ci95"]), int(row["seeds_reached"])))
    if len(levels) < 2:
        fail(f"{path}: need at least two swept levels of the Uniform agent, found {len(levels)}")
    levels.sort()
    return levels, seeds, config


def run_values(config_text):
    """section.key -> value text of a run's resolved config (the INI text results.h5 stores)."""
    values, section = {}, None
    for line in config_text.splitlines():
        header = re.match(r"^\[(\w+)\]", line)
        if header:
            section = header.group(1)
            continue
        item = re.match(r"^(\w+)\s*=\s*(.*?)\s*$", line)
        if item and section:
            values[f"{section}.{item.group(1)}"] = item.group(2)
    return values


def choose(levels):
    scales = np.array([l[0] for l in levels])
    cases = np.array([l[1] for l in levels])
    actions = np.array([l[3] for l in levels])
    best = int(np.argmin([loss(c, a) for c, a in zip(cases, actions)]))
    # Refine between the best level and its better neighbour on a fine grid of interpolated figures.
    lo, hi = max(0, best - 1), min(len(levels) - 1, best + 1)
    grid = np.linspace(scales[lo], scales[hi], 201)
    fine_cases = np.interp(grid, scales, cases)
    fine_actions = np.interp(grid, scales, actions)
    fine = [loss(c, a) for c, a in zip(fine_cases, fine_actions)]
    k = int(np.argmin(fine))
    return float(np.round(grid[k], 3)), float(fine_cases[k]), float(fine_actions[k])


def read_defaults(executable):
    """Every double key's default and range from `headstart run --help`."""
    try:
        help_text = subprocess.run([executable, "run", "--help"], check=True, capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError) as error:
        fail(f"--headstart {executable}: cannot read the config help ({error})")
    defaults = {}
    for match in re.finditer(r"^  (\S+) \(double, default ([^,)]+)(?:, unit [^,)]+)?(?:, range (\S+) \.\. ([^,)]+))?",
                             help_text, flags=re.M):
        low = float(match.group(3)) if match.group(3) else -float("inf")
        high = float(match.group(4)) if match.group(4) else float("inf")
        defaults[match.group(1)] = (float(match.group(2)), low, high)
    if not defaults:
        fail(f"--headstart {executable}: its 'run --help' lists no config keys (give the headstart executable)")
    return defaults


def find_headstart(given):
    """The executable to ask for today's defaults: --headstart, else this tree's release build,
    else headstart on PATH."""
    if given is not None:
        found = shutil.which(given)  # a path, or a name on PATH
        if found is None:
            fail(f"--headstart {given}: not an executable file (nor a command on PATH)")
        return found
    if os.path.isfile(DEFAULT_HEADSTART) and os.access(DEFAULT_HEADSTART, os.X_OK):
        return os.path.normpath(DEFAULT_HEADSTART)
    on_path = shutil.which("headstart")
    if on_path is None:
        fail(f"no headstart executable: neither {os.path.normpath(DEFAULT_HEADSTART)} (build the release "
             "preset) nor headstart on PATH; give --headstart BIN")
    return on_path


def read_nominal(path):
    """The nominal profile's lines, or fail() naming --nominal and what is wrong."""
    if os.path.isdir(path):
        fail(f"--nominal {path}: is a folder (give the nominal profile, an .ini file)")
    try:
        with open(path, encoding="utf-8") as f:
            content = f.read()
    except FileNotFoundError:
        fail(f"--nominal {path}: no such file")
    except UnicodeDecodeError:
        fail(f"--nominal {path}: not a text file (give the nominal profile, an .ini file)")
    except OSError as error:
        fail(f"--nominal {path}: cannot read ({error.strerror or error})")
    if "\0" in content:
        fail(f"--nominal {path}: not a text file (give the nominal profile, an .ini file)")
    return content.splitlines()


def check_out(path):
    """Refuses an --out that cannot be written before anything is computed."""
    if os.path.isdir(path):
        fail(f"--out {path}: is a folder (give the profile file to write)")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        fail(f"--out {path}: no such folder {folder}")


def main():
    parser = argparse.ArgumentParser(description="Calibrate a sensor profile against the Uniform agent's Table 2 row.")
    parser.add_argument("run_dir", help="folder of the finished calibration sweep (holds results.h5)")
    parser.add_argument("--nominal", required=True, help="profile with the nominal effect magnitudes")
    parser.add_argument("--out", required=True, help="calibrated profile to write")
    parser.add_argument("--headstart",
                        help="the executable whose --help gives today's defaults (default: the release "
                             "build of this source tree, else headstart on PATH)")
    args = parser.parse_args()
    nominal = read_nominal(args.nominal)
    check_out(args.out)
    headstart = find_headstart(args.headstart)
    levels, seeds, run_config = read_levels(args.run_dir)
    swept = run_values(run_config)
    scale, cases, actions = choose(levels)
    lines = [
        "# Calibration (tools/calibrate_profile.py, only the Uniform agent's Table 2 row of seed 000:",
        f"# {PAPER_CASES:g} of 15 positions within 4 actions, mean R > 0.8 after about {PAPER_ACTIONS:g} actions).",
        f"# Sweep: the run of configs/calibration/robot2012_sweep.ini, {seeds} seeds per level.",
        "#   scale   cases within 4 (of 15)   actions to mean R > 0.8   seeds reaching it   loss",
    ]
    for s, c, cci, a, aci, reached in levels:
        lines.append(f"#   {s:5.2f}   {c:5.2f} +- {cci:4.2f}            {a:5.2f} +- {aci:4.2f}             "
                     f"{reached:3d}                 {loss(c, a):6.2f}")
    lines.append(f"# Chosen scale {scale:g} (interpolated: cases {cases:.2f}, actions {actions:.2f}).")
    defaults = read_defaults(headstart)
    body, section = [], None
    for number, line in enumerate(nominal, 1):
        header = re.match(r"^\[(\w+)\]", line)
        if header:
            section = header.group(1)
        item = re.match(r"^(\w+)\s*=\s*(\S+)\s*$", line)
        if item and section:
            key = f"{section}.{item.group(1)}"
            if item.group(1) == "difficulty_scale":
                continue  # the profile is its own scale 1
            if key not in defaults:
                fail(f"--nominal {args.nominal}: line {number}: {key} is not a double key of {headstart}")
            try:
                nominal_value = float(item.group(2))
            except ValueError:
                fail(f"--nominal {args.nominal}: line {number}: {key} = {item.group(2)} is not a number")
            # The sweep measured default + s (nominal - default) of the profile it ran with: a
            # profile scaled from another nominal file would not be the one measured.
            try:
                ran = float(swept[key])
            except (KeyError, ValueError):
                ran = None
            if ran is None or abs(ran - nominal_value) > 1e-9 * max(1.0, abs(nominal_value)):
                fail(f"--nominal {args.nominal}: line {number}: {key} = {item.group(2)}, but the sweep in "
                     f"{args.run_dir} ran {key} = {swept.get(key, '(not set)')}: give the nominal file "
                     "the sweep was run with")
            base, low, high = defaults[key]
            value = min(max(base + scale * (nominal_value - base), low), high)
            line = f"{item.group(1)} = {value:.4g}"
        body.append(line)
    # The nominal file's opening comment describes the nominal file; the profile gets its own.
    while body and body[0].startswith("#"):
        body.pop(0)
    header = [f"# Sensor profile written by tools/calibrate_profile.py from {os.path.basename(args.nominal)}:",
              f"# every key at default + {scale:g} x (nominal - default). The comments beside the keys give",
              "# the sources of the nominal sizes. Add this file after any config; difficulty_scale = 0",
              "# gives today's camera again."]
    try:
        with open(args.out, "w") as f:
            f.write("\n".join(header + body).rstrip("\n") + "\n\n" + "\n".join(lines) + "\n")
    except OSError as error:
        fail(f"--out {args.out}: cannot write ({error.strerror or error})")
    print("\n".join(lines))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
