#!/usr/bin/env python3
"""Side view of a pile from a snowpile .vtp or CSV: python3 tools/plot_pile.py FILE OUT.png

Needs Debian's python3-matplotlib (not installed by deploy/setup.sh: CI does not plot).
"""
import re
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.collections import PatchCollection
from matplotlib.patches import Circle


def read(path):
    text = open(path).read()
    if path.endswith(".vtp"):
        def array(name):
            m = re.search(r'Name="%s"[^>]*>(.*?)</DataArray>' % name, text, re.S)
            return [float(v) for v in m.group(1).split()]
        p = array("Points")
        return [(p[3 * i], p[3 * i + 1], p[3 * i + 2], r) for i, r in enumerate(array("radius"))]
    rows = [l.split(",") for l in text.splitlines()[1:] if l.strip()]
    return [tuple(float(v) for v in row[:4]) for row in rows]


def main():
    spheres = read(sys.argv[1])
    fig, ax = plt.subplots(figsize=(8, 5))
    # A thin slice through the axis, so the flanks show.
    cut = [s for s in spheres if abs(s[1]) < 1.5e-3]
    patches = [Circle((s[0] * 1e3, s[2] * 1e3), s[3] * 1e3) for s in cut]
    col = PatchCollection(patches, cmap="viridis", alpha=0.9)
    col.set_array([s[3] * 1e6 for s in cut])
    ax.add_collection(col)
    fig.colorbar(col, ax=ax, label="radius (um)")
    ax.set_xlim(min(s[0] for s in spheres) * 1e3 - 1, max(s[0] for s in spheres) * 1e3 + 1)
    ax.set_ylim(-1, max(s[2] for s in spheres) * 1e3 + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_title("%s: |y| < 1.5 mm slice, %d spheres" % (sys.argv[1], len(spheres)))
    fig.savefig(sys.argv[2], dpi=110, bbox_inches="tight")


if __name__ == "__main__":
    main()
