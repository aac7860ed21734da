#!/usr/bin/env python3
"""Side view of a pile from a snowpile .vtp or CSV:

    python3 tools/plot_pile.py FILE OUT.png [FILE2 OUT2 ...]

Particles coloured by radius; from a .vtp, frozen ones (section 3.5.2) grey, as in the
thesis's fig. 3.10. Needs Debian's python3-matplotlib (not installed by deploy/setup.sh:
CI does not plot).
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
        frozen = array("frozen") if 'Name="frozen"' in text else None
        return [(p[3 * i], p[3 * i + 1], p[3 * i + 2], r, bool(frozen and frozen[i]))
                for i, r in enumerate(array("radius"))]
    rows = [l.split(",") for l in text.splitlines()[1:] if l.strip()]
    return [tuple(float(v) for v in row[:4]) + (False,) for row in rows]


def discs(spheres, **style):
    """The spheres as circles in the x-z plane, in mm."""
    return PatchCollection([Circle((s[0] * 1e3, s[2] * 1e3), s[3] * 1e3) for s in spheres], **style)


def plot(path, out):
    spheres = read(path)
    fig, ax = plt.subplots(figsize=(8, 5))
    # A thin slice through the axis, so the flanks show.
    cut = [s for s in spheres if abs(s[1]) < 1.5e-3]
    moving = [s for s in cut if not s[4]]
    frozen = [s for s in cut if s[4]]
    col = discs(moving, cmap="viridis", alpha=0.9)
    col.set_array([s[3] * 1e6 for s in moving])
    ax.add_collection(col)
    fig.colorbar(col, ax=ax, label="radius (um)")
    if frozen:
        ax.add_collection(discs(frozen, facecolor="0.55", edgecolor="0.35", linewidth=0.3))
    ax.set_xlim(min(s[0] for s in spheres) * 1e3 - 1, max(s[0] for s in spheres) * 1e3 + 1)
    ax.set_ylim(-1, max(s[2] for s in spheres) * 1e3 + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("z (mm)")
    title = "%s: |y| < 1.5 mm slice, %d spheres" % (path, len(spheres))
    if any(s[4] for s in spheres):
        title += ", %d frozen (grey)" % sum(s[4] for s in spheres)
    ax.set_title(title, fontsize=9)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    if len(sys.argv) < 3 or len(sys.argv) % 2 == 0:
        sys.exit(__doc__)
    for i in range(1, len(sys.argv), 2):
        plot(sys.argv[i], sys.argv[i + 1])
