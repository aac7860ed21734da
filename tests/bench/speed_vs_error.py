#!/usr/bin/env python3
"""Speed against error: runs a scene under a reference setting (several seeds, for
the noise) and under each shortcut, in this process's CLI (`snowpile run`), and
writes the table of CPU time (one thread a run), speed-up and the change of angle, pile mass and
bulk density against the seed-to-seed spread.

    tests/bench/speed_vs_error.py STUDY [--jobs 2] [--out docs/speed-vs-error-STUDY.md]
                                        [--plot docs/speed-vs-error-STUDY.svg] [--budget MD [--budget-base LABEL]]
    tests/bench/speed_vs_error.py STUDY --from-table docs/speed-vs-error-STUDY.md --plot docs/speed-vs-error-STUDY.svg

Studies: `stiffness` (the small validation pile at E/1000, E/100, E/10, with and
without the rolling rescale), `shortcuts` (the quick preset: freezing, drag,
step fraction, integrator), `integrator` (classic velocity Verlet against the
synchronized default at full stiffness on quick's scene), `timestep` (a fixed 0.3 and
0.4 of Rayleigh and EDEM's adaptive step against 0.2 there), `combined` (the step 0.4 of
Rayleigh with the drag off at full stiffness, and each alone), `drag` (the same rows,
five seeds each, for --budget: where each grain ended), `drag-refresh` (the drag's factor
held 16 steps against computed every step, at full stiffness, alone and with the 0.4
step), `large-step` (0.4, 0.5, 0.6, 0.8 and 1 of Rayleigh with the held drag against
that reference), `domain` (freezing for good:
anywhere, or outside EDEM's dynamic domain box, at full stiffness on quick's scene), `fidelity` (what
`quick` costs in angle against full stiffness on its own scene, and against the
thesis scene at its own stiffness), `hopper` (a column's pour ended where it reaches
the hopper, repose.stop.stop_at_hopper, against the whole pour) and `hopper-full-e`
(the same at full stiffness on quick's scene under a 10 mm fall).
Each run is one line of JSON in the --cache file, so a study can be stopped and
resumed. The plot is Δ angle against speed-up with the reference's seed spread as a
band; --from-table draws it from a table written before, without running anything.
--budget writes where the grains ended (created, removed past the platform's edge, in the
pile, elsewhere), each against the reference seed by seed (or against --budget-base's
configuration), and how many of them the hopper's corners drop past the platform."""
import argparse
import concurrent.futures
import html
import json
import math
import os
import statistics
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
CLI = os.path.join(os.environ.get("SNOWPILE_BUILD_DIR", os.path.join(ROOT, "build")), "client", "snowpile")

SMALL = ["--spec", os.path.join(ROOT, "tests", "bench", "small_pile.json")]
COLUMN = ["--spec", os.path.join(ROOT, "tests", "bench", "column_pile.json")]
QUICK = ["--preset", "quick"]
THESIS = ["--preset", "thesis"]
FULL_E = "repose.numerics.youngs_modulus_scale=1"
FALL_10_MM = "repose.fall_height_m=0.01"
CLASSIC_VERLET = "repose.contact.integrator=INTEGRATOR_VELOCITY_VERLET"
# The full-stiffness reference of the `integrator` and `fidelity` studies.
FULL_E_REFERENCE = ("quick scene, full E", [FULL_E])
# The spec's check asks for 10 steps in the fastest Hertz contact unless told
# otherwise. On quick's scene EDEM's 0.4 of Rayleigh leaves 7 at E/1000; at full E
# 0.6 leaves 9.4 and the whole step 5.7 (5.4 under the thesis's 0.77 m/s fall).
FIVE_STEPS_PER_CONTACT = "repose.numerics.min_steps_per_contact=5"


def rayleigh_step(fraction):
    """Sets for a step of `fraction` of Rayleigh's, past 0.2 (the check's 10 steps a contact lowered to 5)."""
    return [f"repose.numerics.time_step_fraction={fraction:g}", FIVE_STEPS_PER_CONTACT]


STEP_0_3 = rayleigh_step(0.3)
STEP_0_4 = rayleigh_step(0.4)
DRAG_OFF = "repose.drag=false"
# The drag's factor computed every step (as before the forty-seventh round) or held
# 16 steps (the default since).
DRAG_EVERY_STEP = "repose.numerics.drag_refresh_steps=1"
DRAG_HELD_16 = "repose.numerics.drag_refresh_steps=16"
ADAPTIVE_STEP = ["repose.numerics.adaptive_time_step_fraction=0.4", FIVE_STEPS_PER_CONTACT]
# Five seeds read the full-E pile's spread as 1.3 deg, ten as 2.5 (docs/performance.md,
# forty-fifth round): a row that places a shortcut against that spread needs ten.
TEN_SEEDS = list(range(1, 11))
# Rows that more than one study runs (`timestep`, `combined`, `drag`): one label, so
# one --cache file serves them all.
STEP_0_4_FULL_E = ("quick scene, full E, step 0.4 Rayleigh", [FULL_E, *STEP_0_4])
DRAG_OFF_FULL_E = ("quick scene, full E, drag off", [FULL_E, DRAG_OFF])
STEP_0_4_DRAG_OFF_FULL_E = ("quick scene, full E, step 0.4 Rayleigh + drag off", [FULL_E, *STEP_0_4, DRAG_OFF])
FIVE_SEEDS = TEN_SEEDS[:5]
# The reference of the drag-refresh and large-step studies: the drag's factor every
# step, the physics of every build before the forty-seventh round.
DRAG_EVERY_STEP_FULL_E = ("quick scene, full E, drag every step", [FULL_E, DRAG_EVERY_STEP])


def held_drag_at_step(fraction):
    """The row (label, sets) of full E at `fraction` of the Rayleigh step with the drag held 16 steps."""
    step = "whole Rayleigh step" if fraction == 1 else f"step {fraction:g} Rayleigh"
    return (f"quick scene, full E, {step}, drag held 16 steps", [FULL_E, *rayleigh_step(fraction), DRAG_HELD_16])


def domain_box_above(floor_m):
    """EDEM's dynamic domain box (fig. 3.10), as wide as the range allows, from floor_m
    up: none freezes inside it, none frozen outside it wakes."""
    return ["repose.freezing.domain_half_width_m=0.5", f"repose.freezing.domain_floor_m={floor_m:g}"]


# A box above the scene freezes every still grain for good.
NO_WAKING = domain_box_above(1)
DOMAIN_ABOVE_1MM = domain_box_above(0.001)
# Table 4.1's works of adhesion, the presets' ice-ice and ice-ASA defaults (J/m^2).
GAMMA_ICE_ICE, GAMMA_ICE_ASA = 0.218, 0.117


def pulloff_kept(scale):
    """Sets for E scaled by `scale` with Γ entered as Γ scale^(-2/5): eq. 3.4 then
    scales it back to full E's Γ, and with it the pull-off force 1.5πΓR*."""
    return [f"repose.numerics.youngs_modulus_scale={scale}",
            f"repose.interactions[0].work_of_adhesion_j_m2={GAMMA_ICE_ICE * scale ** -0.4:.6f}",
            f"repose.interactions[1].work_of_adhesion_j_m2={GAMMA_ICE_ASA * scale ** -0.4:.6f}"]


STUDIES = {
    # name: (base args, reference (label, sets), reference seeds, [(label, sets, seeds[, base args])])
    "stiffness": (SMALL, ("E/1000", []), [7, 8, 9], [
        ("E/1000 + rolling rescale", ["repose.numerics.rescale_rolling_friction=true"], [7, 8]),
        ("E/1000 + rolling and sliding rescale", ["repose.numerics.rescale_rolling_friction=true",
                                                  "repose.numerics.rescale_sliding_friction=true"], [7, 8]),
        ("E/100", ["repose.numerics.youngs_modulus_scale=0.01"], [7]),
        ("E/100 + rolling rescale", ["repose.numerics.youngs_modulus_scale=0.01",
                                     "repose.numerics.rescale_rolling_friction=true"], [7]),
        ("E/100 + rolling and sliding rescale", ["repose.numerics.youngs_modulus_scale=0.01",
                                                 "repose.numerics.rescale_rolling_friction=true",
                                                 "repose.numerics.rescale_sliding_friction=true"], [7]),
        ("E/10 + rolling rescale", ["repose.numerics.youngs_modulus_scale=0.1",
                                    "repose.numerics.rescale_rolling_friction=true"], [7]),
    ]),
    "shortcuts": (QUICK, ("quick, freezing off", ["repose.freezing.enabled=false"]), [1, 2, 3], [
        ("quick (freezing on)", [], [1, 2]),
        ("drag off", ["repose.freezing.enabled=false", DRAG_OFF], [1, 2]),
        ("step 0.3 Rayleigh", ["repose.freezing.enabled=false", *STEP_0_3], [1, 2]),
        ("step 0.4 Rayleigh", ["repose.freezing.enabled=false", *STEP_0_4], [1, 2]),
        ("adaptive 0.4 / 0.2 Rayleigh (EDEM)", ["repose.freezing.enabled=false", *ADAPTIVE_STEP], [1, 2]),
        ("step 0.4 + freezing + drag off", [*STEP_0_4, DRAG_OFF], [1, 2]),
        # Classic velocity Verlet: the dashpots see half-step velocities, and the
        # springs' slip is the same relative velocity, not one of its own (the
        # settled beds run 16-17% faster so: docs/performance.md, thirty-third round).
        ("classic velocity Verlet", ["repose.freezing.enabled=false", CLASSIC_VERLET], [1, 2]),
        ("step 0.4 + freezing + drag off + classic Verlet",
         [*STEP_0_4, DRAG_OFF, CLASSIC_VERLET], [1, 2]),
    ]),
    # The integrator at full stiffness, where contacts are most of the work:
    # classic velocity Verlet against the synchronized default, on quick's scene.
    "integrator": (QUICK, FULL_E_REFERENCE, [1, 2, 3], [
        ("quick scene, full E, classic Verlet", [FULL_E, CLASSIC_VERLET], [1, 2, 3]),
    ]),
    # The step at full stiffness, where the pile's contacts are most of the work:
    # a fixed 0.3 and 0.4 of Rayleigh and EDEM's adaptive 0.4 / 0.2 (the larger step
    # below four contacts a moving grain), against the preset's 0.2.
    "timestep": (QUICK, FULL_E_REFERENCE, TEN_SEEDS, [
        ("quick scene, full E, step 0.3 Rayleigh", [FULL_E, *STEP_0_3], TEN_SEEDS),
        (*STEP_0_4_FULL_E, TEN_SEEDS),
        ("quick scene, full E, EDEM's adaptive step", [FULL_E, *ADAPTIVE_STEP], [1, 2, 3]),
    ]),
    # The shortcuts that keep full stiffness, together and each alone (the issue:
    # "drag only where it changes the answer"), ten seeds a row, with the `timestep`
    # study's reference and step 0.4.
    "combined": (QUICK, FULL_E_REFERENCE, TEN_SEEDS, [
        (*STEP_0_4_DRAG_OFF_FULL_E, TEN_SEEDS),
        (*STEP_0_4_FULL_E, TEN_SEEDS),
        (*DRAG_OFF_FULL_E, TEN_SEEDS),
    ]),
    # The same rows, five seeds each, run again for where each grain ended (--budget):
    # without the drag the pile is 7% lighter at a fixed pour (`combined`).
    "drag": (QUICK, FULL_E_REFERENCE, FIVE_SEEDS, [
        (*DRAG_OFF_FULL_E, FIVE_SEEDS),
        (*STEP_0_4_FULL_E, FIVE_SEEDS),
        (*STEP_0_4_DRAG_OFF_FULL_E, FIVE_SEEDS),
    ]),
    # The drag's factor held 16 steps against computed every step, at full stiffness
    # on quick's scene (a falling grain's Re moves by 10^-6 of itself a step there);
    # ten seeds a row, since the 0.4 step's row is placed against the spread.
    "drag-refresh": (QUICK, DRAG_EVERY_STEP_FULL_E, TEN_SEEDS, [
        ("quick scene, full E, drag held 16 steps", [FULL_E, DRAG_HELD_16], TEN_SEEDS),
        (*held_drag_at_step(0.4), TEN_SEEDS),
    ]),
    # Past EDEM's 0.4 of Rayleigh, with the held drag: the fastest step whose angle
    # stays inside the reference's spread. Every row passes the spec's per-contact
    # check at five steps (FIVE_STEPS_PER_CONTACT), so the limit may be the pile's,
    # not one contact's.
    "large-step": (QUICK, DRAG_EVERY_STEP_FULL_E, TEN_SEEDS,
                   [(*held_drag_at_step(fraction), TEN_SEEDS) for fraction in (0.4, 0.5, 0.6, 0.8, 1)]),
    # Freezing that lets go of nothing, at full stiffness, where the pile creeps least:
    # with waking (the preset, the reference), grains frozen anywhere for good, and
    # EDEM's box with the pile's lowest millimetre outside it.
    "domain": (QUICK, FULL_E_REFERENCE, [1, 2, 3, 4, 5], [
        ("quick scene, full E, frozen grains never wake", [FULL_E, *NO_WAKING], [1, 2, 3]),
        ("quick scene, full E, domain box above 1 mm", [FULL_E, *DOMAIN_ABOVE_1MM], [1, 2, 3]),
    ]),
    # quick differs from thesis in stiffness (E/1000) and in scene (10 mm platform,
    # 20 mm fall, 8,000 grains/s against 25 mm, 30 mm, 50,000/s). The thesis scene at
    # full E is hours a seed (docs/performance.md), so each difference is measured
    # alone: full E on quick's scene, and thesis's scene at quick's stiffness (with
    # quick's overlap limit, which E/1000 needs).
    "fidelity": (QUICK, FULL_E_REFERENCE, [1, 2, 3, 4, 5], [
        ("quick scene, E/10", ["repose.numerics.youngs_modulus_scale=0.1"], [1, 2]),
        ("quick scene, E/100", ["repose.numerics.youngs_modulus_scale=0.01"], [1, 2]),
        ("quick (E/1000)", [], [1, 2, 3]),
        # The shortcuts that keep the stiffness, together (the fastest inside the
        # spread on the E/1000 scene, `shortcuts` study), and each alone.
        ("full E, step 0.4 Rayleigh + drag off", [FULL_E, *STEP_0_4, DRAG_OFF], [1, 2, 3, 4, 5]),
        ("full E, step 0.4 Rayleigh", [FULL_E, *STEP_0_4], [1, 2, 3]),
        ("full E, drag off", [FULL_E, DRAG_OFF], [1, 2, 3]),
        # Eq. 3.4 scales Γ, and the pull-off force with it, by s^(2/5): these keep both.
        ("quick scene, E/10, pull-off kept", pulloff_kept(0.1), [1, 2]),
        ("quick scene, E/100, pull-off kept", pulloff_kept(0.01), [1, 2]),
        ("thesis scene, E/1000", ["repose.numerics.youngs_modulus_scale=0.001",
                                  "repose.numerics.max_overlap_ratio=0.1"], [1, 2], THESIS),
    ]),
    # A column (four times the thesis's adhesion under a 4 mm fall) poured to its
    # end, against its pour ended where it first reaches the hopper; and the same at
    # full stiffness, where quick's scene under a 10 mm fall becomes a column (20
    # minutes a pair on one thread).
    "hopper": (COLUMN, ("column, whole pour", []), [1, 2, 3, 4, 5], [
        ("column, stopped at the hopper", ["repose.stop.stop_at_hopper=true"], [1, 2, 3, 4, 5]),
    ]),
    "hopper-full-e": (QUICK, ("quick scene, full E, 10 mm fall, whole pour", [FULL_E, FALL_10_MM]), [1, 2, 3], [
        ("quick scene, full E, 10 mm fall, stopped at the hopper",
         [FULL_E, FALL_10_MM, "repose.stop.stop_at_hopper=true"], [1, 2, 3]),
    ]),
}


def run(base, sets, seed, threads):
    args = [CLI, "run", "repose", *base, "--json", "--quiet", "--set", f"seed={seed}",
            "--set", f"repose.numerics.threads={threads}"]
    for s in sets:
        args += ["--set", s]
    # CPU time of the run itself (os.wait4), not wall time: other work on the
    # machine barely changes it.
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    stdout, stderr = proc.stdout.read(), proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        return {"error": stderr.strip()}
    r = json.loads(stdout)
    # The JSON mapping leaves out a count of zero.
    count = lambda message, field: int(r[message].get(field, 0))
    return {"angle": r["repose"]["angle_of_repose_deg"], "mass": r["repose"]["pile_mass_kg"],
            "density": r["repose"]["bulk_density_kg_m3"], "wall": r["stats"]["wall_time_s"],
            "cpu": usage.ru_utime + usage.ru_stime,
            "grains": count("repose", "pile_particle_count"), "steps": count("stats", "steps"),
            "created": count("stats", "particles_created"), "deleted": count("stats", "particles_deleted")}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("study", choices=sorted(STUDIES))
    p.add_argument("--jobs", type=int, default=2, help="runs at once (one thread each)")
    p.add_argument("--out", help="markdown table to write")
    p.add_argument("--cache", help="JSON lines of finished runs (default build/speed_vs_error_STUDY.jsonl)")
    p.add_argument("--plot", help="SVG of Δ angle against speed-up to write")
    p.add_argument("--budget", metavar="MD", help="markdown table of where the grains ended to write "
                   "(from the runs that recorded it)")
    p.add_argument("--budget-base", metavar="LABEL", help="the configuration the budget pairs the others "
                   "with, seed by seed (default: the reference)")
    p.add_argument("--from-table", metavar="MD", help="plot the rows of a table written by --out; runs nothing")
    a = p.parse_args()
    base, (ref_label, ref_sets), ref_seeds, variants = STUDIES[a.study]
    labels = [ref_label] + [v[0] for v in variants]
    if a.budget_base is not None and a.budget_base not in labels:
        p.error(f"--budget-base: {a.budget_base!r} is not a configuration of {a.study}; its configurations: "
                + "; ".join(labels))
    if a.from_table:
        if not a.plot:
            p.error("--from-table draws a plot: give --plot PATH")
        write_plot(a.study, read_markdown(a.from_table), a.plot)
        return 0
    cache = a.cache or os.path.join(ROOT, "build", f"speed_vs_error_{a.study}.jsonl")
    done = {}
    if os.path.exists(cache):
        with open(cache) as f:
            for line in f:
                row = json.loads(line)
                if "error" not in row:
                    done[(row["label"], row["seed"])] = row
    # (label, sets, seed, base args); the reference's runs first, as the longest.
    plan = [(ref_label, ref_sets, s, base) for s in ref_seeds] + \
        [(v[0], v[1], s, v[3] if len(v) > 3 else base) for v in variants for s in v[2]]
    todo = [x for x in plan if (x[0], x[2]) not in done]
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        futures = {pool.submit(run, b, sets, seed, 1): (label, seed) for label, sets, seed, b in todo}
        for fut in concurrent.futures.as_completed(futures):
            label, seed = futures[fut]
            row = {"label": label, "seed": seed, **fut.result()}
            done[(label, seed)] = row
            with open(cache, "a") as f:
                f.write(json.dumps(row) + "\n")
            print(json.dumps(row), flush=True)

    def seeds(label):
        return [s for l, _, s, _ in plan if l == label]

    def rows(label):
        return [done[(label, s)] for s in seeds(label) if "error" not in done[(label, s)]]

    runs = [(label, rows(label), done[(label, seeds(label)[0])].get("error", ""))
            for label in labels]
    table = summarise(runs)
    text = markdown(table)
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(f"<!-- generated by tests/bench/speed_vs_error.py {a.study} -->\n" + text)
    if a.plot:
        write_plot(a.study, table, a.plot)
    if a.budget:
        base_index = labels.index(a.budget_base) if a.budget_base else 0
        budget = budget_markdown(grain_budget(runs, base_index), base_index,
                                 grains_missing_the_platform(scene_spec(base, ref_sets)))
        print(budget)
        with open(a.budget, "w") as f:
            f.write(f"<!-- generated by tests/bench/speed_vs_error.py {a.study} --budget -->\n" + budget)


def summarise(runs):
    """runs: [(label, the label's finished runs, error of a failed one)], the reference
    first. One row a label: its mean cost and angle, and both against the reference."""
    mean = lambda xs: statistics.fmean(xs)
    sd = lambda xs: statistics.stdev(xs) if len(xs) > 1 else float("nan")
    cost = lambda r: r.get("cpu", r["wall"])
    ref = runs[0][1]
    ref_cost, ref_angle = mean([cost(r) for r in ref]), mean([r["angle"] for r in ref])
    ref_mass = mean([r["mass"] for r in ref])
    table = []
    for label, rs, error in runs:
        if not rs:
            table.append({"label": label, "seeds": 0, "error": error})
            continue
        angles = [r["angle"] for r in rs]
        mass, cost_s = mean([r["mass"] for r in rs]), mean([cost(r) for r in rs])
        table.append({"label": label, "seeds": len(rs), "cost_s": cost_s,
                      "speedup": ref_cost / cost_s, "angle_deg": mean(angles),
                      "angle_sd_deg": sd(angles), "d_angle_deg": mean(angles) - ref_angle, "mass_kg": mass,
                      "d_mass": mass / ref_mass - 1, "density_kg_m3": mean([r["density"] for r in rs])})
    return table


BUDGET_PARTS = (("created", "created"), ("deleted", "removed"), ("grains", "in the pile"), ("elsewhere", "elsewhere"))


def grain_budget(runs, base_index=0):
    """runs as summarise's. Where each run's grains ended: created, removed (fallen past
    the platform's edge: missed it from the hopper's corners, or bounced or rolled off),
    in the resting pile, and elsewhere (the rest: in flight, moving, or on the platform
    but not resting on it), as means over the label's runs that carry the counts; each
    part's change against runs[base_index] (the reference unless told) is paired seed by
    seed (a seed pours the same grains in every configuration), with the standard error
    of those differences."""
    def parts(r):
        return {"created": r["created"], "deleted": r["deleted"], "grains": r["grains"],
                "elsewhere": r["created"] - r["deleted"] - r["grains"]}
    counted = [(label, {r["seed"]: parts(r) for r in rs if "created" in r}) for label, rs, _ in runs]
    ref = counted[base_index][1]
    table = []
    for label, by_seed in counted:
        row = {"label": label, "seeds": len(by_seed)}
        paired = sorted(set(by_seed) & set(ref))
        for key, _ in BUDGET_PARTS:
            row[key] = statistics.fmean(p[key] for p in by_seed.values()) if by_seed else float("nan")
            diffs = [by_seed[s][key] - ref[s][key] for s in paired]
            row["d_" + key] = statistics.fmean(diffs) if diffs else float("nan")
            row["se_" + key] = statistics.stdev(diffs) / math.sqrt(len(diffs)) if len(diffs) > 1 else float("nan")
        row["paired"] = len(paired)
        table.append(row)
    return table


def budget_markdown(table, base_index=0, missing_share=None):
    """grain_budget's table; missing_share, grains_missing_the_platform's share of the
    created grains (None where it is not known), for the note under it."""
    names = [name for _, name in BUDGET_PARTS]
    lines = ["| configuration | seeds | " + " | ".join(f"{n} (grains)" for n in names) + " | "
             + " | ".join(f"Δ {n}" for n in names) + " |", "|---|---|" + "---|" * (2 * len(names))]
    for k, row in enumerate(table):
        means = " | ".join(f"{row[key]:.1f}" if row["seeds"] else "–" for key, _ in BUDGET_PARTS)
        if k == base_index or row["paired"] < 2:
            changes = " | ".join("—" for _ in BUDGET_PARTS)
        else:
            changes = " | ".join(f"{row['d_' + key]:+.1f} ± {row['se_' + key]:.1f}" for key, _ in BUDGET_PARTS)
        lines.append(f"| {row['label']} | {row['seeds']} | {means} | {changes} |")
    base = "the reference (the first row)" if base_index == 0 else table[base_index]["label"]
    note = f"\n\nΔ: against {base} seed by seed, ± the standard error of the paired differences.\n"
    if missing_share is not None and table[base_index]["seeds"]:
        note += (f"\nOf the grains created, {100 * missing_share:.1f}% ({missing_share * table[base_index]['created']:.0f} "
                 f"of {table[base_index]['created']:.0f}) start with their centre outside the platform's circle "
                 "(the hopper is a square, the platform a disc): they fall past it untouched, whatever the "
                 "configuration.\n")
    return "\n".join(lines) + note


def scene_spec(base, sets):
    """The repose spec a run of the study would use, as the CLI resolves it (--print-spec)."""
    args = [CLI, "run", "repose", *base, "--print-spec"]
    for s in sets:
        args += ["--set", s]
    return json.loads(subprocess.run(args, check=True, capture_output=True, text=True).stdout)["repose"]


def share_outside_circle(square_half_width_m, circle_radius_m):
    """The share of a square centred on a circle that lies outside it: the square less
    the circle's part inside it, that is the circle less the four segments beyond
    |x| = a (disjoint while a >= R/sqrt(2)), each R^2 acos(a/R) - a sqrt(R^2 - a^2)."""
    a, r = square_half_width_m, circle_radius_m
    if a * math.sqrt(2) <= r:
        return 0.0
    inside = math.pi * r * r
    if a < r:
        inside -= 4 * (r * r * math.acos(a / r) - a * math.sqrt(r * r - a * a))
    return 1 - inside / (4 * a * a)


def grains_missing_the_platform(repose):
    """The expected share of a pour's grains whose centre starts outside the platform's
    circle: Hopper::fill draws a sphere's centre uniformly over the hopper's square less
    its radius at each side, and a grain falls straight from rest, so those fall past the
    platform. The types weighted by their creation rates; None for a scene with clumps,
    whose bounds the spec does not give."""
    types = repose["particle_types"]
    if any(t.get("shape", "SHAPE_SPHERE") not in ("SHAPE_SPHERE", "PARTICLE_SHAPE_UNSPECIFIED") for t in types):
        return None
    rate = sum(float(t["creation_rate_per_s"]) for t in types)
    side, platform_r = float(repose["hopper_side_m"]), 0.5 * float(repose["platform_diameter_m"])
    return sum(float(t["creation_rate_per_s"]) / rate
               * share_outside_circle(0.5 * side - float(t["radius_m"]), platform_r) for t in types)


def markdown(table):
    lines = ["| configuration | seeds | CPU time (s) | speed-up | angle (°) | Δ angle (°) | pile mass (mg) | Δ mass | bulk density (kg/m³) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for row in table:
        if not row["seeds"]:
            lines.append(f"| {row['label']} | – | failed: {row['error'][:120]} | | | | | | |")
            continue
        spread = f" ± {row['angle_sd_deg']:.1f}" if row["seeds"] > 1 else ""
        lines.append(f"| {row['label']} | {row['seeds']} | {row['cost_s']:.0f} | {row['speedup']:.2f}× | "
                     f"{row['angle_deg']:.1f}{spread} | {row['d_angle_deg']:+.1f} | {row['mass_kg'] * 1e6:.1f} | "
                     f"{100 * row['d_mass']:+.0f}% | {row['density_kg_m3']:.0f} |")
    ref = table[0]
    summary = (f"Reference: {ref['label']}, {ref['seeds']} seeds, angle {ref['angle_deg']:.1f}° with a seed-to-seed "
               f"spread (standard deviation) of {ref['angle_sd_deg']:.1f}°, pile mass {ref['mass_kg'] * 1e6:.1f} mg, "
               f"bulk density {ref['density_kg_m3']:.0f} kg/m³.")
    return "\n".join(lines) + "\n\n" + summary + "\n"


def read_markdown(path):
    """The rows of a table this script wrote (--out), for --plot without running."""
    table = []
    with open(path) as f:
        for line in f:
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) != 9 or not cells[1].isdigit():
                continue
            angle = cells[4].split("±")
            table.append({"label": cells[0], "seeds": int(cells[1]), "cost_s": float(cells[2]),
                          "speedup": float(cells[3].rstrip("×")), "angle_deg": float(angle[0]),
                          "angle_sd_deg": float(angle[1]) if len(angle) > 1 else float("nan"),
                          "d_angle_deg": float(cells[5]), "mass_kg": float(cells[6]) * 1e-6,
                          "d_mass": float(cells[7].rstrip("%")) / 100, "density_kg_m3": float(cells[8])})
    if not table:
        raise SystemExit(f"{path}: no rows of a speed_vs_error table")
    return table


def round_ticks(lo, hi, count=6):
    raw = (hi - lo) / count
    magnitude = 10 ** math.floor(math.log10(raw))
    step = next(m * magnitude for m in (1, 2, 5, 10) if m * magnitude >= raw)
    first = math.ceil(lo / step)
    return [k * step for k in range(first, math.floor(hi / step) + 1)]


def write_plot(study, table, path):
    """An SVG of Δ angle against speed-up, one point a configuration run on the
    reference's scene, with the standard error of the difference of the means as its
    bar (a single seed takes the reference's spread for its own), and the reference's
    seed-to-seed spread (±1σ) as the band a shortcut should stay inside."""
    ref = table[0]
    ref_sd = ref["angle_sd_deg"]
    other_scene = {v[0] for v in STUDIES[study][3] if len(v) > 3}
    points = []
    for row in table:
        if not row["seeds"] or row["label"] in other_scene:
            continue
        own_sd = row["angle_sd_deg"] if row["seeds"] > 1 else ref_sd
        err = 0.0 if row is ref else math.sqrt(own_sd ** 2 / row["seeds"] + ref_sd ** 2 / ref["seeds"])
        points.append((row, err))
    width, height, left, right, top, bottom = 800, 420, 64, 340, 40, 48
    pw, ph = width - left - right, height - top - bottom
    xs = [math.log10(r["speedup"]) for r, _ in points]
    x0, x1 = min(xs + [0.0]) - 0.1, max(xs + [0.0]) + 0.1
    ys = [r["d_angle_deg"] + s * e for r, e in points for s in (-1, 1)] + [-ref_sd, ref_sd]
    pad = 0.06 * (max(ys) - min(ys))
    y0, y1 = min(ys) - pad, max(ys) + pad
    sx = lambda x: left + (x - x0) / (x1 - x0) * pw
    sy = lambda y: top + ph - (y - y0) / (y1 - y0) * ph
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="12">',
           f'<rect width="{width}" height="{height}" fill="white"/>',
           f'<text x="{left}" y="22" font-size="14">speed_vs_error.py {study}: angle of repose against '
           f'speed, reference {html.escape(ref["label"])}</text>',
           f'<rect x="{left}" y="{sy(ref_sd):.1f}" width="{pw}" height="{sy(-ref_sd) - sy(ref_sd):.1f}" '
           f'fill="#dcefdc"/>']
    for t in round_ticks(y0, y1):
        out.append(f'<line x1="{left}" x2="{left + pw}" y1="{sy(t):.1f}" y2="{sy(t):.1f}" stroke="#e1e4e8"/>')
        out.append(f'<text x="{left - 6}" y="{sy(t) + 4:.1f}" text-anchor="end">{t:g}</text>')
    multiples = (1, 2, 5) if x1 - x0 > 0.8 else (1, 1.5, 2, 3, 5, 7)  # a range under a decade gets more ticks
    for decade in range(math.floor(x0), math.ceil(x1) + 1):
        for m in multiples:
            x = decade + math.log10(m)
            if x0 <= x <= x1:
                out.append(f'<line x1="{sx(x):.1f}" x2="{sx(x):.1f}" y1="{top}" y2="{top + ph}" stroke="#e1e4e8"/>')
                out.append(f'<text x="{sx(x):.1f}" y="{top + ph + 16}" text-anchor="middle">{10 ** x:g}×</text>')
    out += [f'<line x1="{sx(0):.1f}" x2="{sx(0):.1f}" y1="{top}" y2="{top + ph}" stroke="#6a737d" stroke-dasharray="4 3"/>',
            f'<line x1="{left}" x2="{left + pw}" y1="{sy(0):.1f}" y2="{sy(0):.1f}" stroke="#6a737d" stroke-dasharray="4 3"/>',
            f'<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="#6a737d"/>',
            f'<text x="{left + pw / 2}" y="{height - 10}" text-anchor="middle">speed-up against the reference '
            f'(CPU time, log scale)</text>',
            f'<text x="16" y="{top + ph / 2}" text-anchor="middle" transform="rotate(-90 16 {top + ph / 2})">'
            f'Δ angle of repose (°)</text>']
    legend_y = top + 10
    numbers = {}
    for k, (row, err) in enumerate(points, start=1):
        inside = abs(row["d_angle_deg"]) <= ref_sd
        color = "#1a7f37" if inside else "#cf222e"
        cx, cy = sx(math.log10(row["speedup"])), sy(row["d_angle_deg"])
        if err > 0:
            out.append(f'<line x1="{cx:.1f}" x2="{cx:.1f}" y1="{sy(row["d_angle_deg"] - err):.1f}" '
                       f'y2="{sy(row["d_angle_deg"] + err):.1f}" stroke="{color}" stroke-width="1.5"/>')
        out.append(f'<circle cx="{cx:.1f}" cy="{cy:.1f}" r="4" fill="{color}"/>')
        numbers.setdefault((round(cx), round(cy)), []).append(str(k))
        seeds = f"{row['seeds']} seed{'s' if row['seeds'] > 1 else ''}"
        out.append(f'<text x="{left + pw + 14}" y="{legend_y}" fill="{color}">{k}. {html.escape(row["label"])}</text>')
        detail = (f"the reference: {row['angle_deg']:.1f} ± {ref_sd:.1f}°" if row is ref else
                  f"{row['speedup']:.2f}×, {row['d_angle_deg']:+.1f} ± {err:.1f}°")
        out.append(f'<text x="{left + pw + 30}" y="{legend_y + 14}" fill="#57606a">{detail}, {seeds}</text>')
        legend_y += 32
    for (cx, cy), ks in numbers.items():
        out.append(f'<text x="{cx + 7}" y="{cy - 6}" font-size="11">{",".join(ks)}</text>')
    note = f"band: the reference's seed spread, ±{ref_sd:.1f}° (1σ); bars: standard error of the difference"
    out.append(f'<text x="{left}" y="{top - 6}" font-size="11" fill="#57606a">{html.escape(note)}</text>')
    if other_scene:
        out.append(f'<text x="{left + pw + 14}" y="{legend_y}" fill="#57606a">not plotted, another scene:</text>')
        for k, label in enumerate(sorted(other_scene), start=1):
            out.append(f'<text x="{left + pw + 30}" y="{legend_y + 14 * k}" fill="#57606a">{html.escape(label)}</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")

if __name__ == "__main__":
    sys.exit(main())
