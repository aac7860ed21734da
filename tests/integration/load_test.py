"""Load on loopback: 50 concurrent clients submit 2,000 tiny jobs while 100
watchers connect to random jobs and drop at random moments. Every job finishes
exactly once, and the daemon's memory stays bounded (its peak is printed)."""
import os
import random
import sys
import tempfile
import threading
import time

import grpc

from snowpile_daemon import Daemon, all_jobs, rpc, spec, svc, wait_for

CLIENTS, JOBS, WATCHERS = 50, 2000, 100
PEAK_RSS_LIMIT_MIB = 128  # 43 MiB measured; a leak of 40 kB a job over 2,000 jobs would cross it


def main():
    tmp = tempfile.mkdtemp(prefix="snowpile-load-")
    daemon = Daemon(os.path.join(tmp, "load.db"), "--workers", "2").start()
    submitted, errors = [], []
    lock = threading.Lock()
    done = threading.Event()

    def client(c):
        stub = rpc.SnowpileStub(grpc.insecure_channel(daemon.address))
        for k in range(JOBS // CLIENTS):
            s = spec({"impact": {"normal_speed_m_s": 0.1 + 1e-4 * (c * (JOBS // CLIENTS) + k)}})
            try:
                job_id = stub.SubmitJob(svc.SubmitJobRequest(spec=s), timeout=60).job_id
                with lock:
                    submitted.append(job_id)
            except grpc.RpcError as e:
                errors.append(e.details())

    watched = [0]

    def watcher(w):
        rng = random.Random(w)
        stub = rpc.SnowpileStub(grpc.insecure_channel(daemon.address))
        while not done.is_set():
            with lock:
                job_id = rng.choice(submitted) if submitted else 0
            if not job_id:
                time.sleep(0.01)
                continue
            stream = stub.WatchJob(svc.WatchJobRequest(job_id=job_id), timeout=10)
            try:
                for _ in range(rng.randint(0, 3)):  # drop after a random number of events
                    next(stream)
            except (StopIteration, grpc.RpcError):
                pass
            stream.cancel()
            watched[0] += 1
            time.sleep(rng.uniform(0.0, 0.05))

    t0 = time.time()
    watchers = [threading.Thread(target=watcher, args=(w,), daemon=True) for w in range(WATCHERS)]
    clients = [threading.Thread(target=client, args=(c,), daemon=True) for c in range(CLIENTS)]
    for t in watchers + clients:
        t.start()
    for t in clients:
        t.join()
    submit_s = time.time() - t0
    assert not errors, f"{len(errors)} submissions failed, e.g. {errors[0]}"
    assert len(set(submitted)) == JOBS, f"{len(set(submitted))} distinct ids for {JOBS} submissions"
    wait_for("every job to finish", lambda: all(j.state == svc.SUCCEEDED for j in all_jobs(daemon.stub)), 300, 0.5)
    finish_s = time.time() - t0
    done.set()
    for t in watchers:
        t.join()
    jobs = all_jobs(daemon.stub)
    assert len(jobs) == JOBS, f"{len(jobs)} jobs stored for {JOBS} submissions"
    for j in jobs:
        log = daemon.stub.GetJob(svc.GetJobRequest(job_id=j.id), timeout=30).log
        assert sum(line == "info: started" for line in log) == 1 and sum(
            line.endswith("succeeded") for line in log) == 1, f"job {j.id} log: {list(log)}"
    peak_mib = daemon.peak_rss_kib() / 1024
    daemon.stop()
    print(f"load test: {CLIENTS} clients submitted {JOBS} jobs in {submit_s:.1f} s, all finished once by "
          f"{finish_s:.1f} s; {watched[0]} watch streams opened and dropped by {WATCHERS} watchers; "
          f"daemon peak RSS {peak_mib:.0f} MiB")
    assert peak_mib < PEAK_RSS_LIMIT_MIB, f"peak RSS {peak_mib:.0f} MiB above {PEAK_RSS_LIMIT_MIB} MiB"


if __name__ == "__main__":
    sys.exit(main())
