"""Starts and stops a real snowpiled for the integration tests, with stubs
generated from the protos at build time (build/python)."""
import json
import os
import re
import signal
import subprocess
import sys
import time

BUILD = os.environ.get("SNOWPILE_BUILD_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "build"))
SOURCE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
sys.path.insert(0, os.path.join(BUILD, "python"))

import grpc  # noqa: E402
from google.protobuf import json_format  # noqa: E402
from snowpile.v1 import service_pb2 as svc  # noqa: E402,F401
from snowpile.v1 import service_pb2_grpc as rpc  # noqa: E402
from snowpile.v1 import spec_pb2  # noqa: E402

DAEMON = os.path.join(BUILD, "server", "app", "snowpiled")
CLI = os.path.join(BUILD, "client", "snowpile")


def spec(json_text_or_dict):
    text = json_text_or_dict if isinstance(json_text_or_dict, str) else json.dumps(json_text_or_dict)
    return json_format.Parse(text, spec_pb2.JobSpec())


def preset(name):
    with open(os.path.join(SOURCE, "presets", name + ".json")) as f:
        return json.load(f)


class Daemon:
    """One snowpiled on a free loopback port; restartable on the same database."""

    def __init__(self, db, *extra, listen="127.0.0.1:0", env=None):
        self.db, self.extra, self.listen, self.env = db, list(extra), listen, env
        self.proc = None
        self.address = None

    def start(self, timeout_s=20):
        args = [DAEMON, "--listen", self.listen, "--db", self.db, "--log-level", "warn", *self.extra]
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=self.env)
        deadline = time.time() + timeout_s
        line = self.proc.stdout.readline()
        m = re.search(r"listening on (\S+)", line)
        if not m:
            self.proc.kill()
            raise RuntimeError("snowpiled did not start: " + line + self.proc.stderr.read())
        self.address = m.group(1)
        channel = grpc.insecure_channel(self.address)
        grpc.channel_ready_future(channel).result(timeout=max(1.0, deadline - time.time()))
        self.channel = channel
        self.stub = rpc.SnowpileStub(channel)
        return self

    @property
    def pid(self):
        return self.proc.pid

    def kill9(self):
        self.channel.close()
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait()

    def stop(self):
        if self.proc and self.proc.poll() is None:
            self.channel.close()
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def peak_rss_kib(self):
        with open(f"/proc/{self.pid}/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
        return 0


def wait_for(what, predicate, timeout_s, interval_s=0.1):
    deadline = time.time() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        if time.time() > deadline:
            raise AssertionError("timed out waiting for " + what)
        time.sleep(interval_s)


def all_jobs(stub):
    jobs, after = [], 0
    while True:
        page = stub.ListJobs(svc.ListJobsRequest(page_size=10000, page_after_id=after), timeout=30)
        jobs += page.jobs
        if page.next_page_after_id == 0:
            return jobs
        after = page.next_page_after_id
