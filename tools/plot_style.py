#!/usr/bin/env python3
"""Shared look of the plot tools: a colour-blind-safe palette (Okabe and Ito, 2008) with a marker
and a line style per line, so lines stay apart in grey print too, and PNG (200 dpi) plus PDF output;
and their handling of bad input: one message and exit code 2, as the farm's own commands."""

import os
import re
import sys

# Okabe-Ito: distinguishable under the common colour-vision deficiencies.
PALETTE = ["#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#F0E442", "#000000"]
MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*"]
LINESTYLES = ["-", "--", "-.", ":"]


def line_style(k):
    """Colour, marker and line style of the k-th line (no two of the first 32 alike)."""
    return dict(color=PALETTE[k % len(PALETTE)], marker=MARKERS[k % len(MARKERS)],
                linestyle=LINESTYLES[(k // len(PALETTE)) % len(LINESTYLES)], markersize=4)


# A swept key in a group label: a dotted config key at the start of a word, followed by "=".
_GROUP_KEY = re.compile(r"(?:^| )([A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z0-9_]+)+)=")


def group_parts(label):
    """A summary row's group label "agent key=value key=value ..." as (agent, [(key, value)]),
    as `headstart report` reads it: a value runs up to the next " key=", so values may hold
    spaces ("-180, -60, 60, 180", "robosapien 1.5 -1 180 1")."""
    agent, _, rest = label.partition(" ")
    rest = " " + rest if rest else ""
    keys = list(_GROUP_KEY.finditer(rest))
    values = []
    for k, match in enumerate(keys):
        end = keys[k + 1].start() if k + 1 < len(keys) else len(rest)
        values.append((match.group(1), rest[match.end():end]))
    return agent, values


def fail(message):
    """Bad input: MESSAGE on stderr, exit code 2."""
    print(f"{os.path.basename(sys.argv[0])}: error: {message}", file=sys.stderr)
    sys.exit(2)


def check_results_file(path):
    """The checks `headstart report` makes of a results file (its checksum: a damaged or truncated
    file; /jobs; format_version), by the farm's own code in the headstart module: this checkout's
    build, else an installed one. fail() with report's message when one fails; a warning on stderr
    when there is no module (the file is then read unchecked)."""
    # This checkout's build first (the tools belong to it; an older installed module would refuse
    # a newer format), else an installed one.
    build = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir,
                                          "build", "release", "python"))
    if os.path.isdir(os.path.join(build, "headstart")) and build not in sys.path:
        sys.path.insert(0, build)
    try:
        from headstart import _headstart
    except ImportError as error:
        print(f"{os.path.basename(sys.argv[0])}: warning: {path}: checksum not verified "
              f"(no headstart Python module: {error})", file=sys.stderr)
        return
    try:
        _headstart.check_results_file(path)
    except ValueError as error:
        fail(str(error))


def open_results(run_dir):
    """RUN_DIR/results.h5 checked as `headstart report` checks it, then opened read-only with
    h5py, or fail() naming what is wrong."""
    import h5py  # here, so that the palette needs no HDF5

    path = os.path.join(run_dir, "results.h5")
    if not os.path.isfile(path):
        fail(f"{path}: no such file (give the folder of a finished run)")
    check_results_file(path)
    try:
        return h5py.File(path, "r")
    except OSError as error:
        fail(f"{path}: not a readable HDF5 results file ({error})")


def summary_table(f, path, name, columns, hint):
    """/summary/NAME of the open results file F (at PATH) as a numpy table, or fail() naming what
    is missing: the dataset (HINT says which run makes it) or one of COLUMNS the tool reads."""
    if f"summary/{name}" not in f:
        fail(f"{path}: no /summary/{name} ({hint})")
    table = f[f"summary/{name}"][()]
    have = table.dtype.names or ()
    missing = [c for c in columns if c not in have]
    if missing:
        fail(f"{path}: /summary/{name} has no column {', '.join(missing)} "
             "(not a table headstart wrote, or from another version)")
    return table


def check_png(out):
    """fail() unless OUT (None: the tool's default) names a .png file: fig.svg wrote fig.png and
    fig.pdf without a word, and a folder (DIR/) wrote DIR/.png. Called before any work, and again
    by save()."""
    if out is None:
        return
    if out.endswith(os.sep) or os.path.isdir(out) or not os.path.basename(os.path.splitext(out)[0]):
        fail(f"--out {out}: give a file name ending in .png, not a folder")
    if os.path.splitext(out)[1].lower() not in (".png", ""):
        fail(f"--out {out}: give a .png (a .pdf of the same name is written beside it)")


def save(fig, out):
    """Writes OUT (a .png, 200 dpi) and the same name with .pdf; returns both paths."""
    check_png(out)
    stem, _ = os.path.splitext(out)
    png, pdf = stem + ".png", stem + ".pdf"
    try:
        fig.savefig(png, dpi=200, bbox_inches="tight")
        fig.savefig(pdf, bbox_inches="tight")
    except OSError as error:
        fail(f"--out {out}: cannot write ({error.strerror or error})")
    return png, pdf
