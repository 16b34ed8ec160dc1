"""Tests of the Python module `cradle` (with estimate_files on a Dask LocalCluster
when python3-distributed is installed), run by ctest as

    PYTHONPATH=<build>/python CRADLE_TOOL=<build>/cradle CRADLE_DATA_DIR=data \
        python3 tests/python/test_cradle.py

The module's estimates must equal the tool's output files exactly; the files
are parsed here with float(), independently of the module.
"""
import csv
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import threading
import unittest

import numpy as np

import cradle

TOOL = os.environ["CRADLE_TOOL"]
DATA = os.environ["CRADLE_DATA_DIR"]
README = os.environ.get("CRADLE_README")

MODEL = os.path.join(DATA, "sample.yaml")
LOG = os.path.join(DATA, "sample_log.csv")
TRUTH = os.path.join(DATA, "sample_truth.csv")
ASYNC_MODEL = os.path.join(DATA, "sample_async.yaml")
ASYNC_LOG = os.path.join(DATA, "sample_async_log.csv")

STATE_KEYS = ["t"] + list(cradle.STATE_COLUMNS)
ESTIMATE_KEYS = STATE_KEYS + [c + "_std" for c in cradle.STATE_COLUMNS] + ["flags"]


def read_csv(path):
    """A CSV file as {column: list of floats}, NaN for an empty cell."""
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    header, body = rows[0], rows[1:]
    return {name: [float(r[i]) if r[i] != "" else math.nan for r in body]
            for i, name in enumerate(header)}


def run_tool(*args):
    subprocess.run([TOOL, *args], check=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def tool_estimate(model, log, mode, *extra):
    with tempfile.TemporaryDirectory() as work:
        out = os.path.join(work, "estimate.csv")
        run_tool("estimate", "--model", model, "--log", log, "--out", out,
                 "--mode", mode, "--quiet", *extra)
        return read_csv(out)


def write_sample_model(work, old, new, extra=""):
    """data/sample.yaml with `old` replaced once by `new` and `extra` appended,
    written into `work`; its path."""
    with open(MODEL) as f:
        text = f.read()
    assert old in text, old
    path = os.path.join(work, "model.yaml")
    with open(path, "w") as f:
        f.write(text.replace(old, new, 1) + extra)
    return path


def same(a, b):
    """Bit-for-bit equal float sequences (NaN equals NaN)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


class EstimateTest(unittest.TestCase):
    def assert_equals_tool(self, est, expected):
        self.assertEqual(list(est.keys()), ESTIMATE_KEYS)
        self.assertEqual(list(expected.keys()), ESTIMATE_KEYS)
        for key in ESTIMATE_KEYS:
            self.assertTrue(same(est[key], expected[key]), f"column {key} differs from the tool's")
        self.assertEqual(est["flags"].dtype, np.uint32)

    def estimate_sample(self, mode, **kwargs):
        model = cradle.load_model(MODEL)
        log = cradle.read_log(LOG)
        return cradle.estimate(model, log["t"], log["theta1"], log["theta2"], mode=mode, **kwargs)

    def test_batch_equals_tool(self):
        self.assert_equals_tool(self.estimate_sample("batch"),
                                tool_estimate(MODEL, LOG, "batch"))

    def test_online_equals_tool(self):
        self.assert_equals_tool(self.estimate_sample("online"),
                                tool_estimate(MODEL, LOG, "online"))

    def test_window_equals_tool_window(self):
        est = self.estimate_sample("fixed-lag", window=20)
        self.assert_equals_tool(est, tool_estimate(MODEL, LOG, "fixed-lag", "--window", "20"))
        # ... and the window matters.
        self.assertFalse(same(est["l1"], self.estimate_sample("fixed-lag")["l1"]))

    def test_direct_equals_tool(self):
        self.assert_equals_tool(self.estimate_sample("direct"),
                                tool_estimate(MODEL, LOG, "direct"))

    def test_moving_arms_equal_tool(self):
        model = cradle.load_model(ASYNC_MODEL)
        log = cradle.read_log(ASYNC_LOG)
        self.assertIn("x_rl", log)
        est = cradle.estimate(model, log["t"], log["theta1"], log["theta2"], mode="online",
                              x_rl=log["x_rl"], y_rl=log["y_rl"])
        self.assert_equals_tool(est, tool_estimate(ASYNC_MODEL, ASYNC_LOG, "online"))
        # Without the offsets the model's fixed one is used: a different estimate.
        fixed = cradle.estimate(model, log["t"], log["theta1"], log["theta2"], mode="online")
        self.assertFalse(same(est["l1"], fixed["l1"]))

    def test_warnings_are_runtime_warnings(self):
        log = cradle.read_log(LOG)
        with tempfile.TemporaryDirectory() as work:
            told = write_sample_model(work, "  theta_std: 0.01745", "  theta_std: 0.004")
            model = cradle.load_model(told)
        with self.assertWarnsRegex(RuntimeWarning, "readings of theta1 scatter"):
            cradle.estimate(model, log["t"], log["theta1"], log["theta2"])
        import warnings
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            self.estimate_sample("batch")
        self.assertEqual([str(w.message) for w in caught], [])

    def test_calibration_tolerances_widen_the_std(self):
        log = cradle.read_log(LOG)
        with tempfile.TemporaryDirectory() as work:
            told = write_sample_model(work, "  theta_std: 0.01745",
                                      "  theta_std: 0.01745\n  theta_bias_std: 0.005",
                                      "arm_radius_std: 0.002\narm_offset_std: [0.005, 0.005]\n")
            model = cradle.load_model(told)
            self.assertEqual(model.arm_radius_std, 0.002)
            self.assertEqual(model.arm_offset_std, (0.005, 0.005))
            self.assertEqual(model.theta_bias_std, 0.005)
            exact = cradle.estimate(cradle.load_model(MODEL), log["t"], log["theta1"],
                                    log["theta2"], mode="batch")
            for mode in ["batch", "online"]:
                est = cradle.estimate(model, log["t"], log["theta1"], log["theta2"], mode=mode)
                tool = tool_estimate(told, LOG, mode)
                for key in ESTIMATE_KEYS:
                    self.assertTrue(same(est[key], tool[key]), (mode, key))
            est = cradle.estimate(model, log["t"], log["theta1"], log["theta2"], mode="batch")
            self.assertTrue(same(est["l1"], exact["l1"]))
            self.assertTrue(all(a > b for a, b in zip(est["l1_std"], exact["l1_std"])))

    def test_lists_are_accepted(self):
        model = cradle.load_model(MODEL)
        log = cradle.read_log(LOG)
        n = 80
        from_arrays = cradle.estimate(model, log["t"][:n], log["theta1"][:n], log["theta2"][:n])
        from_lists = cradle.estimate(model, list(log["t"][:n]), list(log["theta1"][:n]),
                                     list(log["theta2"][:n]))
        for key in ESTIMATE_KEYS:
            self.assertTrue(same(from_arrays[key], from_lists[key]), key)

    def test_nan_readings(self):
        log = cradle.read_log(LOG)
        expected = read_csv(LOG)
        for key in ("t", "theta1", "theta2"):
            self.assertTrue(same(log[key], expected[key]), key)
        missing1 = np.isnan(log["theta1"])
        missing2 = np.isnan(log["theta2"])
        self.assertGreater(missing1.sum(), 10)  # the sample has 10 % dropouts
        est = self.estimate_sample("batch")
        for column in cradle.STATE_COLUMNS:
            self.assertTrue(np.all(np.isfinite(est[column])), column)
        flags = est["flags"]
        self.assertTrue(np.array_equal((flags & cradle.FLAGS["theta1_missing"]) != 0, missing1))
        self.assertTrue(np.array_equal((flags & cradle.FLAGS["theta2_missing"]) != 0, missing2))

        # A sensor silent for a while: the estimate stays finite and its std grows.
        theta1 = log["theta1"].copy()
        theta1[200:260] = math.nan
        model = cradle.load_model(MODEL)
        gap = cradle.estimate(model, log["t"], theta1, log["theta2"], mode="online")
        self.assertTrue(np.all(np.isfinite(gap["theta1"])))
        self.assertGreater(gap["theta1_std"][259], 2 * gap["theta1_std"][199])

    def test_bad_arrays_raise(self):
        model = cradle.load_model(MODEL)
        t = np.array([0.0, 0.01, 0.02])
        theta = np.array([2.3, 2.3, 2.3])
        with self.assertRaisesRegex(ValueError, r"row 2 \(t = 0\.01\).*strictly increasing"):
            cradle.estimate(model, [0.0, 0.01, 0.01], theta, theta - 1.5)
        with self.assertRaisesRegex(ValueError, "theta2 has 2 entries, t has 3"):
            cradle.estimate(model, t, theta, theta[:2])
        with self.assertRaisesRegex(ValueError, "degrees given"):
            cradle.estimate(model, t, theta * 57.3, theta)
        with self.assertRaisesRegex(ValueError, "not finite"):
            cradle.estimate(model, t, np.array([2.3, math.inf, 2.3]), theta - 1.5)
        with self.assertRaisesRegex(ValueError, "both x_rl and y_rl"):
            cradle.estimate(model, t, theta, theta - 1.5, x_rl=[-0.6] * 3)
        with self.assertRaisesRegex(ValueError, "mode 'smooth'"):
            cradle.estimate(model, t, theta, theta - 1.5, mode="smooth")
        with self.assertRaisesRegex(ValueError, "window_size"):
            cradle.estimate(model, t, theta, theta - 1.5, window=1)
        with self.assertRaisesRegex(ValueError, "1-D"):
            cradle.estimate(model, np.zeros((3, 1)), theta, theta - 1.5)


SLIPPING = os.path.join(DATA, "slipping.yaml")
FORCE_KEYS = ["N1", "N1_std", "N2", "N2_std", "F1", "F1_std", "F2", "F2_std",
              "mu1_required", "mu1_required_std", "mu2_required", "mu2_required_std",
              "p_slip1", "p_slip2"]


class ForcesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.TemporaryDirectory()
        cls.truth_path = os.path.join(cls.work.name, "truth.csv")
        cls.log_path = os.path.join(cls.work.name, "log.csv")
        run_tool("simulate", "--scenario", SLIPPING, "--truth", cls.truth_path,
                 "--log", cls.log_path)
        cls.model = cradle.load_model(SLIPPING)
        cls.log = cradle.read_log(cls.log_path)

    @classmethod
    def tearDownClass(cls):
        cls.work.cleanup()

    def tool_files(self, mode):
        out = os.path.join(self.work.name, "e.csv")
        forces = os.path.join(self.work.name, "f.csv")
        events = os.path.join(self.work.name, "v.csv")
        run_tool("estimate", "--model", SLIPPING, "--log", self.log_path, "--out", out,
                 "--mode", mode, "--quiet", "--forces", forces, "--events", events)
        return read_csv(forces), read_csv(events)

    def estimate(self, mode):
        return cradle.estimate(self.model, self.log["t"], self.log["theta1"],
                               self.log["theta2"], mode=mode, forces=True)

    def test_force_columns_equal_the_tools_file(self):
        self.assertTrue(self.model.has_object)
        self.assertEqual(self.model.slip_speed_threshold, 0.01)
        for mode in ["batch", "online", "fixed-lag", "direct"]:
            est = self.estimate(mode)
            forces, _ = self.tool_files(mode)
            self.assertEqual(list(forces.keys()), ["t"] + FORCE_KEYS + ["flags"])
            self.assertEqual(list(est.keys()), ESTIMATE_KEYS + FORCE_KEYS + ["force_flags"])
            self.assertTrue(same(est["t"], forces["t"]))
            for key in FORCE_KEYS:
                self.assertTrue(same(est[key], forces[key]), f"{mode}: {key} differs")
            self.assertTrue(same(est["force_flags"], forces["flags"]))
            self.assertEqual(est["force_flags"].dtype, np.uint32)
            self.assertTrue(np.all(np.isfinite(est["N1"])) and np.all(est["N1"] > 0))

    def test_slip_events_equal_the_tools_file(self):
        for mode in ["batch", "fixed-lag", "online"]:
            est = self.estimate(mode)
            _, events = self.tool_files(mode)
            episodes = cradle.slip_events(est, model=self.model)
            self.assertEqual(len(episodes), len(events["contact"]))
            self.assertEqual(len(episodes), 6)  # three per contact
            for i, episode in enumerate(episodes):
                self.assertEqual(list(episode.keys()), list(events.keys()))
                for key, value in episode.items():
                    self.assertTrue(same([float(value)], [events[key][i]]), f"{mode}: {key}")
            # The threshold: explicit over the model's, 0.01 without either.
            self.assertEqual(cradle.slip_events(est), episodes)
            self.assertLess(len(cradle.slip_events(est, threshold=1.0)), len(episodes))

    def test_evaluations_equal_the_tools_json(self):
        work = self.work.name
        paths = {name: os.path.join(work, name + ".csv")
                 for name in ("truth", "log", "forces_truth", "events_truth", "e", "f", "v")}
        run_tool("simulate", "--scenario", SLIPPING, "--truth", paths["truth"], "--log",
                 paths["log"], "--forces-truth", paths["forces_truth"], "--events-truth",
                 paths["events_truth"])
        run_tool("estimate", "--model", SLIPPING, "--log", paths["log"], "--out", paths["e"],
                 "--mode", "online", "--quiet", "--forces", paths["f"], "--events", paths["v"])
        tool = subprocess.run([TOOL, "evaluate", "--truth", paths["truth"], "--estimate",
                               paths["e"], "--forces-truth", paths["forces_truth"], "--forces",
                               paths["f"], "--events-truth", paths["events_truth"], "--events",
                               paths["v"], "--json"],
                              check=True, stdout=subprocess.PIPE, text=True)
        expected = json.loads(tool.stdout)
        forces = cradle.evaluate_forces(paths["forces_truth"], paths["f"])
        self.assertEqual(forces["rows"], expected["forces"]["rows"])
        self.assertEqual(forces["skipped"], expected["forces"]["skipped"])
        for section in ("groups", "columns"):
            self.assertEqual(list(forces[section]), list(expected["forces"][section]))
            for name, metrics in expected["forces"][section].items():
                for key, value in metrics.items():
                    self.assertEqual(forces[section][name][key], value, f"{name} {key}")
        truth = cradle.read_state(paths["truth"])
        events = cradle.evaluate_slip_events(paths["events_truth"], paths["v"],
                                             truth["t"][-1] - truth["t"][0])
        for key, value in expected["events"].items():
            if key in ("onset_delays", "distance_errors"):  # the lists' sizes
                self.assertEqual(len(events[key + ("_s" if key == "onset_delays" else "_m")]),
                                 value)
            elif value is None:
                self.assertTrue(math.isnan(events[key]), key)
            else:
                self.assertEqual(events[key], value, key)
        self.assertEqual(events["scored_episodes"], 6)
        with self.assertRaisesRegex(ValueError, paths["log"]):
            cradle.evaluate_forces(paths["forces_truth"], paths["log"])

    def test_forces_need_an_object(self):
        model = cradle.load_model(MODEL)
        self.assertFalse(model.has_object)
        log = cradle.read_log(LOG)
        with self.assertRaisesRegex(ValueError, "object:"):
            cradle.estimate(model, log["t"], log["theta1"], log["theta2"], forces=True)
        est = cradle.estimate(model, log["t"], log["theta1"], log["theta2"])
        self.assertNotIn("N1", est)
        self.assertIsInstance(cradle.slip_events(est), list)
        with self.assertRaises(ValueError):
            cradle.slip_events(est, threshold=-1.0)
        self.assertEqual(cradle.FORCE_FLAGS["contact1_opening"], 1)
        self.assertEqual(cradle.FORCE_FLAGS["inertial_not_negligible"], 32)


class FileErrorTest(unittest.TestCase):
    def test_bad_model_names_file_and_line(self):
        with tempfile.TemporaryDirectory() as work:
            path = os.path.join(work, "bad.yaml")
            with open(path, "w") as f:
                f.write("arm_radius: 0.10\narm_offset: [-0.60, 0.0]\n"
                        "link_lengths: [0.80, 0.80]\nsensor:\n  theta_sdt: 0.01\n")
            with self.assertRaises(ValueError) as raised:
                cradle.load_model(path)
            message = str(raised.exception)
            self.assertTrue(message.startswith(path + ":5:"), message)
            self.assertIn("theta_sdt", message)
            # The tool says the same.
            tool = subprocess.run([TOOL, "estimate", "--model", path, "--log", LOG, "--out",
                                   os.path.join(work, "e.csv")],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            self.assertEqual(tool.returncode, 1)
            self.assertEqual(tool.stderr.strip(), "cradle: error: " + message)

    def test_missing_files(self):
        with self.assertRaisesRegex(ValueError, "no_such_model.yaml"):
            cradle.load_model("no_such_model.yaml")
        with self.assertRaisesRegex(ValueError, "no_such_log.csv"):
            cradle.read_log("no_such_log.csv")

    def test_bad_log_names_file_and_line(self):
        with tempfile.TemporaryDirectory() as work:
            path = os.path.join(work, "bad.csv")
            with open(path, "w") as f:
                f.write("t,theta1,theta2\n0,2.3,0.8\n0.01,abc,0.8\n")
            with self.assertRaisesRegex(ValueError, "^" + re.escape(path) + ":3: .*theta1"):
                cradle.read_log(path)


class WindowEstimatorTest(unittest.TestCase):
    def test_rows_equal_online_estimate(self):
        model = cradle.load_model(ASYNC_MODEL)  # NaN readings and moving arms
        log = cradle.read_log(ASYNC_LOG)
        batch = cradle.estimate(model, log["t"], log["theta1"], log["theta2"], mode="online",
                                x_rl=log["x_rl"], y_rl=log["y_rl"])
        online = cradle.WindowEstimator(model)
        self.assertFalse(online.initialized)
        for k in range(len(log["t"])):
            row = online.update(log["t"][k], log["theta1"][k], log["theta2"][k],
                                log["x_rl"][k], log["y_rl"][k])
            self.assertEqual(list(row.keys()), ESTIMATE_KEYS)
            for key in ESTIMATE_KEYS:
                self.assertTrue(row[key] == batch[key][k] or
                                (math.isnan(row[key]) and math.isnan(batch[key][k])),
                                f"row {k}, {key}: {row[key]!r} != {batch[key][k]!r}")
        self.assertTrue(online.initialized)
        # window_size 0 (the default) is derived: online keeps 50 samples.
        self.assertEqual(online.window_samples, model.estimator["window_size"] or 50)
        self.assertEqual(online.estimate(), row)
        summary = online.summary()
        self.assertIn("iterations", summary)
        # The prior the data chose: a model name, q and reading std per angle.
        for name in summary["motion_model"]:
            self.assertIn(name, ("constant-velocity", "constant-acceleration"))
        self.assertTrue(all(q > 0 for q in summary["motion_psd"]))
        self.assertTrue(all(0 < s < 0.5 for s in summary["reading_std"]))
        self.assertEqual(model.estimator["motion_model"], "auto")

    def test_window_and_smoothed_samples(self):
        model = cradle.load_model(MODEL)
        log = cradle.read_log(LOG)
        online = cradle.WindowEstimator(model, window=10)
        for k in range(30):
            online.update(log["t"][k], log["theta1"][k], log["theta2"][k])
        self.assertEqual(online.window_samples, 10)
        oldest = online.estimate(0)
        self.assertEqual(oldest["t"], log["t"][20])
        self.assertEqual(online.estimate(9)["t"], log["t"][29])
        with self.assertRaises(IndexError):
            online.estimate(10)
        online.reset()
        self.assertFalse(online.initialized)
        self.assertEqual(online.window_samples, 0)

    def test_rejected_sample_leaves_estimator_unchanged(self):
        model = cradle.load_model(MODEL)
        log = cradle.read_log(LOG)
        online = cradle.WindowEstimator(model)
        for k in range(20):
            online.update(log["t"][k], log["theta1"][k], log["theta2"][k])
        before = online.estimate()
        with self.assertRaises(ValueError):
            online.update(log["t"][10], 2.3, 0.8)  # time goes back
        self.assertEqual(online.estimate(), before)
        # NaN readings: carried by the motion prior.
        row = online.update(log["t"][20], math.nan, math.nan)
        self.assertEqual(row["flags"] & 3, 3)
        self.assertTrue(math.isfinite(row["l1"]))

    def test_one_estimator_per_thread(self):
        model = cradle.load_model(MODEL)
        log = cradle.read_log(LOG)
        expected = cradle.estimate(model, log["t"], log["theta1"], log["theta2"], mode="online")
        results = [None] * 3

        def run(i):
            online = cradle.WindowEstimator(model)
            results[i] = [online.update(t, a, b)["l1"]
                          for t, a, b in zip(log["t"], log["theta1"], log["theta2"])]

        threads = [threading.Thread(target=run, args=(i,)) for i in range(len(results))]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        for result in results:
            self.assertTrue(same(result, expected["l1"]))

    def test_estimates_in_parallel_threads(self):
        # estimate() releases the GIL: batch solves of one log in several
        # threads at once give the serial result.
        model = cradle.load_model(MODEL)
        log = cradle.read_log(LOG)
        expected = cradle.estimate(model, log["t"], log["theta1"], log["theta2"])
        results = [None] * 4

        def run(i):
            results[i] = cradle.estimate(model, log["t"], log["theta1"], log["theta2"])

        threads = [threading.Thread(target=run, args=(i,)) for i in range(len(results))]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        for result in results:
            for key in ESTIMATE_KEYS:
                self.assertTrue(same(result[key], expected[key]), key)


class SimulateEvaluateTest(unittest.TestCase):
    def test_simulate_reproduces_bundled_sample(self):
        truth, log = cradle.simulate(MODEL)  # the scenario's own seed
        expected_log = read_csv(LOG)
        expected_truth = read_csv(TRUTH)
        self.assertEqual(list(log.keys()), ["t", "theta1", "theta2"])
        for key in log:
            self.assertTrue(same(log[key], expected_log[key]), key)
        self.assertEqual(list(truth.keys()), STATE_KEYS)
        for key in truth:
            self.assertTrue(same(truth[key], expected_truth[key]), key)
        _, other = cradle.simulate(MODEL, seed=3)
        self.assertTrue(same(other["t"], log["t"]))
        self.assertFalse(same(other["theta1"], log["theta1"]))

    def test_simulate_moving_arms(self):
        truth, log = cradle.simulate(ASYNC_MODEL)
        self.assertIn("x_rl", log)
        self.assertTrue(same(log["x_rl"], read_csv(ASYNC_LOG)["x_rl"]))

    def test_simulate_errors(self):
        with self.assertRaisesRegex(ValueError, "no_such_scenario.yaml"):
            cradle.simulate("no_such_scenario.yaml")

    def test_evaluate_equals_tool_json(self):
        truth = cradle.read_state(TRUTH)
        model = cradle.load_model(MODEL)
        log = cradle.read_log(LOG)
        est = cradle.estimate(model, log["t"], log["theta1"], log["theta2"])
        report = cradle.evaluate(truth, est)
        with tempfile.TemporaryDirectory() as work:
            out = os.path.join(work, "batch.csv")
            run_tool("estimate", "--model", MODEL, "--log", LOG, "--out", out, "--quiet")
            tool = subprocess.run([TOOL, "evaluate", "--truth", TRUTH, "--estimate", out,
                                   "--json"], check=True, stdout=subprocess.PIPE, text=True)
        expected = json.loads(tool.stdout)
        self.assertEqual(sorted(report), ["columns", "groups"])
        for section in ("groups", "columns"):
            self.assertEqual(list(report[section]), list(expected[section]))
            for name, metrics in expected[section].items():
                for key, value in metrics.items():
                    got = report[section][name][key]
                    if value is None:
                        self.assertTrue(math.isnan(got), f"{section} {name} {key}")
                    else:
                        self.assertEqual(got, value, f"{section} {name} {key}")
        # An independent RMSE.
        rmse = math.sqrt(np.mean((est["l1"] - truth["l1"]) ** 2))
        self.assertAlmostEqual(report["columns"]["l1"]["rmse"], rmse, delta=1e-12)
        self.assertGreater(report["groups"]["l"]["coverage_2sigma"], 0.9)

    def test_simulate_estimate_evaluate(self):
        truth, log = cradle.simulate(MODEL, seed=3)
        model = cradle.load_model(MODEL)
        batch = cradle.estimate(model, log["t"], log["theta1"], log["theta2"])
        direct = cradle.estimate(model, log["t"], log["theta1"], log["theta2"], mode="direct")
        batch_report = cradle.evaluate(truth, batch)
        direct_report = cradle.evaluate(truth, direct)
        self.assertLess(batch_report["groups"]["l_dot"]["rmse"],
                        0.1 * direct_report["groups"]["l_dot"]["rmse"])
        # A truth has no _std columns: no consistency figures.
        self.assertTrue(math.isnan(cradle.evaluate(truth, truth)["groups"]["l"]["mean_nees"]))
        self.assertEqual(cradle.evaluate(truth, truth)["groups"]["l"]["rmse"], 0.0)
        with self.assertRaisesRegex(ValueError, "rows"):
            cradle.evaluate(truth, {k: v[:-1] for k, v in batch.items()})
        with self.assertRaisesRegex(ValueError, "'_std' columns"):
            cradle.evaluate(truth, {k: v for k, v in batch.items() if k != "l1_std"})


def write_log(path, log):
    """A tactile log file: t, theta1, theta2, every value exact (repr), NaN empty."""
    with open(path, "w") as f:
        f.write("t,theta1,theta2\n")
        for row in zip(log["t"], log["theta1"], log["theta2"]):
            f.write(",".join("" if math.isnan(v) else repr(float(v)) for v in row) + "\n")


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


try:
    import distributed
except ImportError:  # optional: python3-distributed
    distributed = None


class EstimateFilesTest(unittest.TestCase):
    """estimate_files on an archive of 8 simulated logs and a bad one: every output is
    the tool's file, byte for byte; the bad log is reported by name."""

    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.TemporaryDirectory()
        work = cls.work.name
        cls.logs = []
        for seed in range(1, 9):
            _, log = cradle.simulate(MODEL, seed=seed)
            path = os.path.join(work, "logs", f"run{seed}.csv")
            os.makedirs(os.path.dirname(path), exist_ok=True)
            write_log(path, log)
            cls.logs.append(path)
        # Times going back at row 50: the reader refuses the file.
        _, log = cradle.simulate(MODEL, seed=9)
        log["t"][50] = log["t"][48]
        cls.bad = os.path.join(work, "logs", "backwards.csv")
        write_log(cls.bad, log)
        cls.expected = {}
        for path in cls.logs:
            out = os.path.join(work, "tool", os.path.basename(path))
            os.makedirs(os.path.dirname(out), exist_ok=True)
            run_tool("estimate", "--model", MODEL, "--log", path, "--out", out,
                     "--mode", "batch", "--quiet")
            cls.expected[path] = read_bytes(out)

    @classmethod
    def tearDownClass(cls):
        cls.work.cleanup()

    def check_archive(self, out_dir, **kwargs):
        archive = self.logs[:4] + [self.bad] + self.logs[4:]
        summary = cradle.estimate_files(archive, MODEL, out_dir, **kwargs)
        self.assertEqual(list(summary), archive)
        for path in self.logs:
            self.assertEqual(summary[path], "written")
            out = cradle.estimate_output_path(path, out_dir)
            self.assertEqual(os.path.basename(out),
                             os.path.splitext(os.path.basename(path))[0] + "_estimate.csv")
            self.assertEqual(read_bytes(out), self.expected[path], path)
        # The reader's message, naming the file and the line.
        self.assertTrue(summary[self.bad].startswith(self.bad + ":"), summary[self.bad])
        self.assertIn("increasing", summary[self.bad])
        # Nothing else in out_dir: no partial or temporary file.
        self.assertEqual(sorted(os.listdir(out_dir)),
                         sorted(os.path.basename(cradle.estimate_output_path(p, out_dir))
                                for p in self.logs))
        # Again: the written ones are skipped, the bad one fails again.
        again = cradle.estimate_files(archive, MODEL, out_dir, **kwargs)
        self.assertEqual(again, dict(summary, **{p: "skipped" for p in self.logs}))
        # Without skip_existing, a log is estimated again.
        third = cradle.estimate_files(self.logs[:1], MODEL, out_dir, skip_existing=False,
                                      **kwargs)
        self.assertEqual(third, {self.logs[0]: "written"})
        self.assertEqual(read_bytes(cradle.estimate_output_path(self.logs[0], out_dir)),
                         self.expected[self.logs[0]])

    def test_thread_pool(self):
        self.check_archive(os.path.join(self.work.name, "threads"), threads=3)

    @unittest.skipIf(distributed is None, "dask.distributed is not installed (python3-distributed)")
    def test_dask_local_cluster(self):
        import logging
        import warnings
        warnings.filterwarnings("ignore", category=DeprecationWarning, module="tornado")
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      host="127.0.0.1", dashboard_address=None,
                                      silence_logs=logging.ERROR) as cluster, \
                distributed.Client(cluster) as client:
            self.check_archive(os.path.join(self.work.name, "dask"), client=client)

    def test_other_modes_equal_tool(self):
        out_dir = os.path.join(self.work.name, "modes")
        for mode, extra in (("online", ["--window", "20"]), ("fixed-lag", []), ("direct", [])):
            window = int(extra[1]) if extra else None
            summary = cradle.estimate_files(self.logs[:2], MODEL, os.path.join(out_dir, mode),
                                            mode=mode, window=window)
            self.assertEqual(set(summary.values()), {"written"}, summary)
            for path in self.logs[:2]:
                tool_out = os.path.join(out_dir, mode + "_tool.csv")
                run_tool("estimate", "--model", MODEL, "--log", path, "--out", tool_out,
                         "--mode", mode, "--quiet", *extra)
                self.assertEqual(
                    read_bytes(cradle.estimate_output_path(path, os.path.join(out_dir, mode))),
                    read_bytes(tool_out), f"{mode} {path}")

    def test_problems_reported_by_name(self):
        out_dir = os.path.join(self.work.name, "problems")
        missing = os.path.join(self.work.name, "logs", "missing.csv")
        same_stem = os.path.join(self.work.name, "run1.csv")
        with open(same_stem, "w") as f:
            f.write("t,theta1,theta2\n")
        summary = cradle.estimate_files([self.logs[0], missing, same_stem], MODEL, out_dir)
        self.assertEqual(summary[self.logs[0]], "written")
        self.assertIn(missing, summary[missing])
        self.assertIn("is that of " + self.logs[0], summary[same_stem])
        # A bad model: every log says so; nothing is written.
        summary = cradle.estimate_files(self.logs[:2], os.path.join(self.work.name, "none.yaml"),
                                        os.path.join(out_dir, "no_model"))
        for path in self.logs[:2]:
            self.assertIn("none.yaml", summary[path])
        self.assertFalse(os.path.exists(cradle.estimate_output_path(self.logs[0],
                                                                    os.path.join(out_dir, "no_model"))))
        # Arguments that are wrong for every log raise.
        with self.assertRaisesRegex(ValueError, "mode 'smooth'"):
            cradle.estimate_files(self.logs, MODEL, out_dir, mode="smooth")
        with self.assertRaisesRegex(ValueError, "window applies"):
            cradle.estimate_files(self.logs, MODEL, out_dir, window=10)
        with self.assertRaises(TypeError):
            cradle.estimate_files(self.logs, cradle.load_model(MODEL), out_dir)
        with self.assertRaises(TypeError):
            cradle.estimate_files(self.logs[0], MODEL, out_dir)

    def test_estimate_file_and_write_state(self):
        out_dir = os.path.join(self.work.name, "single")
        os.makedirs(out_dir)
        out = os.path.join(out_dir, "e.csv")
        self.assertEqual(cradle.estimate_file(MODEL, self.logs[0], out), [])
        self.assertEqual(read_bytes(out), self.expected[self.logs[0]])
        with self.assertRaisesRegex(ValueError, "^" + re.escape(self.bad) + ":"):
            cradle.estimate_file(MODEL, self.bad, os.path.join(out_dir, "bad.csv"))
        self.assertEqual(os.listdir(out_dir), ["e.csv"])
        # write_state writes what the tool writes for the same estimate.
        model = cradle.load_model(MODEL)
        log = cradle.read_log(self.logs[0])
        est = cradle.estimate(model, log["t"], log["theta1"], log["theta2"])
        cradle.write_state(os.path.join(out_dir, "w.csv"), est)
        self.assertEqual(read_bytes(os.path.join(out_dir, "w.csv")), self.expected[self.logs[0]])
        with self.assertRaisesRegex(ValueError, "no 't' column"):
            cradle.write_state(os.path.join(out_dir, "x.csv"), {})


class StubTest(unittest.TestCase):
    """The type stubs (cradle/__init__.pyi) name everything the module exposes, with
    its docstrings."""

    def test_stubs_cover_the_module(self):
        import ast
        import inspect
        package = os.path.dirname(cradle.__file__)
        self.assertTrue(os.path.exists(os.path.join(package, "py.typed")))
        with open(os.path.join(package, "__init__.pyi")) as f:
            tree = ast.parse(f.read())
        stubbed = {}
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
                stubbed[node.name] = node
            elif isinstance(node, ast.AnnAssign):
                stubbed[node.target.id] = node

        def words(text):
            return " ".join((text or "").split())

        def check_doc(node, obj, name):
            doc = ast.get_docstring(node)
            runtime = words(inspect.getdoc(obj))
            if doc is None:
                self.assertFalse(runtime and not isinstance(obj, property), name)
                return
            self.assertIn(words(doc), runtime, name)

        public = set(cradle.__all__)
        self.assertEqual(public, {n for n in dir(cradle) if not n.startswith("_")}
                         | {"__version__"})
        self.assertEqual(set(stubbed), public)
        for name in public:
            obj = getattr(cradle, name)
            if isinstance(stubbed[name], ast.AnnAssign):
                continue
            check_doc(stubbed[name], obj, name)
            if isinstance(stubbed[name], ast.ClassDef):
                members = {m.name: m for m in stubbed[name].body
                           if isinstance(m, ast.FunctionDef) and m.name != "__init__"}
                runtime = {m for m in vars(obj) if not m.startswith("_")}
                self.assertEqual(set(members), runtime, name)
                for member, node in members.items():
                    check_doc(node, getattr(obj, member), f"{name}.{member}")


@unittest.skipUnless(README, "CRADLE_README not set")
class ReadmeExampleTest(unittest.TestCase):
    def test_python_example_runs(self):
        """The README's Python example, run from the repository root."""
        with open(README) as f:
            text = f.read()
        section = text[text.index("### Python"):]
        section = section[section.index("A short analysis"):]
        code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
        root = os.path.dirname(os.path.abspath(README))
        result = subprocess.run([sys.executable, "-c", code], cwd=root, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True,
                                env=dict(os.environ))
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("l RMSE", result.stdout)


if __name__ == "__main__":
    unittest.main()
