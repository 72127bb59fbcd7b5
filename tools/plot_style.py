"""Shared look of the plot tools: a colour-blind-safe palette (Okabe and Ito, 2008) with a marker
and a line style per line, so lines stay apart in grey print too, and PNG (200 dpi) plus PDF output."""

import os

# Okabe-Ito: distinguishable under the common colour-vision deficiencies.
PALETTE = ["#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#F0E442", "#000000"]
MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*"]
LINESTYLES = ["-", "--", "-.", ":"]


def line_style(k):
    """Colour, marker and line style of the k-th line (no two of the first 32 alike)."""
    return dict(color=PALETTE[k % len(PALETTE)], marker=MARKERS[k % len(MARKERS)],
                linestyle=LINESTYLES[(k // len(PALETTE)) % len(LINESTYLES)], markersize=4)


def save(fig, out):
    """Writes OUT (a .png, 200 dpi) and the same name with .pdf; returns both paths."""
    stem, _ = os.path.splitext(out)
    png, pdf = stem + ".png", stem + ".pdf"
    fig.savefig(png, dpi=200, bbox_inches="tight")
    fig.savefig(pdf, bbox_inches="tight")
    return png, pdf
