"""The QuadriFlow benchmark's machinery (scripts/bench_quadriflow.py, docs/benchmarks-quadriflow.md) on
one small CGAL mesh at about 500 quads: both tools give a row from their jobs (each a background Blender
of its own), ours a closed quad mesh near the target with its stages timed, QuadriFlow success or a
stated failure; the report renders them.  No timing is asserted (the machine is shared)."""

import os
import sys
import unittest

import numpy as np

import helpers

sys.path.insert(0, os.path.join(helpers.ROOT, "scripts"))
import bench_quadriflow as bench  # noqa: E402
import bench_report  # noqa: E402
import benchlib  # noqa: E402

PYTHON = "/usr/bin/python3"     # the system Python Blender runs (numpy for benchlib)
MODEL, TARGET = "eight", 500
SAMPLES = 20000


class BenchRows(unittest.TestCase):
    rows = None

    def setUp(self):
        helpers.require_native(self)
        mesh = helpers.require_mesh(self, MODEL + ".off")
        skeleton = os.path.join(helpers.SKELETON_DIR, MODEL + ".json")
        if BenchRows.rows is None:       # one pair of runs serves every test of the class
            source = {"mesh": mesh, "skeleton": skeleton}
            BenchRows.rows = {tool: bench.job(tool, MODEL, source, TARGET, SAMPLES, timeout=600)
                              for tool in (bench.OURS, bench.QUADRIFLOW)}

    def test_ours_succeeds_near_the_target(self):
        row = self.rows[bench.OURS]
        self.assertEqual(row["result"], "yes", row)
        self.assertLessEqual(abs(row["quads"] - TARGET), 0.1 * TARGET)
        self.assertEqual(row["other_faces"], 0)
        validity = row["metrics"]["validity"]
        self.assertTrue(validity["closed"] and validity["manifold"])
        self.assertEqual(validity["genus"], 2)
        self.assertGreater(row["metrics"]["quad_mesh_stretch"]["l2_normalized"], 1.0)
        self.assertLess(row["metrics"]["distance"]["hausdorff_relative"], 0.05)

    def test_ours_times_every_stage_including_blender(self):
        stages = self.rows[bench.OURS]["stages"]
        for name in ("read from Blender", "parameterize", "resample", "write-back"):
            self.assertIn(name, stages)
        self.assertTrue(all(t >= 0.0 for t in stages.values()), stages)
        # The stages are disjoint parts of the timed call (no assertion on how long anything takes).
        self.assertLessEqual(sum(stages.values()), self.rows[bench.OURS]["wall_seconds"] + 1e-3)

    def test_quadriflow_reports_success_or_a_stated_failure(self):
        row = self.rows[bench.QUADRIFLOW]
        self.assertIn("wall_seconds", row, row)
        if row["result"] == "yes":
            self.assertGreater(row["quads"], 0)
            self.assertEqual(row["other_faces"], 0)
            self.assertTrue(row["metrics"]["validity"]["closed"])
        else:
            self.assertRegex(row["result"], r"^no: \S")

    def test_memory_is_measured_in_the_child(self):
        for row in self.rows.values():
            self.assertGreater(row["before_mb"], 10.0, row)
            self.assertGreaterEqual(row["peak_mb"], row["before_mb"], row)
            self.assertGreater(row["cpu_seconds"], 0.0, row)
            self.assertGreater(row["minor_faults"], 0, row)

    def test_report_has_both_rows_and_the_targets(self):
        class Args:
            samples = SAMPLES
            scaling_model = MODEL
            repeats = 1
        env = {"command": "test", "when": "now", "commit": "x", "blender": "3.4", "cpus": 2,
               "load": (0.0, 0.0, 0.0), "load_after": (0.0, 0.0, 0.0)}
        text = bench_report.report(Args, env, list(self.rows.values()), [])
        self.assertIn("| %s | PolyPipe | %d | yes |" % (MODEL, TARGET), text)
        self.assertIn("| %s | QuadriFlow | %d |" % (MODEL, TARGET), text)
        self.assertIn("## Targets (issue #5)", text)


class JobArena(unittest.TestCase):
    """The core's memory in Blender comes from the job arena's huge pages (job_arena.h): the same job in
    two fresh Blenders, with and without it, faults far fewer pages with it and makes the same quads."""

    def test_fewer_page_faults_and_the_same_quads(self):
        helpers.require_native(self)
        with open("/sys/kernel/mm/transparent_hugepage/enabled") as fh:
            if "[never]" in fh.read():
                self.skipTest("transparent huge pages are off")
        source = {"mesh": helpers.require_mesh(self, MODEL + ".off"),
                  "skeleton": os.path.join(helpers.SKELETON_DIR, MODEL + ".json")}
        on, off = (bench.job(bench.OURS, MODEL, source, TARGET, SAMPLES, timeout=600, job_arena=arena)
                   for arena in (True, False))
        self.assertEqual((on["result"], off["result"]), ("yes", "yes"), (on, off))
        self.assertLess(on["minor_faults"], off["minor_faults"] / 2, (on, off))   # eight: 547 -> 101 in the core
        self.assertEqual(on["quads"], off["quads"])
        self.assertEqual(on["metrics"]["distance"], off["metrics"]["distance"])   # same surface, bit for bit


class IsolatedJobs(unittest.TestCase):
    def test_a_crashing_job_is_a_row(self):
        row = benchlib.run_isolated(lambda _result: [PYTHON, "-c", "import os; os.abort()"], timeout=60)
        self.assertEqual(row, {"error": "crashed (SIGABRT)"})

    def test_a_raising_job_names_the_error(self):
        row = benchlib.run_isolated(_python_job("def work(state): raise ValueError('bad input')",
                                                "benchlib.measure(lambda: None, work, None, sys.argv[1])"),
                                    timeout=60)
        self.assertEqual(row, {"error": "ValueError: bad input"})

    def test_a_job_measures_its_peak(self):
        row = benchlib.run_isolated(_python_job("benchlib.measure(lambda: None, lambda s: bytearray(200 << 20), "
                                                "lambda s, m: {'n': len(m)}, sys.argv[1])"), timeout=60)
        self.assertEqual(row["n"], 200 << 20)
        self.assertGreater(row["peak_mb"] - row["before_mb"], 190)


def _python_job(*lines):
    """A command for benchlib.run_isolated: these lines of Python (benchlib imported, the result path in
    sys.argv[1])."""
    code = "\n".join(["import sys", "sys.path.insert(0, %r)" % os.path.join(helpers.ROOT, "scripts"),
                      "import benchlib"] + list(lines))
    return lambda result: [PYTHON, "-c", code, result]


class SplitTriangles(unittest.TestCase):
    def test_keeps_the_surface_and_its_topology(self):
        V, faces = helpers.read_off(helpers.require_mesh(self, "eight.off"))
        F = np.array(faces)
        area = _area(V, F)
        for n in (2, 3):
            V2, F2 = benchlib.split_triangles(V, F, n)
            self.assertEqual(len(F2), n * n * len(F))
            self.assertAlmostEqual(_area(V2, F2), area, places=9)
            edges = np.unique(np.sort(np.concatenate([F2[:, [0, 1]], F2[:, [1, 2]], F2[:, [2, 0]]]), axis=1),
                              axis=0)
            self.assertEqual(len(V2) - len(edges) + len(F2), -2)     # genus 2 still, every point used
            self.assertEqual(len(np.unique(F2)), len(V2))

    def test_factor_for_a_target(self):
        self.assertEqual(benchlib.split_factor_for(10000, 1000000), 10)
        self.assertEqual(benchlib.split_factor_for(10000, 100000), 3)
        self.assertEqual(benchlib.split_factor_for(10000, 5000), 1)


class MedianRow(unittest.TestCase):
    def test_the_median_run_of_those_that_succeeded(self):
        rows = [{"result": "yes", "wall_seconds": w, "quads": i} for i, w in enumerate((3.0, 1.0, 2.0))]
        rows.append({"result": "no: timed out", "wall_seconds": 0.1})
        row = bench.median_row(rows)
        self.assertEqual((row["wall_seconds"], row["quads"]), (2.0, 2))     # one whole run, not a mix
        self.assertEqual(row["runs_wall_seconds"], [3.0, 1.0, 2.0, 0.1])
        self.assertEqual(bench.median_row(rows[1:3])["wall_seconds"], 1.0)  # even count: the lower middle

    def test_a_failure_when_every_run_failed(self):
        rows = [{"result": "no: crashed"}, {"result": "no: timed out", "wall_seconds": 5.0}]
        self.assertTrue(bench.median_row(rows)["result"].startswith("no: "))


def _area(V, F):
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1).sum()


if __name__ == "__main__":
    unittest.main()
