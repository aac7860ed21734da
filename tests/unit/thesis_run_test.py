#!/usr/bin/env python3
"""The whole thesis run's summary and projection (tests/bench/thesis_run.py) on a
progress.log written here with a known cost: a + b t CPU seconds a simulated
millisecond while the daemon holds both cores, half again as much over a span where
other work holds one, a restart and a paused machine."""
import os
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ET

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
sys.path.insert(0, os.path.join(ROOT, "tests", "bench"))
import thesis_run as tr  # noqa: E402
SVG = "{http://www.w3.org/2000/svg}"
A, B = 20.0, 100.0  # CPU s a simulated ms: 20 + 100 t


def cost(t0, t1):
    """CPU seconds from t0 to t1 (s) at A + B t CPU s a ms."""
    return 1000.0 * (A * (t1 - t0) + B * (t1 ** 2 - t0 ** 2) / 2)


class Log:
    def __init__(self):
        self.lines, self.t, self.sim, self.cpu, self.busy = [], 1.8e9, 0.1, 0.0, 0.0

    def advance(self, pid, d_sim, share=2.0, inflation=1.0, other_cpu=0.0, pause_s=0.0):
        work = cost(self.sim, self.sim + d_sim) * inflation
        self.t += work / share + pause_s
        self.sim += d_sim
        self.cpu += work
        self.busy += work + other_cpu
        self.lines.append(f"{self.t:.3f} RUNNING {self.sim!r} {int(self.sim * 30000)} height={0.02 * self.sim!r} "
                          f"cpu={self.cpu:.6f} busy={self.busy:.6f} pid={pid} load=2.00")

    def restart(self, pid):
        """A new daemon, stopped right after a checkpoint (as SIGTERM does): it resumes at the
        same simulated time, and its CPU clock starts at zero."""
        self.cpu = 0.0
        self.t += 30.0
        self.lines.append(f"{self.t:.3f} RUNNING {self.sim!r} {int(self.sim * 30000)} cpu=0 "
                          f"busy={self.busy:.6f} pid={pid} load=0.50")

    def write(self, directory):
        path = os.path.join(directory, "progress.log")
        with open(path, "w") as f:
            f.write("1799999000 RUNNING None None cpu=NA pid= load=0.1\n")
            f.write("\n".join(self.lines) + "\n")
        return path


def a_run():
    log = Log()
    log.lines.append(f"{log.t:.3f} RUNNING {log.sim!r} 3000 cpu=0 busy=0 pid=11 load=0.1")
    for _ in range(30):
        log.advance("11", 0.002)
    for _ in range(10):  # another job holds a core: the run's CPU seconds are inflated
        log.advance("11", 0.001, share=1.0, inflation=1.5, other_cpu=20.0)
    log.restart("22")
    for _ in range(40):
        log.advance("22", 0.002)
    log.advance("22", 0.002, pause_s=600.0)  # the machine paused: not counted, and it ends a span
    for _ in range(20):
        log.advance("22", 0.002)
    return log


class ThesisRun(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.log = a_run()
        self.rows = tr.read_log(self.log.write(self.dir.name))

    def tearDown(self):
        self.dir.cleanup()

    def test_a_quiet_span_reads_the_cost_at_its_middle_and_a_busy_span_is_marked(self):
        spans = tr.spans(self.rows)
        quiet = [s for s in spans if s["share"] >= tr.QUIET_SHARE]
        busy = [s for s in spans if s["share"] < tr.QUIET_SHARE]
        self.assertEqual(len(busy), 1)
        self.assertAlmostEqual(busy[0]["share"], 1.0, places=9)
        self.assertEqual(len(quiet), 3 + 4 + 2)
        for s in quiet:
            self.assertAlmostEqual(s["share"], 2.0, places=6)
            self.assertAlmostEqual(s["cpu_s_per_ms"], A + B * s["mid"], places=6)
        for s in spans:  # no span reaches across the restart or the pause
            self.assertLessEqual(s["sim1"] - s["sim0"], 0.02 + 1e-12)

    def test_the_projection_holds_the_latest_cost_and_integrates_the_line_to_the_end(self):
        now, end = self.rows[-1]["sim"], 1.5
        p = tr.project(tr.spans(self.rows), now, end, fit_span_s=1.0)
        self.assertAlmostEqual(p["a"], A, places=6)  # the busy span's inflated cost is not fitted
        self.assertAlmostEqual(p["b"], B, places=6)
        self.assertAlmostEqual(p["line_cpu_s"], cost(now, end), delta=1e-6 * cost(now, end))
        middle = tr.spans(self.rows)[-2]  # the cost grows here, so the median of the last three is the middle one
        self.assertAlmostEqual(p["held_cpu_s"], (end - now) * 1000.0 * (A + B * middle["mid"]),
                               places=3)
        self.assertLess(p["held_cpu_s"], p["line_cpu_s"])

    def test_the_summary_counts_each_daemon_apart_and_leaves_the_pause_out(self):
        segments = tr.daemons(self.rows)
        self.assertEqual(list(segments), ["11", "22"])
        self.assertEqual(segments["22"]["gaps"], 1)
        self.assertEqual(segments["11"]["gaps"], 0)
        self.assertAlmostEqual(segments["11"]["other"], 10 * 20.0, places=3)
        paused = [float(line.split()[0]) for line in self.log.lines if "pid=22" in line]
        whole = paused[-1] - paused[0]
        self.assertAlmostEqual(segments["22"]["wall"], whole - (paused[41] - paused[40]), places=3)
        text = "\n".join(tr.summary_lines(self.rows, 1.5, 0.3))
        self.assertIn("daemon 22:", text)
        self.assertIn("h more of two threads", text)

    def test_without_a_recent_quiet_span_it_says_so_and_projects_nothing(self):
        log = Log()
        log.lines.append(f"{log.t:.3f} RUNNING {log.sim!r} 3000 cpu=0 busy=0 pid=5 load=0.1")
        for _ in range(20):
            log.advance("5", 0.001, share=1.0, inflation=1.5)
        rows = tr.read_log(log.write(self.dir.name))
        self.assertIsNone(tr.project(tr.spans(rows), rows[-1]["sim"], 1.5))
        self.assertIn("no projection", tr.summary_lines(rows, 1.5, 0.3)[-1])

    def test_the_plot_draws_each_span_with_quiet_ones_in_blue(self):
        path = os.path.join(self.dir.name, "cost.svg")
        tr.write_plot(self.rows, 1.5, 0.3, path)
        circles = ET.parse(path).getroot().findall(f"{SVG}circle")
        spans = tr.spans(self.rows)
        self.assertEqual(len(circles), len(spans))
        blue = [c for c in circles if c.get("fill") == "#0969da"]
        self.assertEqual(len(blue), sum(s["share"] >= tr.QUIET_SHARE for s in spans))
        # A costlier span sits higher (SVG y grows downwards).
        ys = [float(c.get("cy")) for c in blue]
        self.assertEqual(ys, sorted(ys, reverse=True))

    def test_the_plot_is_titled_as_asked_and_the_title_escaped(self):
        path = os.path.join(self.dir.name, "cost.svg")
        tr.write_plot(self.rows, 1.5, 0.3, path)
        title = lambda: ET.parse(path).getroot().find(f"{SVG}text").text
        self.assertTrue(title().startswith("The whole thesis preset (two threads)"))
        tr.write_plot(self.rows, 1.5, 0.3, path, "Step 1 & held drag <E>")
        self.assertTrue(title().startswith("Step 1 & held drag <E> (two threads)"))

    def test_a_finished_run_is_plotted_without_a_projection(self):
        path = os.path.join(self.dir.name, "cost.svg")
        dashed = lambda: [l for l in ET.parse(path).getroot().findall(f"{SVG}line") if l.get("stroke-dasharray")]
        tr.write_plot(self.rows, 1.5, 0.3, path)
        self.assertEqual(len(dashed()), 2)  # the run goes on: the cost held, and the fitted line
        end_s = self.rows[-1]["sim"]  # the same run, read as one whose stop is where it is now
        tr.write_plot(self.rows, end_s, 0.3, path)
        self.assertEqual(dashed(), [])
        self.assertIn("the run finished", ET.tostring(ET.parse(path).getroot(), encoding="unicode"))
        self.assertFalse(any("more of two threads" in line for line in tr.summary_lines(self.rows, end_s, 0.3)))

    def test_a_run_that_stopped_at_the_hopper_is_finished_before_the_end_time(self):
        # A pile that stops growing, or a column stopped at the hopper
        # (repose.stop.stop_at_hopper), ends the pour early: its last line says
        # SUCCEEDED short of 1.5 s, and the summary projects nothing past it.
        now = self.rows[-1]
        self.assertIn(f"pile: {now['height'] * 1e3:.2f} mm high at {now['sim']:.4f} s",
                      "\n".join(tr.summary_lines(self.rows, 1.5, 0.3)))
        self.log.lines.append(self.log.lines[-1].replace(" RUNNING ", " SUCCEEDED "))
        rows = tr.read_log(self.log.write(self.dir.name))
        self.assertLess(rows[-1]["sim"], 1.5)
        self.assertTrue(tr.finished(rows, 1.5))
        self.assertFalse(any("more of two threads" in line for line in tr.summary_lines(rows, 1.5, 0.3)))


if __name__ == "__main__":
    unittest.main()
