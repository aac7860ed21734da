#!/usr/bin/env python3
"""A/B speed on a late state of the whole thesis pour: builds resume a copy of the
checkpoint that tests/bench/thesis_full.sh keeps, in turn, and each reports the
simulated time it advances a wall second from the same state. The pile of a late
checkpoint (19,000 grains at 0.6 s) is the workload of the hours the preset takes,
which the short runs from the start of the pour (mostly falling grains) are not.

    tests/bench/thesis_resume_ab.py RUN_DIR BIN_DIR [BIN_DIR ...] [--seconds 120] [--rounds 2]

Each BIN_DIR holds `snowpiled` and `snowpile` (for example a copy of a build's
server/app/snowpiled and client/snowpile). The runs go in the order A B ... then
reversed, `--rounds` times, each in a daemon of its own on 127.0.0.1
($SNOWPILE_AB_PORT, default 50072) with a temporary copy of RUN_DIR's database and
checkpoint; RUN_DIR is only read. Stop the run that owns RUN_DIR first (SIGTERM
after a fresh checkpoint; thesis_full.sh resumes it), or it shares the cores."""
import argparse
import json
import os
import shutil
import signal
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import time

PORT = int(os.environ.get("SNOWPILE_AB_PORT", "50072"))
SERVER = f"127.0.0.1:{PORT}"


def job_progress(cli, job):
    """(state, simulated time, reported steps/s) of the job, or None while the daemon is not up."""
    try:
        out = subprocess.run([cli, "status", job, "--server", SERVER, "--json"], capture_output=True, text=True,
                             timeout=30)
    except subprocess.TimeoutExpired:
        return None
    if out.returncode != 0:
        return None
    d = json.loads(out.stdout)
    return d["state"], d.get("progress", {}).get("simulated_time_s", 0.0), d.get("progress", {}).get("steps_per_s")


def progress_now(cli, job):
    """job_progress of a daemon that is up, asked again if one call fails."""
    for _ in range(10):
        p = job_progress(cli, job)
        if p:
            return p
        time.sleep(0.5)
    raise RuntimeError(f"the daemon on {SERVER} stopped answering")


def copy_state(run_dir, job, work):
    # The database through SQLite's backup (it may be open in a daemon), the
    # checkpoint as a file (written whole and renamed into place).
    src = sqlite3.connect(f"file:{os.path.join(run_dir, 'snowpile.db')}?mode=ro", uri=True)
    dst = sqlite3.connect(os.path.join(work, "snowpile.db"))
    src.backup(dst)
    src.close()
    dst.close()
    os.makedirs(os.path.join(work, "output", job))
    shutil.copy(os.path.join(run_dir, "output", job, "checkpoint.bin"), os.path.join(work, "output", job))


def run_one(run_dir, job, bin_dir, seconds):
    cli = os.path.join(bin_dir, "snowpile")
    with tempfile.TemporaryDirectory(prefix="snowpile-ab-") as work:
        copy_state(run_dir, job, work)
        log = open(os.path.join(work, "daemon.out"), "w")
        daemon = subprocess.Popen([os.path.join(bin_dir, "snowpiled"), "--listen", SERVER, "--db",
                                   os.path.join(work, "snowpile.db")], stdout=log, stderr=subprocess.STDOUT)
        try:
            # The daemon requeues the job and resumes it from the checkpoint; wait
            # for the first progress past the resumed time.
            start = None
            deadline = time.time() + 300
            while time.time() < deadline:
                p = job_progress(cli, job)
                if p and p[0] == "RUNNING":
                    if start is None:
                        start = p[1]
                    elif p[1] > start:
                        break
                time.sleep(1)
            else:
                log.flush()
                tail = open(os.path.join(work, "daemon.out")).read()[-2000:]
                raise RuntimeError(f"{bin_dir}: the job did not resume within 300 s; the daemon said:\n{tail}")
            t0, (_, sim0, _) = time.time(), progress_now(cli, job)
            time.sleep(seconds)
            t1, (_, sim1, reported_steps_per_s) = time.time(), progress_now(cli, job)
        finally:
            daemon.send_signal(signal.SIGKILL)
            daemon.wait()
            log.close()
    return sim0, (sim1 - sim0) / (t1 - t0), reported_steps_per_s


def ms_a_minute(simulated_s_a_wall_s):
    """Simulated milliseconds a wall minute, the unit every line prints."""
    return simulated_s_a_wall_s * 60e3


def refuse(reason):
    """Bad input: the reason on stderr, exit status 2 (as the CLI's)."""
    print(f"thesis_resume_ab.py: {reason}", file=sys.stderr)
    sys.exit(2)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir")
    ap.add_argument("bin_dirs", nargs="+")
    ap.add_argument("--seconds", type=float, default=120.0, help="wall seconds each build runs (default 120)")
    ap.add_argument("--rounds", type=int, default=2, help="rounds of A B ... B A (default 2)")
    args = ap.parse_args()
    job_file = os.path.join(args.run_dir, "job.id")
    if not os.path.exists(job_file):
        refuse(f"{job_file}: no such file (RUN_DIR is a folder of tests/bench/thesis_full.sh)")
    job = open(job_file).read().strip()
    if not os.path.exists(os.path.join(args.run_dir, "output", job, "checkpoint.bin")):
        refuse(f"{args.run_dir} holds no checkpoint of job {job}")
    for b in args.bin_dirs:
        for exe in ("snowpiled", "snowpile"):
            if not os.access(os.path.join(b, exe), os.X_OK):
                refuse(f"{b}/{exe}: not an executable")
    rates = {b: [] for b in args.bin_dirs}
    order = args.bin_dirs + args.bin_dirs[::-1]
    for r in range(args.rounds):
        for b in order:
            sim0, rate, steps_per_s = run_one(args.run_dir, job, b, args.seconds)
            rates[b].append(rate)
            print(f"round {r + 1}: {b}: from {sim0:.4f} s, {ms_a_minute(rate):.3f} simulated ms a wall minute"
                  f" ({steps_per_s:.0f} steps/s as reported)", flush=True)
    base = statistics.median(rates[args.bin_dirs[0]])
    for b, rs in rates.items():
        m = statistics.median(rs)
        print(f"{b}: median {ms_a_minute(m):.3f} simulated ms a wall minute over {len(rs)} runs "
              f"({ms_a_minute(min(rs)):.3f}-{ms_a_minute(max(rs)):.3f}), {m / base:.3f}x the first")


if __name__ == "__main__":
    main()
