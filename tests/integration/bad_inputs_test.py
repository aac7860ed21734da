"""Bad inputs through the real daemon: each is refused with its gRPC code, the
message names the field path (and the allowed range where there is one), and
nothing is stored. `--markdown FILE` also writes the table in docs/."""
import json
import os
import sys
import tempfile

import grpc

from snowpile_daemon import Daemon, all_jobs, preset, spec, svc

INVALID, TOO_BIG = "INVALID_ARGUMENT", "RESOURCE_EXHAUSTED"

# (what, JobSpec JSON overrides as {kind: {...}}, expected code, text the message must hold)
CASES = [
    ("negative radius", {"impact": {"radius_m": -1e-4}}, INVALID, "impact.radius_m = -0.0001 is out of range: allowed (1e-06, 0.05] m"),
    ("radius of 10 cm", {"impact": {"radius_m": 0.1}}, INVALID, "impact.radius_m"),
    ("NaN work of adhesion", {"impact": {"work_of_adhesion_j_m2": "NaN"}}, INVALID, "impact.work_of_adhesion_j_m2 = nan"),
    ("negative work of adhesion", {"repose": {"interactions": [{"work_of_adhesion_j_m2": -0.1}]}}, INVALID, "repose.interactions[0].work_of_adhesion_j_m2"),
    ("infinite speed", {"impact": {"normal_speed_m_s": "Infinity"}}, INVALID, "impact.normal_speed_m_s = inf"),
    ("Poisson's ratio 0.5", {"impact": {"particle_material": {"poisson_ratio": 0.5}}}, INVALID, "impact.particle_material.poisson_ratio = 0.5 is out of range: allowed (0, 0.5)"),
    ("Poisson's ratio 0", {"repose": {"wall_material": {"poisson_ratio": 0}}}, INVALID, "repose.wall_material.poisson_ratio"),
    ("restitution 0", {"impact": {"restitution": 0}}, INVALID, "impact.restitution = 0 is out of range: allowed (0, 1]"),
    ("restitution 1.2", {"repose": {"interactions": [{"restitution": 1.2}]}}, INVALID, "repose.interactions[0].restitution"),
    ("time step above the stable limit", {"impact": {"numerics": {"time_step_fraction": 1.0}, "radius_m": 225e-6}}, INVALID, "impact.numerics.time_step_fraction"),
    ("time step fraction 2", {"repose": {"numerics": {"time_step_fraction": 2}}}, INVALID, "repose.numerics.time_step_fraction = 2 is out of range"),
    ("Young's modulus scale 0", {"repose": {"numerics": {"youngs_modulus_scale": 0}}}, INVALID, "repose.numerics.youngs_modulus_scale"),
    ("particle larger than the hopper", {"repose": {"hopper_side_m": 0.001, "particle_types": [{"radius_m": 0.002, "creation_rate_per_s": 100}]}}, INVALID, "repose.hopper_side_m"),
    ("platform smaller than a particle", {"repose": {"platform_diameter_m": 0.0003}}, INVALID, "repose.platform_diameter_m"),
    ("platform grains wider than a quarter of the platform", {"repose": {"platform_diameter_m": 0.01, "platform_grain_radius_m": 0.003}}, INVALID, "repose.platform_grain_radius_m = 0.003 m: allowed 0 or [1e-06, 0.0025] m"),
    ("SDS rolling without its spring", {"repose": {"contact": {"rolling": "ROLLING_SDS"}}}, INVALID, "repose.contact.sds_rolling_stiffness_n_m = 0 is out of range: allowed (0, 1e+09] N/m (needed by rolling = ROLLING_SDS)"),
    ("a dynamic domain box with freezing off", {"repose": {"freezing": {"enabled": False, "domain_half_width_m": 0.004}}}, INVALID, "repose.freezing.domain_half_width_m = 0.004 m sets a dynamic domain, but repose.freezing.enabled is false"),
    ("fall height 0", {"repose": {"fall_height_m": 0}}, INVALID, "repose.fall_height_m = 0 is out of range: allowed (0, 1] m"),
    ("no particles created", {"repose": {"particle_types": [{"radius_m": 3e-4, "creation_rate_per_s": 0}]}}, INVALID, "repose.particle_types"),
    ("unknown material in a pair", {"repose": {"interactions": [{"material_a": "steel", "material_b": "ice"}]}}, INVALID, "repose.interactions[0].material_a"),
    ("inner fraction above outer", {"repose": {"measurement": {"inner_fraction": 0.95}}}, INVALID, "repose.measurement.inner_fraction"),
    ("pull-off without adhesion", {"pulloff": {"work_of_adhesion_j_m2": 0}}, INVALID, "pulloff.work_of_adhesion_j_m2"),
    ("clump against a sphere", {"impact": {"shape": "SHAPE_CLUMP3", "target": "TARGET_SPHERE"}}, INVALID, "impact.shape"),
    ("no job kind", {}, INVALID, "kind"),
    ("4.5 million particles", {"repose": {"stop": {"max_time_s": 90}}}, TOO_BIG, "repose.stop.max_time_s = 90 at 50000 particles/s creates up to 4.5e+06 particles: allowed [0, 2e+06]"),
    ("3e9 steps", {"impact": {"max_time_s": 99, "radius_m": 1e-4}}, TOO_BIG, "impact.max_time_s = 99 needs 2.93057e+09 steps"),
    ("a frame every microsecond", {"repose": {"frame_interval_s": 1e-6}}, TOO_BIG, "repose.frame_interval_s"),
]


def submit_status(stub, body):
    try:
        stub.SubmitJob(svc.SubmitJobRequest(spec=spec(body)), timeout=30)
        return "OK", ""
    except grpc.RpcError as e:
        return e.code().name, e.details()


def main():
    tmp = tempfile.mkdtemp(prefix="snowpile-bad-")
    daemon = Daemon(os.path.join(tmp, "bad.db")).start()
    stub = daemon.stub
    good = stub.SubmitJob(svc.SubmitJobRequest(spec=spec({"impact": {}})), timeout=30).job_id
    rows, failures = [], []
    for what, body, code, text in CASES:
        got_code, message = submit_status(stub, body)
        rows.append((what, json.dumps(body), got_code, message))
        if got_code != code or text not in message:
            failures.append(f"{what}: got {got_code} '{message}', want {code} with '{text}'")

    # Outside the spec: a sweep too large, an axis on a missing field, a request too large.
    extra = []
    try:
        stub.SubmitSweep(svc.SubmitSweepRequest(base=spec({"impact": {}}), axes=[
            svc.SweepAxis(path="impact.normal_speed_m_s", values=[str(0.1 + i * 1e-4) for i in range(200)]),
            svc.SweepAxis(path="impact.restitution", values=[str(0.1 + i * 1e-3) for i in range(60)])]), timeout=30)
        extra.append(("sweep of 12,000 jobs", "200 x 60 grid", "OK", ""))
    except grpc.RpcError as e:
        extra.append(("sweep of 12,000 jobs", "200 x 60 grid", e.code().name, e.details()))
    try:
        stub.SubmitSweep(svc.SubmitSweepRequest(base=spec({"impact": {}}), axes=[
            svc.SweepAxis(path="impact.no_such_field", values=["1"])]), timeout=30)
        extra.append(("sweep axis on a missing field", "impact.no_such_field", "OK", ""))
    except grpc.RpcError as e:
        extra.append(("sweep axis on a missing field", "impact.no_such_field", e.code().name, e.details()))
    big = spec({"impact": {}})
    big.name = "x" * (2 << 20)
    try:
        stub.SubmitJob(svc.SubmitJobRequest(spec=big), timeout=30)
        extra.append(("a 2 MiB request", "name of 2 MiB", "OK", ""))
    except grpc.RpcError as e:
        extra.append(("a 2 MiB request", "name of 2 MiB", e.code().name, e.details()))
    for what, request in [("a job list of a kind that is none", svc.ListJobsRequest(kind="repos")),
                          ("a job list page of 20,000", svc.ListJobsRequest(page_size=20000))]:
        try:
            stub.ListJobs(request, timeout=30)
            extra.append((what, f"ListJobs({str(request).strip()})", "OK", ""))
        except grpc.RpcError as e:
            extra.append((what, f"ListJobs({str(request).strip()})", e.code().name, e.details()))
    want = {"sweep of 12,000 jobs": (TOO_BIG, "allowed [1, 10000]"), "sweep axis on a missing field": (INVALID, "impact.no_such_field"),
            "a 2 MiB request": (TOO_BIG, ""),
            "a job list of a kind that is none": (INVALID, "kind = 'repos' is not a job kind: allowed impact, pulloff, repose"),
            "a job list page of 20,000": (INVALID, "page_size = 20000 is out of range: allowed [0, 10000]")}
    for what, _, code, message in extra:
        if code != want[what][0] or want[what][1] not in message:
            failures.append(f"{what}: got {code} '{message}'")
    rows += extra

    jobs = all_jobs(stub)
    if [j.id for j in jobs] != [good]:
        failures.append(f"refused inputs stored jobs: {[j.id for j in jobs]}")

    # A numerical fault while running: the job ends FAILED naming the fault, the
    # step and the particle; the daemon goes on serving.
    fault = stub.SubmitJob(svc.SubmitJobRequest(spec=spec(
        {"impact": {"normal_speed_m_s": 3, "numerics": {"max_overlap_ratio": 0.001}}})), timeout=30).job_id
    for _ in stub.WatchJob(svc.WatchJobRequest(job_id=fault), timeout=60):
        pass
    faulted = stub.GetJob(svc.GetJobRequest(job_id=fault), timeout=30)
    after = stub.SubmitJob(svc.SubmitJobRequest(spec=spec({"impact": {"normal_speed_m_s": 0.5}})), timeout=30).job_id
    for _ in stub.WatchJob(svc.WatchJobRequest(job_id=after), timeout=60):
        pass
    served = stub.GetJob(svc.GetJobRequest(job_id=after), timeout=30).state == svc.SUCCEEDED
    rows.append(("overlap runaway while running", "impact at 3 m/s, max_overlap_ratio 0.001",
                 svc.JobState.Name(faulted.state), faulted.error))
    if faulted.state != svc.FAILED or "numerical fault" not in faulted.error or "at step" not in faulted.error \
            or "on particle 0" not in faulted.error or not served:
        failures.append(f"numerical fault: {svc.JobState.Name(faulted.state)} '{faulted.error}', next job ok: {served}")
    daemon.stop()

    if len(sys.argv) > 2 and sys.argv[1] == "--markdown":
        with open(sys.argv[2], "w") as f:
            f.write("# Bad inputs and the errors they get\n\n")
            f.write("Generated by `tests/integration/bad_inputs_test.py --markdown docs/bad-inputs.md` (ctest "
                    "`Reliability.bad_inputs` checks the same list): each input is submitted to a real `snowpiled`; "
                    "the CLI prints the same message and exits 2. Nothing refused is stored.\n\n")
            f.write("The last row is a run that faults: it ends FAILED with the typed error, and the daemon "
                    "runs the next job.\n\n")
            f.write("| input | request (JobSpec JSON or call) | gRPC code | message |\n|---|---|---|---|\n")
            for what, body, code, message in rows:
                cell = lambda t: t.replace("|", "\\|").replace("\n", " ")
                f.write(f"| {cell(what)} | `{cell(body)[:120]}` | {code} | {cell(message)[:300]} |\n")
    for f in failures:
        print("FAIL", f)
    print(f"bad inputs: {len(rows)} tried, {len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
