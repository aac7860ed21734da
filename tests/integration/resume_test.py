"""A pour killed (kill -9 of the daemon) part way (past 0.1 s of 0.3 s) resumes from its checkpoint
after the restart and ends with the metrics of an uninterrupted run of the same
spec in this process (same seed, one thread): equal to the last digit."""
import json
import os
import subprocess
import sys
import tempfile

from snowpile_daemon import CLI, Daemon, spec, svc, wait_for

# 0.3 s of pour: about 4 s of wall time on one thread, 0.1 s simulated after the first
# 0.3 s of it, so the daemon's progress, stored once a second, lands past 0.1 s several
# times (to 0.2 s the pour took 1.6 s, and only one stored report fell past 0.1 s).
SETS = ["--preset", "quick", "--set", "repose.stop.max_time_s=0.3", "--set", "repose.numerics.threads=1",
        "--set", "seed=7"]


def main():
    reference = json.loads(subprocess.run([CLI, "run", "repose", *SETS, "--json", "--quiet"], check=True,
                                          capture_output=True, text=True).stdout)
    canonical = subprocess.run([CLI, "run", "repose", *SETS, "--print-spec"], check=True, capture_output=True,
                               text=True).stdout
    tmp = tempfile.mkdtemp(prefix="snowpile-resume-")
    out = os.path.join(tmp, "out")
    daemon = Daemon(os.path.join(tmp, "resume.db"), "--output-root", out, "--checkpoint-interval-s", "0.5").start()
    job_id = daemon.stub.SubmitJob(svc.SubmitJobRequest(spec=spec(canonical)), timeout=30).job_id
    checkpoint = os.path.join(out, str(job_id), "checkpoint.bin")

    def past_a_third():
        job = daemon.stub.GetJob(svc.GetJobRequest(job_id=job_id), timeout=30)
        return job.progress.simulated_time_s >= 0.1 and os.path.exists(checkpoint)

    wait_for("the pour to pass 0.1 s with a checkpoint", past_a_third, 120)
    daemon.kill9()
    daemon.start()
    job = wait_for("the resumed pour to finish",
                   lambda: (lambda j: j if j.state in (svc.SUCCEEDED, svc.FAILED) else None)(
                       daemon.stub.GetJob(svc.GetJobRequest(job_id=job_id), timeout=30)), 180, 0.5)
    daemon.stop()
    assert job.state == svc.SUCCEEDED, job.error
    stats, repose = job.result.stats, job.result.repose
    ref_stats, ref = reference["stats"], reference["repose"]
    assert stats.resumed_from_s >= 0.05, f"did not resume from a checkpoint: {list(job.log)}"
    assert not os.path.exists(checkpoint), "the checkpoint of a finished job is left behind"
    pairs = [
        ("steps", stats.steps, int(ref_stats["steps"])),
        ("particles_created", stats.particles_created, int(ref_stats["particles_created"])),
        ("pile_particle_count", repose.pile_particle_count, int(ref["pile_particle_count"])),
        ("pile_mass_kg", repose.pile_mass_kg, ref["pile_mass_kg"]),
        ("angle_of_repose_deg", repose.angle_of_repose_deg, ref["angle_of_repose_deg"]),
        ("bulk_density_kg_m3", repose.bulk_density_kg_m3, ref["bulk_density_kg_m3"]),
    ]
    for name, got, want in pairs:
        assert got == want, f"{name}: resumed {got} != uninterrupted {want}"
    print(f"resume test: killed at >= 0.1 s, resumed from t = {stats.resumed_from_s:.4f} s; angle "
          f"{repose.angle_of_repose_deg:.4f} deg, {repose.pile_particle_count} grains, {stats.steps} steps: "
          "equal to the uninterrupted run")


if __name__ == "__main__":
    sys.exit(main())
