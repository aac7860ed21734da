#!/usr/bin/env python3
"""What the whole thesis run (tests/bench/thesis_full.sh) has cost so far, what it
will cost to its end, and a plot of its cost as the pile grows, read from the
run's progress.log (a line a minute: unix time, state, simulated time, particles,
the pile's height, the daemon's CPU seconds, the machine's busy CPU seconds, the
daemon's pid).

    tests/bench/thesis_run.py DIR/progress.log [--end-s 1.5] [--plot FILE.svg]

The cost is the daemon's CPU seconds a simulated millisecond, over spans of about
ten minutes of one daemon. It is only read from the quiet spans, where the daemon
held both cores: while other work holds one, a step's two threads wait for each
other (the one that is ahead spins at the barrier), so a busy span's CPU seconds
overstate the work. The rest of the run is projected from the quiet spans of the
last --fit-span-s of simulated time, two ways: the cost held at the median of the
latest three quiet spans, and a straight line fitted to those spans and carried on
to the end. Neighbouring quiet spans of about the same state read up to ±20% apart
(the machine's spells), so the two figures span a likely range, not bounds."""
import argparse
import html
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from speed_vs_error import round_ticks  # noqa: E402

# A line more than this after the one before: the machine was paused or the logger
# stopped, and that stretch is not counted as the run's.
GAP_S = 120.0
SPAN_LINES = 10
QUIET_SHARE = 1.9


def read_log(path):
    """Each usable line as a dict: t (unix s), state, sim (s), particles, height (the
    pile's, m; None in logs before the forty-third round), cpu (the daemon's CPU s),
    busy (the machine's busy CPU s, None in the first logs), pid."""
    rows = []
    with open(path) as handle:
        lines = handle.read().splitlines()
    for line in lines:
        f = line.split()
        fields = dict(x.split("=", 1) for x in f if "=" in x)
        pid, cpu = fields.get("pid", ""), fields.get("cpu", "NA")
        if not pid or cpu == "NA" or len(f) < 4 or f[2] == "None":
            continue
        rows.append({"t": float(f[0]), "state": f[1], "sim": float(f[2]), "particles": int(f[3]),
                     "height": float(fields["height"]) if "height" in fields else None, "cpu": float(cpu),
                     "busy": float(fields["busy"]) if "busy" in fields else None, "pid": pid})
    return rows


def daemons(rows):
    """One segment per daemon (a restart is a new pid): its wall time, CPU time, how
    far it got, the gaps left out and what other work took on the machine meanwhile."""
    segments = {}
    for r in rows:
        s = segments.setdefault(r["pid"], {"wall": 0.0, "t": r["t"], "cpu": r["cpu"], "sim": r["sim"], "gaps": 0,
                                           "other": 0.0, "busy": r["busy"]})
        if r["t"] - s["t"] <= GAP_S:
            s["wall"] += r["t"] - s["t"]
            if r["busy"] is not None and s["busy"] is not None:
                s["other"] += max(0.0, (r["busy"] - s["busy"]) - (r["cpu"] - s["cpu"]))
        else:
            s["gaps"] += 1
        s.update(t=r["t"], cpu=r["cpu"], sim=r["sim"], busy=r["busy"])
    return segments


def spans(rows, lines=SPAN_LINES):
    """Consecutive stretches of one daemon, `lines` log lines long, without a gap:
    the simulated time they cover and its middle, the particles at their end, the
    daemon's CPU seconds a simulated millisecond and its CPU share (cores held)."""
    out = []
    start = prev = None
    count = 0
    for r in rows:
        if start is None or r["pid"] != start["pid"] or r["t"] - prev["t"] > GAP_S or r["sim"] < prev["sim"]:
            start = prev = r
            count = 0
            continue
        prev = r
        count += 1
        if count >= lines and r["sim"] > start["sim"]:
            d_cpu, d_wall = r["cpu"] - start["cpu"], r["t"] - start["t"]
            out.append({"sim0": start["sim"], "sim1": r["sim"], "mid": (start["sim"] + r["sim"]) / 2,
                        "particles": r["particles"],
                        "cpu_s_per_ms": d_cpu / ((r["sim"] - start["sim"]) * 1000.0), "share": d_cpu / d_wall})
            start = r
            count = 0
    return out


def project(span_list, now_s, end_s, fit_span_s=0.3):
    """The CPU seconds left from now_s to end_s: held at the median cost of the latest
    three quiet spans, and along the line fitted to the quiet spans of the last fit_span_s (the integral
    of a + b t from now_s to end_s). None when no quiet span is that recent."""
    quiet = [s for s in span_list if s["share"] >= QUIET_SHARE and s["mid"] >= now_s - fit_span_s]
    if not quiet:
        return None
    left_ms = max(0.0, end_s - now_s) * 1000.0
    held = statistics.median_low(s["cpu_s_per_ms"] for s in quiet[-3:])
    a, b = held, 0.0
    if len(quiet) > 1:
        b, a = statistics.linear_regression([s["mid"] for s in quiet], [s["cpu_s_per_ms"] for s in quiet])
    # The line's cost a millisecond at t is a + b t; over [now, end] its mean is at the midpoint.
    return {"spans": len(quiet), "held_cpu_s_per_ms": held, "a": a, "b": b, "now_s": now_s,
            "held_cpu_s": left_ms * held, "line_cpu_s": left_ms * (a + b * (now_s + end_s) / 2)}


def finished(rows, end_s):
    """Whether the log's last line is at the run's stop, end_s or an earlier one (a pile
    that stopped growing, or a column stopped at the hopper by repose.stop.stop_at_hopper):
    nothing is left to project."""
    return rows[-1]["state"] == "SUCCEEDED" or rows[-1]["sim"] >= end_s


def summary_lines(rows, end_s, fit_span_s):
    segments = daemons(rows)
    wall = sum(s["wall"] for s in segments.values())
    cpu = sum(s["cpu"] for s in segments.values())
    other = sum(s["other"] for s in segments.values())
    out = []
    for pid, s in segments.items():
        gaps = f", {s['gaps']} gaps over two minutes left out" if s["gaps"] else ""
        out.append(f"daemon {pid}: {s['wall'] / 3600:.2f} h of wall time to {s['sim']:.4f} s simulated, "
                   f"{s['cpu'] / 3600:.2f} CPU h{gaps}")
    out.append(f"all: {wall / 3600:.2f} h of wall time (logged a minute apart: each daemon adds up to a minute), "
               f"{cpu / 3600:.2f} CPU h; half the CPU time: {cpu / 7200:.2f} h")
    # Each second another process held a core, one of the run's two threads waited (the
    # other spins at the next barrier), so the run alone would have taken about that much less.
    out.append(f"other work on the machine meanwhile: {other / 3600:.2f} CPU h; "
               f"the run alone: between {max(wall - other, 0.0) / 3600:.2f} and {wall / 3600:.2f} h")
    now = rows[-1]
    if now["height"] is not None:
        out.append(f"pile: {now['height'] * 1e3:.2f} mm high at {now['sim']:.4f} s (the hopper stands at the fall height)")
    if finished(rows, end_s):
        return out
    p = project(spans(rows), now["sim"], end_s, fit_span_s)
    if p is None:
        out.append(f"cost: no quiet span (the daemon on both cores) in the last {fit_span_s} s simulated, no projection")
        return out
    out.append(f"cost: {p['held_cpu_s_per_ms']:.1f} CPU s a simulated ms, the median of the latest three quiet spans "
               f"({now['particles']} particles at {now['sim']:.4f} s); {p['spans']} quiet spans of the last "
               f"{fit_span_s} s fit {p['a']:.1f} + {p['b']:.1f}·t CPU s a ms")
    lo, hi = sorted((p["held_cpu_s"] / 7200, p["line_cpu_s"] / 7200))
    out.append(f"to {end_s} s: {lo:.1f}-{hi:.1f} h more of two threads (the cost held, the line carried on), "
               f"{cpu / 7200 + lo:.1f}-{cpu / 7200 + hi:.1f} h in all")
    return out


# What the plot calls a run unless --title says otherwise (a run with --set).
DEFAULT_PLOT_TITLE = "The whole thesis preset"


def write_plot(rows, end_s, fit_span_s, path, title=DEFAULT_PLOT_TITLE):
    """An SVG of the cost a simulated ms against simulated time: quiet spans as blue
    points, busy ones grey, the line fitted to the latest quiet spans dashed to end_s,
    the particles present on a second axis. A finished run (its last line at end_s)
    has nothing left to project, so nothing is dashed."""
    span_list = spans(rows)
    done = finished(rows, end_s)
    p = None if done else project(span_list, rows[-1]["sim"], end_s, fit_span_s)
    width, height, left, right, top, bottom = 760, 420, 64, 72, 40, 48
    pw, ph = width - left - right, height - top - bottom
    y_hi = max([s["cpu_s_per_ms"] for s in span_list if s["share"] >= QUIET_SHARE] +
               ([p["a"] + p["b"] * end_s] if p else []))
    y1 = 1.08 * y_hi
    n1 = 1.08 * max(r["particles"] for r in rows)
    sx = lambda x: left + x / end_s * pw
    sy = lambda y: top + ph - min(y, y1) / y1 * ph
    sn = lambda n: top + ph - n / n1 * ph
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="12">',
           f'<rect width="{width}" height="{height}" fill="white"/>',
           f'<text x="{left}" y="22" font-size="14">{html.escape(title)} (two threads): CPU seconds a '
           f'simulated millisecond as the pile grows</text>']
    for t in round_ticks(0.0, y1):
        out.append(f'<line x1="{left}" x2="{left + pw}" y1="{sy(t):.1f}" y2="{sy(t):.1f}" stroke="#e1e4e8"/>')
        out.append(f'<text x="{left - 6}" y="{sy(t) + 4:.1f}" text-anchor="end">{t:g}</text>')
    for t in round_ticks(0.0, end_s):
        out.append(f'<line x1="{sx(t):.1f}" x2="{sx(t):.1f}" y1="{top}" y2="{top + ph}" stroke="#e1e4e8"/>')
        out.append(f'<text x="{sx(t):.1f}" y="{top + ph + 16}" text-anchor="middle">{t:g}</text>')
    for n in round_ticks(0.0, n1, 5):
        out.append(f'<text x="{left + pw + 6}" y="{sn(n) + 4:.1f}" fill="#9a6700">{n:g}</text>')
    out.append('<polyline fill="none" stroke="#d4a72c" stroke-width="1.5" points="' +
               " ".join(f"{sx(r['sim']):.1f},{sn(r['particles']):.1f}" for r in rows) + '"/>')
    for s in span_list:
        quiet = s["share"] >= QUIET_SHARE
        out.append(f'<circle cx="{sx(s["mid"]):.1f}" cy="{sy(s["cpu_s_per_ms"]):.1f}" r="{3 if quiet else 2.5}" '
                   f'fill="{"#0969da" if quiet else "#afb8c1"}"/>')
    if p:
        x0 = p["now_s"] - fit_span_s
        out.append(f'<line x1="{sx(x0):.1f}" x2="{sx(end_s):.1f}" y1="{sy(p["a"] + p["b"] * x0):.1f}" '
                   f'y2="{sy(p["a"] + p["b"] * end_s):.1f}" stroke="#cf222e" stroke-dasharray="5 3"/>')
        out.append(f'<line x1="{sx(p["now_s"]):.1f}" x2="{sx(end_s):.1f}" y1="{sy(p["held_cpu_s_per_ms"]):.1f}" '
                   f'y2="{sy(p["held_cpu_s_per_ms"]):.1f}" stroke="#0969da" stroke-dasharray="2 3"/>')
    out += [f'<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="#6a737d"/>',
            f'<text x="{left + pw / 2}" y="{height - 10}" text-anchor="middle">simulated time (s)</text>',
            f'<text x="16" y="{top + ph / 2}" text-anchor="middle" transform="rotate(-90 16 {top + ph / 2})">'
            f'daemon CPU s a simulated ms</text>',
            f'<text x="{width - 8}" y="{top + ph / 2}" text-anchor="middle" fill="#9a6700" '
            f'transform="rotate(90 {width - 8} {top + ph / 2})">particles present</text>',
            f'<text x="{left}" y="{top - 6}" font-size="11" fill="#57606a">blue: spans with the daemon on both '
            f'cores; grey: other work beside it' +
            ('; the run finished' if done else '; dashed: the rest projected (held, and the fitted line)') +
            '</text>',
            "</svg>"]
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log", help="the run's progress.log")
    ap.add_argument("--end-s", type=float, default=1.5, help="simulated time the run stops at (the thesis "
                    "preset's repose.stop.max_time_s, 1.5)")
    ap.add_argument("--fit-span-s", type=float, default=0.3, help="simulated time of the latest quiet spans "
                    "the projection fits (default 0.3)")
    ap.add_argument("--plot", metavar="FILE.svg", help="also draw the cost against simulated time")
    ap.add_argument("--title", default=DEFAULT_PLOT_TITLE, help="what the plot's title calls the run "
                    "(a run with --set, e.g. 'The thesis scene at the whole Rayleigh step')")
    args = ap.parse_args()
    if not args.end_s > 0 or not args.fit_span_s > 0:
        ap.error("--end-s and --fit-span-s must be > 0 seconds")
    try:
        rows = read_log(args.log)
    except OSError as e:
        print(f"thesis_run.py: {args.log}: {e.strerror} (the log is DIR/progress.log of tests/bench/thesis_full.sh DIR)",
              file=sys.stderr)
        return 2
    if not rows:
        print(f"thesis_run.py: {args.log}: no line with a daemon's CPU time and a simulated time", file=sys.stderr)
        return 2
    print("\n".join(summary_lines(rows, args.end_s, args.fit_span_s)))
    if args.plot:
        write_plot(rows, args.end_s, args.fit_span_s, args.plot, args.title)
    return 0


if __name__ == "__main__":
    sys.exit(main())
