#!/usr/bin/env python3
"""Snowpile against LAMMPS over seeds, from one or more draws (CSV files with
seed, snowpile_angle_deg and lammps_angle_deg columns: seed_study.sh's or
snowpile_draw.sh's). For each draw, and for each seed's mean over all the draws
given, prints both codes' means and spreads, the mean difference, its standard
error, its 95% interval (normal and by bootstrap), the piles above 35 degrees and
in how many seeds snowpile's pile is the steeper.
    tests/bench/lammps/draw_stats.py study.csv draw10.csv draw40.csv
"""
import csv
import math
import random
import statistics as st
import sys


def read(path):
    rows = csv.DictReader(line for line in open(path) if not line.startswith("#"))
    return {int(r["seed"]): (float(r["snowpile_angle_deg"]), float(r["lammps_angle_deg"])) for r in rows}


def report(name, snowpile, lammps):
    seeds = sorted(snowpile)
    diff = [snowpile[s] - lammps[s] for s in seeds]
    mean, se = st.mean(diff), st.stdev(diff) / math.sqrt(len(diff))
    random.seed(1)
    boot = sorted(st.mean(random.choices(diff, k=len(diff))) for _ in range(4000))
    angles = [snowpile[s] for s in seeds]
    peer = [lammps[s] for s in seeds]
    print(f"{name}: {len(seeds)} seeds, snowpile {st.mean(angles):.2f} +- {st.stdev(angles):.1f} deg "
          f"(median {st.median(angles):.1f}, {sum(a > 35 for a in angles)} above 35), "
          f"LAMMPS {st.mean(peer):.2f} +- {st.stdev(peer):.1f}, "
          f"snowpile - LAMMPS {mean:+.2f} +- {se:.2f} (standard error), 95% {mean - 1.96 * se:+.2f} to "
          f"{mean + 1.96 * se:+.2f}, bootstrap {boot[100]:+.2f} to {boot[3899]:+.2f}, "
          f"snowpile higher in {sum(x > 0 for x in diff)} of {len(diff)}")


draws = [read(path) for path in sys.argv[1:]]
lammps = {s: v[1] for d in draws for s, v in d.items()}
for path, d in zip(sys.argv[1:], draws):
    report(path, {s: v[0] for s, v in d.items()}, lammps)
if len(draws) > 1:
    common = set.intersection(*(set(d) for d in draws))
    report("each seed's mean over the draws", {s: st.mean(d[s][0] for d in draws) for s in common}, lammps)
