#!/usr/bin/env python3
"""Speed against error: runs a scene under a reference setting (several seeds, for
the noise) and under each shortcut, in this process's CLI (`snowpile run`), and
writes the table of CPU time (one thread a run), speed-up and the change of angle, pile mass and
bulk density against the seed-to-seed spread.

    tests/bench/speed_vs_error.py STUDY [--jobs 2] [--out docs/speed-vs-error-STUDY.md]

Studies: `stiffness` (the small validation pile at E/1000, E/100, E/10, with and
without the rolling rescale), `shortcuts` (the quick preset: freezing, drag,
step fraction) and `fidelity` (what `quick` costs in angle against full
stiffness on its own scene, and against the thesis scene at its own stiffness).
Each run is one line of JSON in the --cache file, so a study can be stopped and
resumed."""
import argparse
import concurrent.futures
import json
import math
import os
import statistics
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
CLI = os.path.join(os.environ.get("SNOWPILE_BUILD_DIR", os.path.join(ROOT, "build")), "client", "snowpile")

SMALL = ["--spec", os.path.join(ROOT, "tests", "bench", "small_pile.json")]
QUICK = ["--preset", "quick"]
THESIS = ["--preset", "thesis"]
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
        ("drag off", ["repose.freezing.enabled=false", "repose.drag=false"], [1, 2]),
        # EDEM's 0.4 of Rayleigh leaves 7 steps in the fastest Hertz contact: our
        # check asks for 10 unless told otherwise.
        ("step 0.3 Rayleigh", ["repose.freezing.enabled=false", "repose.numerics.time_step_fraction=0.3",
                               "repose.numerics.min_steps_per_contact=5"], [1, 2]),
        ("step 0.4 Rayleigh", ["repose.freezing.enabled=false", "repose.numerics.time_step_fraction=0.4",
                               "repose.numerics.min_steps_per_contact=5"], [1, 2]),
        ("adaptive 0.4 / 0.2 Rayleigh (EDEM)", ["repose.freezing.enabled=false",
                                                "repose.numerics.adaptive_time_step_fraction=0.4",
                                                "repose.numerics.min_steps_per_contact=5"], [1, 2]),
        ("step 0.4 + freezing + drag off", ["repose.numerics.time_step_fraction=0.4", "repose.drag=false",
                                            "repose.numerics.min_steps_per_contact=5"], [1, 2]),
    ]),
    # quick differs from thesis in stiffness (E/1000) and in scene (10 mm platform,
    # 20 mm fall, 8,000 grains/s against 25 mm, 30 mm, 50,000/s). The thesis scene at
    # full E is hours a seed (docs/performance.md), so each difference is measured
    # alone: full E on quick's scene, and thesis's scene at quick's stiffness (with
    # quick's overlap limit, which E/1000 needs).
    "fidelity": (QUICK, ("quick scene, full E", ["repose.numerics.youngs_modulus_scale=1"]), [1, 2, 3, 4, 5], [
        ("quick scene, E/10", ["repose.numerics.youngs_modulus_scale=0.1"], [1, 2]),
        ("quick scene, E/100", ["repose.numerics.youngs_modulus_scale=0.01"], [1, 2]),
        ("quick (E/1000)", [], [1, 2, 3]),
        # The shortcuts that keep the stiffness, together (the fastest inside the
        # spread on the E/1000 scene, `shortcuts` study), and each alone.
        ("full E, step 0.4 Rayleigh + drag off", ["repose.numerics.youngs_modulus_scale=1",
                                                 "repose.numerics.time_step_fraction=0.4", "repose.drag=false",
                                                 "repose.numerics.min_steps_per_contact=5"], [1, 2, 3, 4, 5]),
        ("full E, step 0.4 Rayleigh", ["repose.numerics.youngs_modulus_scale=1",
                                       "repose.numerics.time_step_fraction=0.4",
                                       "repose.numerics.min_steps_per_contact=5"], [1, 2, 3]),
        ("full E, drag off", ["repose.numerics.youngs_modulus_scale=1", "repose.drag=false"], [1, 2, 3]),
        # Eq. 3.4 scales Γ, and the pull-off force with it, by s^(2/5): these keep both.
        ("quick scene, E/10, pull-off kept", pulloff_kept(0.1), [1, 2]),
        ("quick scene, E/100, pull-off kept", pulloff_kept(0.01), [1, 2]),
        ("thesis scene, E/1000", ["repose.numerics.youngs_modulus_scale=0.001",
                                  "repose.numerics.max_overlap_ratio=0.1"], [1, 2], THESIS),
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
    return {"angle": r["repose"]["angle_of_repose_deg"], "mass": r["repose"]["pile_mass_kg"],
            "density": r["repose"]["bulk_density_kg_m3"], "wall": r["stats"]["wall_time_s"],
            "cpu": usage.ru_utime + usage.ru_stime,
            "grains": int(r["repose"]["pile_particle_count"]), "steps": int(r["stats"]["steps"])}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("study", choices=sorted(STUDIES))
    p.add_argument("--jobs", type=int, default=2, help="runs at once (one thread each)")
    p.add_argument("--out", help="markdown table to write")
    p.add_argument("--cache", help="JSON lines of finished runs (default build/speed_vs_error_STUDY.jsonl)")
    a = p.parse_args()
    base, (ref_label, ref_sets), ref_seeds, variants = STUDIES[a.study]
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

    ref = rows(ref_label)
    mean = lambda xs: statistics.fmean(xs)
    sd = lambda xs: statistics.stdev(xs) if len(xs) > 1 else float("nan")
    cost = lambda r: r.get("cpu", r["wall"])
    ref_wall, ref_angle = mean([cost(r) for r in ref]), mean([r["angle"] for r in ref])
    ref_mass, ref_density = mean([r["mass"] for r in ref]), mean([r["density"] for r in ref])
    lines = [f"| configuration | seeds | CPU time (s) | speed-up | angle (°) | Δ angle (°) | pile mass (mg) | Δ mass | bulk density (kg/m³) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for label in [ref_label] + [v[0] for v in variants]:
        rs = rows(label)
        if not rs:
            lines.append(f"| {label} | – | failed: {done[(label, seeds(label)[0])].get('error', '')[:120]} | | | | | | |")
            continue
        w, ang = mean([cost(r) for r in rs]), [r["angle"] for r in rs]
        m, d = mean([r["mass"] for r in rs]), mean([r["density"] for r in rs])
        lines.append(f"| {label} | {len(rs)} | {w:.0f} | {ref_wall / w:.2f}× | {mean(ang):.1f}" +
                     (f" ± {sd(ang):.1f}" if len(rs) > 1 else "") +
                     f" | {mean(ang) - ref_angle:+.1f} | {m * 1e6:.1f} | {100 * (m / ref_mass - 1):+.0f}% | {d:.0f} |")
    spread = sd([r["angle"] for r in ref])
    summary = (f"Reference: {ref_label}, {len(ref)} seeds, angle {ref_angle:.1f}° with a seed-to-seed spread "
               f"(standard deviation) of {spread:.1f}°, pile mass {ref_mass * 1e6:.1f} mg, bulk density {ref_density:.0f} kg/m³.")
    text = "\n".join(lines) + "\n\n" + summary + "\n"
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(f"<!-- generated by tests/bench/speed_vs_error.py {a.study} -->\n" + text)


if __name__ == "__main__":
    sys.exit(main())
