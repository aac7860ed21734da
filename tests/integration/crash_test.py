"""kill -9 the daemon ten times at random moments while jobs run and results are
written; after each kill the database passes PRAGMA integrity_check, every
acknowledged job is present and no finished result changed; after each restart
the interrupted jobs run again, and in the end every job has succeeded once."""
import os
import random
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time

from snowpile_daemon import Daemon, all_jobs, preset, spec, svc, wait_for

KILLS = int(os.environ.get("SNOWPILE_CRASH_KILLS", "10"))
rng = random.Random(int(os.environ.get("SNOWPILE_CRASH_SEED", "20261214")))


def stored(db):
    con = sqlite3.connect(db)
    try:
        integrity = con.execute("PRAGMA integrity_check").fetchone()[0]
        jobs = {row[0]: row[1] for row in con.execute("SELECT id, state FROM jobs")}
        results = {row[0]: row[1] for row in con.execute("SELECT job_id, result_json FROM results")}
        return integrity, jobs, results
    finally:
        con.close()


def main():
    tmp = tempfile.mkdtemp(prefix="snowpile-crash-")
    db = os.path.join(tmp, "crash.db")
    daemon = Daemon(db, "--workers", "2", "--threads-per-job", "1", "--output-root", os.path.join(tmp, "out"),
                    "--checkpoint-interval-s", "0.3").start()
    acknowledged = set()
    finished = {}  # job id -> result JSON as stored when first seen finished
    pour = preset("quick")
    pour["repose"]["stop"]["max_time_s"] = 0.12
    lock = threading.Lock()
    up = threading.Event()
    done = threading.Event()

    def submit_impacts():
        # Tiny impact jobs without pause: at any kill, results are being written.
        speed = 0
        while not done.is_set():
            if not up.wait(0.1):
                continue
            speed += 1
            s = spec({"impact": {"normal_speed_m_s": 0.1 + 1e-5 * speed}})
            try:
                with lock:
                    stub = daemon.stub
                job_id = stub.SubmitJob(svc.SubmitJobRequest(spec=s), timeout=5).job_id
                with lock:
                    acknowledged.add(job_id)
            except Exception:  # the daemon was killed under the call: not acknowledged
                time.sleep(0.01)
            time.sleep(0.002)

    submitter = threading.Thread(target=submit_impacts, daemon=True)
    submitter.start()
    for kill in range(KILLS):
        if kill % 3 == 0:
            pour["seed"] = 100 + kill
            acknowledged.add(daemon.stub.SubmitJob(svc.SubmitJobRequest(spec=spec(pour)), timeout=30).job_id)
        up.set()
        time.sleep(rng.uniform(0.2, 1.5))
        with lock:
            up.clear()
            daemon.kill9()

        integrity, jobs, results = stored(db)
        assert integrity == "ok", f"kill {kill}: integrity_check says {integrity}"
        missing = acknowledged - set(jobs)
        assert not missing, f"kill {kill}: acknowledged jobs lost: {sorted(missing)[:10]}"
        for job_id, result in finished.items():
            assert results.get(job_id) == result, f"kill {kill}: the result of job {job_id} changed"
        for job_id, result in results.items():
            finished.setdefault(job_id, result)
        running = sum(1 for state in jobs.values() if state == "RUNNING")
        print(f"kill {kill + 1}: {len(jobs)} jobs, {len(results)} results, {running} interrupted while running")
        with lock:
            daemon.start()
    done.set()
    submitter.join()

    wait_for("every job to finish", lambda: all(j.state == svc.SUCCEEDED for j in all_jobs(daemon.stub)), 300)
    jobs = all_jobs(daemon.stub)
    assert acknowledged <= {j.id for j in jobs}, "an acknowledged job is missing"
    resumed = 0
    for j in jobs:
        full = daemon.stub.GetJob(svc.GetJobRequest(job_id=j.id), timeout=30)
        succeeded = [line for line in full.log if line.endswith("succeeded")]
        assert len(succeeded) == 1, f"job {j.id} finished {len(succeeded)} times: {list(full.log)}"
        resumed += any("resumed from its checkpoint" in line for line in full.log)
    daemon.stop()
    integrity, _, results = stored(db)
    assert integrity == "ok"
    assert len(results) == len(jobs)
    for job_id, result in finished.items():
        assert results[job_id] == result, f"the result of job {job_id} changed"
    print(f"crash test: {KILLS} kills, {len(acknowledged)} jobs all succeeded once, "
          f"{resumed} pours resumed from a checkpoint, integrity ok after every kill")


if __name__ == "__main__":
    try:
        main()
    except BaseException:
        subprocess.run(["pkill", "-KILL", "-f", tempfile.gettempdir() + "/snowpile-crash-"], check=False)
        raise
