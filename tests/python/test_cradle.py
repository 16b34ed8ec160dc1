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

# What `cradle estimate --mode smooth` says, without its "--".
BAD_MODE = "^mode: smooth not in {online,fixed-lag,batch,direct}$"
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

    def test_window_estimator_of_n_links_equals_the_tools_files(self):
        # The person row by row: the layout's columns, the forces and the
        # slip episodes of `cradle estimate --mode online --forces --events`,
        # bit for bit; older window samples are the contacted part's only.
        person = os.path.join(DATA, "person.yaml")
        with tempfile.TemporaryDirectory() as work:
            log_path = os.path.join(work, "log.csv")
            run_tool("simulate", "--scenario", person, "--truth", os.path.join(work, "t.csv"),
                     "--log", log_path)
            forces_path = os.path.join(work, "forces.csv")
            events_path = os.path.join(work, "events.csv")
            tool = tool_estimate(person, log_path, "online", "--forces", forces_path,
                                 "--events", events_path)
            forces, events = read_csv(forces_path), read_csv(events_path)
            log = cradle.read_log(log_path)
        online = cradle.WindowEstimator(cradle.load_model(person), forces=True, events=True)
        for k in range(len(log["t"])):
            row = online.update(log["t"][k], log["theta1"][k], log["theta2"][k])
            for column in tool:
                self.assertTrue(same([row[column]], [tool[column][k]]), f"row {k}: {column}")
            for key in forces:
                got = row["force_flags" if key == "flags" else key]
                self.assertTrue(same([got], [forces[key][k]]), f"row {k}: {key}")
        # estimate(): the state columns of update()'s row, without the forces.
        self.assertEqual(online.estimate(), {key: row[key] for key in ["t"] + list(tool)[1:]})
        episodes = online.finish()
        self.assertEqual(len(episodes), len(events["contact"]))
        self.assertGreater(len(episodes), 0)
        for i, episode in enumerate(episodes):
            for key in ("contact", "start", "end", "peak_slip_rate", "distance"):
                self.assertTrue(same([float(episode[key])], [events[key][i]]), (i, key))
        self.assertEqual(online.window_samples, 50)
        self.assertIn("constant-", online.summary()["report"])
        with self.assertRaisesRegex(ValueError, "an object of 4 links has the newest sample's "
                                                "estimate only"):
            online.estimate(0)
        with self.assertRaisesRegex(ValueError, "newest sample's estimate only"):
            online.estimate_at(log["t"][-1])
        online.reset()
        self.assertFalse(online.initialized)
        self.assertTrue(same([online.update(log["t"][0], log["theta1"][0],
                                            log["theta2"][0])["l1"]], [tool["l1"][0]]))

    def test_objects_of_n_links_equal_tool(self):
        # estimate() takes them as `cradle estimate` does, every mode (theta3
        # given for three arms), the same columns and bits; the online
        # estimator row by row gives the tool's online file.
        with tempfile.TemporaryDirectory() as work:
            for name, modes in (("person.yaml", ("batch", "online", "fixed-lag", "direct")),
                                ("three_arms.yaml", ("direct", "batch", "online", "fixed-lag")),
                                ("draped.yaml", ("direct", "batch", "online"))):
                scenario = os.path.join(DATA, name)
                log_path = os.path.join(work, name + ".log.csv")
                run_tool("simulate", "--scenario", scenario, "--truth",
                         os.path.join(work, name + ".truth.csv"), "--log", log_path)
                model = cradle.load_model(scenario)
                contacts = 2 if name == "person.yaml" else 3
                log = cradle.read_log(log_path, contacts=contacts)
                more = {"theta3": log["theta3"]} if contacts == 3 else {}
                for mode in modes:
                    est = cradle.estimate(model, log["t"], log["theta1"], log["theta2"],
                                          mode=mode, **more)
                    tool = tool_estimate(scenario, log_path, mode)
                    self.assertEqual(list(est), list(tool), mode)
                    for column in tool:
                        self.assertTrue(same(est[column], tool[column]), (name, mode, column))
                    if name == "three_arms.yaml" and mode == "online":
                        online = cradle.WindowEstimator(model)
                        with self.assertRaisesRegex(ValueError, "no update yet"):
                            online.summary()
                        for k in range(len(log["t"])):
                            row = online.update(log["t"][k], log["theta1"][k], log["theta2"][k],
                                                theta3=log["theta3"][k])
                            for column in tool:
                                self.assertTrue(same([row[column]], [tool[column][k]]),
                                                f"row {k}: {column}")
                        self.assertEqual(online.window_samples, 50)
                        self.assertTrue(online.initialized)
                        summary = online.summary()
                        self.assertEqual(summary["window_samples"], 50)
                        self.assertEqual(len(summary["motion_model"]), 3)
                        for key in ("motion_psd_at_limit", "motion_psd", "reading_std"):
                            self.assertEqual(len(summary[key]), 3, key)
                        # A refused update leaves the summary as it was.
                        with self.assertRaises(ValueError):
                            online.update(log["t"][-1], 1.0, 1.0, theta3=1.0)
                        self.assertEqual(online.summary(), summary)
                        self.assertIn(summary["termination"], ("converged", "iteration limit",
                                                               "no descent"))
                        self.assertIn("; theta3 ", summary["report"])
                        self.assertNotIn("final_cost", summary)
                        with self.assertRaisesRegex(ValueError, "theta4 = 0.5: the object rests "
                                                                "on 3 arms"):
                            online.update(100.0, 1.0, 1.0, theta4=0.5)
                        with self.assertRaisesRegex(ValueError, "forces=True"):
                            cradle.WindowEstimator(model, forces=True)
                        with self.assertRaisesRegex(ValueError, "events=True is for objects on "
                                                                "two arms"):
                            cradle.WindowEstimator(model, events=True)
                    if name == "three_arms.yaml" or (name == "person.yaml" and mode == "direct"):
                        continue
                    # forces=True: the columns of the tool's force file (the
                    # person's contacted part; draped's of three arms).
                    est = cradle.estimate(model, log["t"], log["theta1"], log["theta2"],
                                          mode=mode, forces=True, **more)
                    forces_path = os.path.join(work, "forces.csv")
                    tool_estimate(scenario, log_path, mode, "--forces", forces_path)
                    forces = read_csv(forces_path)
                    if name == "draped.yaml":
                        self.assertIn("mu_least_std", forces)
                    for key in forces:
                        if key in ("t", "flags"):
                            continue
                        self.assertTrue(same(est[key], forces[key]), (name, mode, key))
                    self.assertTrue(same(est["force_flags"], forces["flags"]), (name, mode))
                    # write_forces writes the tool's bytes back.
                    rewritten = os.path.join(work, "rewritten.csv")
                    cradle.write_forces(rewritten, est)
                    with open(rewritten, "rb") as a, open(forces_path, "rb") as b:
                        self.assertEqual(a.read(), b.read(), (name, mode))
                    os.remove(rewritten)
                    if name == "draped.yaml" and mode == "online":
                        online = cradle.WindowEstimator(model, forces=True)
                        for k in range(len(log["t"])):
                            row = online.update(log["t"][k], log["theta1"][k], log["theta2"][k],
                                                theta3=log["theta3"][k])
                            for key in forces:
                                got = row["force_flags" if key == "flags" else key]
                                self.assertTrue(same([got], [forces[key][k]]), f"row {k}: {key}")
            # simulate(): the tool's truth, log, true forces and episodes.
            person = os.path.join(DATA, "person.yaml")
            truth, log_columns, true_forces, episodes = cradle.simulate(person, forces=True)
            paths = {k: os.path.join(work, k + ".csv") for k in ("truth", "log", "forces", "events")}
            run_tool("simulate", "--scenario", person, "--truth", paths["truth"], "--log",
                     paths["log"], "--forces-truth", paths["forces"], "--events-truth",
                     paths["events"])
            for columns, path in ((truth, paths["truth"]), (log_columns, paths["log"])):
                tool = read_csv(path)
                self.assertEqual(list(columns), list(tool))
                for column in tool:
                    self.assertTrue(same(columns[column], tool[column]), column)
            tool = read_csv(paths["forces"])
            for key in tool:
                got = true_forces["force_flags" if key == "flags" else key]
                self.assertTrue(same(got, tool[key]), key)
            tool = read_csv(paths["events"])
            self.assertEqual(len(episodes), len(tool["contact"]))
            for i, episode in enumerate(episodes):
                for key in ("contact", "start", "end", "peak_slip_rate", "distance"):
                    self.assertEqual(episode[key], tool[key][i], (i, key))
            arms = os.path.join(DATA, "three_arms.yaml")
            truth, log_columns = cradle.simulate(arms)
            self.assertIn("theta3", log_columns)
            self.assertIn("joint2_y", truth)
            with self.assertRaisesRegex(ValueError, "the true forces need the model's "
                                                    "'object:' section"):
                cradle.simulate(arms, forces=True)
            # Three arms with masses: the tool's force file of M arms, no episodes.
            draped = os.path.join(DATA, "draped.yaml")
            truth, log_columns, true_forces, episodes = cradle.simulate(draped, forces=True)
            self.assertIsNone(episodes)
            run_tool("simulate", "--scenario", draped, "--truth", paths["truth"], "--log",
                     paths["log"], "--forces-truth", paths["forces"])
            tool = read_csv(paths["forces"])
            self.assertEqual(sorted(true_forces), sorted("force_flags" if k == "flags" else k
                                                         for k in tool))
            for key in tool:
                got = true_forces["force_flags" if key == "flags" else key]
                self.assertTrue(same(got, tool[key]), key)
            without_n3 = {k: v for k, v in true_forces.items() if k != "N3"}
            with self.assertRaisesRegex(ValueError, "has 'F3' but no 'N3' column"):
                cradle.write_forces(os.path.join(work, "no_n3.csv"), without_n3)
            self.assertFalse(os.path.exists(os.path.join(work, "no_n3.csv")))
            with self.assertRaisesRegex(ValueError, "force columns of M arms"):
                cradle.evaluate_forces(true_forces, true_forces)
            with self.assertRaisesRegex(ValueError, "the force file of M arms"):
                cradle.evaluate_forces(paths["forces"], paths["forces"])
            model = cradle.load_model(os.path.join(DATA, "three_arms.yaml"))
            self.assertEqual(model.skin_theta_std, (model.theta_std,) * 3)
            self.assertEqual(len(model.link_lengths), 3)
            self.assertEqual([c["link"] for c in model.contacts], [1, 2, 3])
            self.assertEqual(model.contacts[1]["theta_std"], model.theta_std)
            self.assertEqual(model.contacts[0]["offset_std"], (0.0, 0.0))
            self.assertEqual(cradle.load_model(MODEL).contacts, [])
            own = write_sample_model(work, "  theta_std: 0.01745", "  theta_std: 0.01745\n"
                                     "  arm_theta_std: [0, 0.03]")
            self.assertEqual(cradle.load_model(own).skin_theta_std, (0.01745, 0.03))
            with self.assertRaisesRegex(ValueError, "rests on 3 arms: give theta3"):
                cradle.estimate(model, log["t"], log["theta1"], log["theta2"], mode="direct")
            with self.assertRaisesRegex(ValueError, "rests on 3 arms: give theta3"):
                cradle.estimate(model, log["t"], log["theta1"], log["theta2"], mode="fixed-lag")
            batch = cradle.estimate(model, log["t"], log["theta1"], log["theta2"], mode="batch",
                                    theta3=log["theta3"])
            self.assertEqual(len(batch["l3"]), len(log["t"]))
            self.assertTrue(all(s > 0 for s in batch["joint2_y_std"]))
        sample = cradle.load_model(MODEL)
        sample_log = cradle.read_log(LOG)
        with self.assertRaisesRegex(ValueError, "theta3 is for an object on more than two arms"):
            cradle.estimate(sample, sample_log["t"], sample_log["theta1"], sample_log["theta2"],
                            theta3=sample_log["theta1"])
        person = os.path.join(DATA, "person.yaml")
        model = cradle.load_model(person)
        with self.assertRaisesRegex(ValueError, "forces=True for an object of 4 links takes "
                                                "the window modes"):
            cradle.estimate(model, sample_log["t"], sample_log["theta1"], sample_log["theta2"],
                            mode="direct", forces=True)
        with tempfile.TemporaryDirectory() as out_dir:
            # estimate_file(s): the tool's file for the person; a log
            # without the third arm's column refused for three arms, no file.
            out = os.path.join(out_dir, "person.csv")
            cradle.estimate_file(person, LOG, out, mode="batch")
            tool = tool_estimate(person, LOG, "batch")
            est = read_csv(out)
            self.assertEqual(list(est), list(tool))
            for column in tool:
                self.assertTrue(same(est[column], tool[column]), column)
            os.remove(out)
            arms = os.path.join(DATA, "three_arms.yaml")
            results = cradle.estimate_files([LOG], arms, out_dir, mode="batch")
            self.assertRegex(results[LOG], re.escape(LOG) + ": missing required column 'theta3'")
            self.assertEqual(os.listdir(out_dir), [])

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
        with self.assertRaisesRegex(ValueError, BAD_MODE):
            cradle.estimate(model, t, theta, theta - 1.5, mode="smooth")
        with self.assertRaisesRegex(ValueError, "^window: Value 1 not in range 2 to 100000$"):
            cradle.estimate(model, t, theta, theta - 1.5, mode="online", window=1)
        with self.assertRaisesRegex(ValueError, "1-D"):
            cradle.estimate(model, np.zeros((3, 1)), theta, theta - 1.5)


SLIPPING = os.path.join(DATA, "slipping.yaml")
FORCE_KEYS = ["N1", "N1_std", "N2", "N2_std", "F1", "F1_std", "F2", "F2_std",
              "mu1_required", "mu1_required_std", "mu2_required", "mu2_required_std",
              "p_slip1", "p_slip2"]


class ReprTest(unittest.TestCase):
    """Short reprs, numbers in their shortest exact form, the version."""

    def test_short_reprs_and_numbers(self):
        model = cradle.load_model(MODEL)
        self.assertEqual(repr(model), "<cradle.Model r_a=0.1 m, a=(0.8, 0.8) m, "
                                      "theta_std=0.01745 rad>")
        log = cradle.read_log(LOG)
        est = cradle.estimate(model, log["t"], log["theta1"], log["theta2"])
        self.assertIsInstance(est, dict)
        self.assertEqual(repr(est), "<cradle.Columns: 501 rows, 30 columns: t, theta1, "
                                    "theta2, l1, l2, theta1_dot, theta2_dot, l1_dot, ...>")
        self.assertEqual(repr(log), "<cradle.Columns: 501 rows, 3 columns: t, theta1, theta2>")
        self.assertEqual(dict(est).keys(), est.keys())
        with self.assertRaisesRegex(ValueError, r"^row 1 \(t = 0\.1\): repeats"):
            cradle.estimate(model, [0.1, 0.1], [1.0, 1.0], [1.0, 1.0])
        with self.assertRaisesRegex(ValueError, r"theta1 = 12\.6 rad is outside"):
            cradle.estimate(model, [0.1, 0.2], [12.6, 1.0], [1.0, 1.0])

    def test_version_is_the_tools(self):
        tool = subprocess.run([TOOL, "--version"], stdout=subprocess.PIPE, text=True).stdout
        self.assertRegex(cradle.__version__, r"^[0-9]+\.[0-9]+\.[0-9]+$")
        self.assertIn(cradle.__version__, tool)


class OptionsTest(unittest.TestCase):
    """EstimatorOptions: the estimator: keys from Python, checked by the library, giving
    the estimates the tool gives for a model file with those keys."""

    SETTINGS = {"window_size": 20, "motion_model": "constant-velocity", "huber_width": 2.0,
                "incremental": False}

    def setUp(self):
        self.work = tempfile.TemporaryDirectory()
        extra = "estimator:\n" + "".join(
            f"  {k}: {str(v).lower() if isinstance(v, bool) else v}\n"
            for k, v in self.SETTINGS.items())
        self.edited = write_sample_model(self.work.name, "arm_radius:", "arm_radius:", extra)
        self.log = cradle.read_log(LOG)

    def tearDown(self):
        self.work.cleanup()

    def test_options_equal_the_model_files_section(self):
        options = cradle.EstimatorOptions(**self.SETTINGS)
        self.assertEqual(options, cradle.load_model(self.edited).estimator)
        self.assertEqual(cradle.EstimatorOptions(), cradle.load_model(MODEL).estimator)
        self.assertEqual(list(options.keys())[:2], ["window_size", "motion_psd"])
        self.assertEqual(len(options.to_dict()), len(options))
        for mode in ("online", "fixed-lag", "batch"):
            expected = tool_estimate(self.edited, LOG, mode)
            model = cradle.load_model(MODEL)
            t, a, b = self.log["t"], self.log["theta1"], self.log["theta2"]
            est = cradle.estimate(model, t, a, b, mode=mode, options=options)
            for key in ESTIMATE_KEYS:
                self.assertTrue(same(est[key], expected[key]), f"{mode} {key}")
            # A dict does the same, and so does changing the model's own options.
            self.assertTrue(same(cradle.estimate(model, t, a, b, mode=mode,
                                                 options=self.SETTINGS)["l1"], expected["l1"]))
            for key, value in self.SETTINGS.items():
                setattr(model.estimator, key, value)
            self.assertTrue(same(cradle.estimate(model, t, a, b, mode=mode)["l1"],
                                 expected["l1"]), mode)
            self.assertFalse(same(cradle.estimate(cradle.load_model(MODEL), t, a, b,
                                                  mode=mode)["l1"], expected["l1"]), mode)
        # WindowEstimator and estimate_file take them too.
        online = cradle.WindowEstimator(cradle.load_model(MODEL), options=options)
        expected = tool_estimate(self.edited, LOG, "online")
        for k in range(60):
            row = online.update(self.log["t"][k], self.log["theta1"][k], self.log["theta2"][k])
        self.assertEqual(row["l1"], expected["l1"][59])
        self.assertEqual(online.window_samples, 20)
        out = os.path.join(self.work.name, "e.csv")
        tool_out = os.path.join(self.work.name, "tool.csv")
        run_tool("estimate", "--model", self.edited, "--log", LOG, "--out", tool_out,
                 "--mode", "online", "--quiet")
        cradle.estimate_file(MODEL, LOG, out, mode="online", options=options)
        self.assertEqual(read_bytes(out), read_bytes(tool_out))
        # Through estimate_files, recorded in the manifest: other options, another run.
        out_dir = os.path.join(self.work.name, "many")
        run = lambda o: cradle.estimate_files([LOG], MODEL, out_dir, mode="online",
                                              options=o)[LOG]
        self.assertEqual(run(options), "written")
        written = cradle.estimate_output_path(LOG, out_dir)
        self.assertEqual(read_bytes(written), read_bytes(tool_out))
        self.assertEqual(run(self.SETTINGS), "skipped")
        self.assertEqual(run(dict(self.SETTINGS, huber_width=2.5)), "written")
        self.assertEqual(run(None), "written")
        with open(cradle.estimate_manifest_path(written)) as f:
            self.assertIsNone(json.load(f)["options"])

    def test_values_are_checked_as_the_library_checks_them(self):
        with open(os.path.join(self.work.name, "bad.yaml"), "w") as f:
            f.write(read_bytes(MODEL).decode() + "estimator:\n  huber_width: -1\n")
        tool = subprocess.run([TOOL, "estimate", "--model", f.name, "--log", LOG, "--out",
                               os.path.join(self.work.name, "e.csv")],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        options = cradle.EstimatorOptions()
        with self.assertRaises(ValueError) as raised:
            options.huber_width = -1
        self.assertEqual(str(raised.exception), "estimator.huber_width must be >= 0 (0: no "
                         "robust loss), got -1")
        self.assertIn(str(raised.exception), tool.stderr)
        self.assertEqual(options.huber_width, 3.0)  # not kept
        with self.assertRaisesRegex(ValueError, r"window_size must be 0 \(derived\) or in"):
            cradle.EstimatorOptions(window_size=1)
        with self.assertRaisesRegex(ValueError, "motion_model must be auto"):
            options["motion_model"] = "smooth"
        with self.assertRaisesRegex(TypeError, "unknown key 'window'"):
            cradle.EstimatorOptions(window=20)
        with self.assertRaises(KeyError):
            options["window"]
        with self.assertRaisesRegex(TypeError, "must be an integer"):
            options.window_size = 20.5
        with self.assertRaisesRegex(TypeError, "must be True or False"):
            options.incremental = 1
        with self.assertRaisesRegex(TypeError, "options: expected"):
            cradle.estimate(cradle.load_model(MODEL), [0.0], [1.0], [1.0], options=3)
        model = cradle.load_model(MODEL)
        with self.assertRaisesRegex(ValueError, r"batch_threads must be in \[0, 1024\]"):
            model.estimator = {"batch_threads": -1}
        self.assertEqual(model.estimator, cradle.EstimatorOptions())
        # Plain data: pickled (for Dask), copied, shown briefly.
        import copy
        import pickle
        changed = cradle.EstimatorOptions(window_size=30, motion_psd=0.5)
        self.assertEqual(pickle.loads(pickle.dumps(changed)), changed)
        self.assertEqual(copy.copy(changed), changed)
        self.assertEqual(repr(changed), "cradle.EstimatorOptions(window_size=30, motion_psd=0.5)")
        self.assertEqual(dict(changed)["window_size"], 30)

    def test_usage_errors_as_the_tools(self):
        model = cradle.load_model(MODEL)
        t, a, b = self.log["t"], self.log["theta1"], self.log["theta2"]
        for mode, why in (("batch", "solves the whole log at once"),
                          ("direct", "solves each row on its own")):
            message = f"^window applies to mode online and fixed-lag; mode {mode} {why}$"
            with self.assertRaisesRegex(ValueError, message):
                cradle.estimate(model, t, a, b, mode=mode, window=7)
            with self.assertRaisesRegex(ValueError, message):
                cradle.estimate_files([LOG], MODEL, self.work.name, mode=mode, window=7)
        with self.assertRaisesRegex(ValueError, BAD_MODE):
            cradle.estimate(model, t, a, b, mode="smooth")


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
            # Per contact out and back, twice; online holds on through the
            # one-row pause where the rates reverse.
            self.assertEqual(len(episodes), 4 if mode == "online" else 8)
            for i, episode in enumerate(episodes):
                self.assertEqual(list(episode.keys()), list(events.keys()))
                for key, value in episode.items():
                    # The duration too: the module gives the file's (end - start
                    # to 12 significant digits, docs/formats.md).
                    self.assertTrue(same([float(value)], [events[key][i]]), f"{mode}: {key}")
            # The threshold: explicit over the model's, 0.01 without either.
            self.assertEqual(cradle.slip_events(est), episodes)
            self.assertLess(len(cradle.slip_events(est, threshold=1.0)), len(episodes))

    def test_window_estimator_forces_and_events_equal_the_tools_files(self):
        forces, events = self.tool_files("online")
        online = cradle.WindowEstimator(self.model, forces=True, events=True)
        closed_by_row = []
        for k in range(len(self.log["t"])):
            row = online.update(self.log["t"][k], self.log["theta1"][k], self.log["theta2"][k])
            for key in FORCE_KEYS:
                self.assertTrue(same([row[key]], [forces[key][k]]), f"row {k}: {key}")
            self.assertEqual(row["force_flags"], forces["flags"][k])
            closed_by_row.append(len(online.episodes()))
        episodes = online.finish()
        self.assertEqual(len(episodes), len(events["contact"]))
        self.assertGreater(len(episodes), 0)
        for i, episode in enumerate(episodes):
            for key, value in episode.items():
                self.assertTrue(same([float(value)], [events[key][i]]), f"episode {i}: {key}")
            # Causal: an episode is reported by the row that closes it, not later.
            if not episode["open_at_end"]:
                closing = int(np.searchsorted(self.log["t"], episode["end"], side="right"))
                self.assertGreater(closed_by_row[min(closing, len(closed_by_row) - 1)], i)
        self.assertEqual(online.episodes(), episodes)
        online.reset()
        self.assertEqual(online.episodes(), [])
        with self.assertRaisesRegex(ValueError, "events=True"):
            cradle.WindowEstimator(self.model).episodes()
        with self.assertRaisesRegex(ValueError, "forces=True needs the model's 'object:'"):
            cradle.WindowEstimator(cradle.load_model(MODEL), forces=True)

    def tool_evaluation(self, mode, *extra):
        """The slipping scenario simulated and estimated by the tool with every file, and
        `cradle evaluate --json`'s report of them: (paths, report)."""
        work = self.work.name
        paths = {name: os.path.join(work, name + ".csv")
                 for name in ("truth", "log", "forces_truth", "events_truth", "e", "f", "v")}
        run_tool("simulate", "--scenario", SLIPPING, "--truth", paths["truth"], "--log",
                 paths["log"], "--forces-truth", paths["forces_truth"], "--events-truth",
                 paths["events_truth"])
        run_tool("estimate", "--model", SLIPPING, "--log", paths["log"], "--out", paths["e"],
                 "--mode", mode, "--quiet", "--forces", paths["f"], "--events", paths["v"])
        tool = subprocess.run([TOOL, "evaluate", "--truth", paths["truth"], "--estimate",
                               paths["e"], "--forces-truth", paths["forces_truth"], "--forces",
                               paths["f"], "--events-truth", paths["events_truth"], "--events",
                               paths["v"], "--json", *extra],
                              check=True, stdout=subprocess.PIPE, text=True)
        return paths, json.loads(tool.stdout)

    def test_evaluations_equal_the_tools_json(self):
        paths, expected = self.tool_evaluation("online")
        forces = cradle.evaluate_forces(paths["forces_truth"], paths["f"])
        self.assert_force_report(forces, expected["forces"])
        truth = cradle.read_state(paths["truth"])
        events = cradle.evaluate_slip_events(paths["events_truth"], paths["v"],
                                             truth["t"][-1] - truth["t"][0])
        self.assert_event_report(events, expected["events"])
        self.assertEqual(events["scored_episodes"], 8)
        with self.assertRaisesRegex(ValueError, paths["log"]):
            cradle.evaluate_forces(paths["forces_truth"], paths["log"])

    def test_writers_equal_the_tools_files(self):
        work = self.work.name
        for mode in ["batch", "fixed-lag", "direct", "online"]:  # online's files kept
            est = self.estimate(mode)
            tool_forces, tool_events = os.path.join(work, "f.csv"), os.path.join(work, "v.csv")
            run_tool("estimate", "--model", SLIPPING, "--log", self.log_path, "--out",
                     os.path.join(work, "e.csv"), "--mode", mode, "--quiet", "--forces",
                     tool_forces, "--events", tool_events)
            forces, events = os.path.join(work, "pf.csv"), os.path.join(work, "pv.csv")
            cradle.write_forces(forces, est)
            self.assertEqual(read_bytes(forces), read_bytes(tool_forces), mode)
            cradle.write_slip_events(events, cradle.slip_events(est, model=self.model))
            self.assertEqual(read_bytes(events), read_bytes(tool_events), mode)
        # Online, one sample at a time: the causal detector's episodes.
        online = cradle.WindowEstimator(self.model, events=True)
        for k in range(len(self.log["t"])):
            online.update(self.log["t"][k], self.log["theta1"][k], self.log["theta2"][k])
        cradle.write_slip_events(events, online.finish())
        self.assertEqual(read_bytes(events), read_bytes(tool_events))
        # Without friction there are no p_slip columns, in the tool's file and here.
        frictionless = os.path.join(work, "frictionless.yaml")
        with open(SLIPPING) as f:
            text = f.read()
        self.assertIn("friction:", text)
        with open(frictionless, "w") as f:
            f.write(re.sub(r"\n *friction:.*", "", text))
        model = cradle.load_model(frictionless)
        est = cradle.estimate(model, self.log["t"], self.log["theta1"], self.log["theta2"],
                              forces=True)
        self.assertNotIn("p_slip1", est)
        run_tool("estimate", "--model", frictionless, "--log", self.log_path, "--out",
                 os.path.join(work, "e.csv"), "--quiet", "--forces", tool_forces)
        cradle.write_forces(forces, est)
        self.assertEqual(read_bytes(forces), read_bytes(tool_forces))

    def test_simulate_forces_equal_the_tools_truth_files(self):
        work = self.work.name
        paths = {name: os.path.join(work, "simulated_" + name + ".csv")
                 for name in ("truth", "log", "forces_truth", "events_truth", "f", "v")}
        for seed in (None, 5):
            run_tool("simulate", "--scenario", SLIPPING, "--truth", paths["truth"], "--log",
                     paths["log"], "--forces-truth", paths["forces_truth"], "--events-truth",
                     paths["events_truth"], *([] if seed is None else ["--seed", str(seed)]))
            truth, log, true_forces, true_episodes = cradle.simulate(SLIPPING, seed,
                                                                     forces=True)
            self.assertEqual(list(true_forces), ["t"] + FORCE_KEYS + ["force_flags"])
            self.assertEqual(true_forces["force_flags"].dtype, np.uint32)
            self.assertTrue(same(true_forces["t"], truth["t"]))
            self.assertEqual(np.max(true_forces["N1_std"]), 0.0)
            self.assertGreater(len(true_episodes), 0)
            self.assertEqual(list(true_episodes[0]), list(read_csv(paths["events_truth"])))
            cradle.write_forces(paths["f"], true_forces)
            cradle.write_slip_events(paths["v"], true_episodes)
            self.assertEqual(read_bytes(paths["f"]), read_bytes(paths["forces_truth"]), seed)
            self.assertEqual(read_bytes(paths["v"]), read_bytes(paths["events_truth"]), seed)
            self.assertTrue(same(log["theta1"], read_csv(paths["log"])["theta1"]))
            # The default stays (truth, log).
            plain = cradle.simulate(SLIPPING, seed)
            self.assertEqual(len(plain), 2)
            self.assertTrue(same(plain[0]["d1_dot"], truth["d1_dot"]))
        # A scenario without an object: the tool's usage error.
        tool = subprocess.run([TOOL, "simulate", "--scenario", MODEL, "--truth", paths["truth"],
                               "--log", paths["log"], "--forces-truth", paths["f"]],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.assertEqual(tool.returncode, 2)
        with self.assertRaises(ValueError) as raised:
            cradle.simulate(MODEL, forces=True)
        self.assertIn(str(raised.exception).replace("forces=True", "--forces-truth", 1) +
                      " (nothing was written)", tool.stderr)
        with self.assertRaisesRegex(ValueError, "^seed: -1 is not in range 0 to"):
            cradle.simulate(MODEL, -1)
        with self.assertRaisesRegex(TypeError, "seed must be an integer"):
            cradle.simulate(MODEL, 1.5)

    def test_writers_refuse_what_the_readers_would(self):
        work = self.work.name
        est = self.estimate("batch")
        episodes = cradle.slip_events(est, model=self.model)
        out = os.path.join(work, "refused.csv")
        bad_forces = {
            "no 'N1' column": {k: v for k, v in est.items() if k not in FORCE_KEYS},
            "only one of 'p_slip1' and 'p_slip2'": {k: v for k, v in est.items()
                                                    if k != "p_slip2"},
            "no 'force_flags' column": {k: v for k, v in est.items() if k != "force_flags"},
            r"row 3: t = .* strictly increasing": dict(est, t=np.where(
                np.arange(len(est["t"])) == 3, est["t"][2], est["t"])),
            r"columns row 0: N1 = inf is not finite": dict(est, N1=np.where(
                np.arange(len(est["t"])) == 0, math.inf, est["N1"])),
            r"\['F2'\] has 2 entries": dict(est, F2=est["F2"][:2]),
            "row 1: force_flags = -1": dict(est, force_flags=np.where(
                np.arange(len(est["t"])) == 1, -1, est["force_flags"].astype(np.int64))),
        }
        for message, columns in bad_forces.items():
            with self.assertRaisesRegex(ValueError, message):
                cradle.write_forces(out, columns)
            self.assertFalse(os.path.exists(out), message)
        # An opening contact's mu is infinite in the file too.
        opening = dict(est, mu1_required=np.full(len(est["t"]), math.inf))
        cradle.write_forces(out, opening)
        self.assertTrue(np.all(np.isinf(read_csv(out)["mu1_required"])))
        os.remove(out)
        bad_episodes = {
            r"episodes\[0\]\['contact'\] = 3 is not 1 or 2": [dict(episodes[0], contact=3)],
            r"episodes\[1\]: the episode ends before it starts":
                [episodes[0], dict(episodes[1], end=episodes[1]["start"] - 1)],
            r"episodes\[0\]: an episode needs a finite start": [dict(episodes[0],
                                                                      start=math.nan)],
            r"episodes\[0\]\['open_at_end'\] = 2 is not 0 or 1": [dict(episodes[0],
                                                                         open_at_end=2)],
            r"episodes\[0\]: no 'distance'": [{k: v for k, v in episodes[0].items()
                                                if k != "distance"}],
        }
        for message, bad in bad_episodes.items():
            with self.assertRaisesRegex(ValueError, message):
                cradle.write_slip_events(out, bad)
            self.assertFalse(os.path.exists(out), message)
        # The output checks of write_state, with their messages.
        for path, message in ((work, "is a directory"), ("-", "stdout")):
            for write, data in ((cradle.write_forces, est),
                                (cradle.write_slip_events, episodes)):
                with self.assertRaises(ValueError) as raised:
                    write(path, data)
                with self.assertRaises(ValueError) as expected:
                    cradle.write_state(path, est)
                self.assertEqual(str(raised.exception), str(expected.exception))
        # No episode: the header alone.
        cradle.write_slip_events(out, episodes)
        header = read_bytes(out).split(b"\n")[0] + b"\n"
        cradle.write_slip_events(out, [])
        self.assertEqual(read_bytes(out), header)

    def test_evaluations_of_arrays_equal_the_tools_json(self):
        paths, expected = self.tool_evaluation("batch")
        truth, log, true_forces, true_episodes = cradle.simulate(SLIPPING, forces=True)
        est = cradle.estimate(self.model, log["t"], log["theta1"], log["theta2"], forces=True)
        episodes = cradle.slip_events(est, model=self.model)
        for pair in ((true_forces, est), (paths["forces_truth"], est),
                     (true_forces, paths["f"])):
            self.assert_force_report(cradle.evaluate_forces(*pair), expected["forces"])
        for truth_state in (truth, paths["truth"]):
            self.assert_event_report(
                cradle.evaluate_slip_events(true_episodes, episodes, truth_state=truth_state),
                expected["events"])
        self.assert_event_report(
            cradle.evaluate_slip_events(paths["events_truth"], episodes,
                                        truth_state=truth), expected["events"])
        self.assertEqual(expected["events"]["log_duration_s"], truth["t"][-1] - truth["t"][0])
        # Another min_duration, as --min-episode-duration.
        longer = self.tool_evaluation("batch", "--min-episode-duration", "1.5")[1]["events"]
        self.assertLess(longer["scored_episodes"], expected["events"]["scored_episodes"])
        self.assert_event_report(cradle.evaluate_slip_events(
            true_episodes, episodes, truth_state=truth, min_duration=1.5), longer)
        # Usage: the duration from exactly one place; the tool's checks and names.
        with self.assertRaisesRegex(ValueError, "give log_duration .* not neither"):
            cradle.evaluate_slip_events(true_episodes, episodes)
        with self.assertRaisesRegex(TypeError, "log_duration must be a number"):
            cradle.evaluate_slip_events(true_episodes, episodes, "60")
        with self.assertRaisesRegex(ValueError, "not both"):
            cradle.evaluate_slip_events(true_episodes, episodes, 1.0, truth_state=truth)
        tool = subprocess.run([TOOL, "evaluate", "--truth", paths["truth"], "--estimate",
                               paths["e"], "--events-truth", paths["events_truth"], "--events",
                               paths["v"], "--min-episode-duration", "-1"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.assertEqual(tool.returncode, 2)
        with self.assertRaises(ValueError) as raised:
            cradle.evaluate_slip_events(true_episodes, episodes, truth_state=truth,
                                        min_duration=-1)
        self.assertIn(str(raised.exception).replace("min_duration", "--min-episode-duration"),
                      tool.stderr)
        with self.assertRaisesRegex(ValueError, r"^estimate against truth: .*rows"):
            cradle.evaluate_forces(true_forces, {k: v[:-1] for k, v in est.items()})
        with self.assertRaisesRegex(TypeError, "estimate: expected a dict of force columns"):
            cradle.evaluate_forces(true_forces, [1, 2])
        with self.assertRaisesRegex(ValueError, r"truth\[0\]\['contact'\] = 0"):
            cradle.evaluate_slip_events([dict(true_episodes[0], contact=0)], episodes, 1.0)

    def assert_force_report(self, got, expected):
        self.assertEqual(got["rows"], expected["rows"])
        self.assertEqual(got["skipped"], expected["skipped"])
        for section in ("groups", "columns"):
            self.assertEqual(list(got[section]), list(expected[section]))
            for name, metrics in expected[section].items():
                for key, value in metrics.items():
                    self.assertEqual(got[section][name][key], value, f"{name} {key}")

    def assert_event_report(self, got, expected):
        for key, value in expected.items():
            if key in ("onset_delays", "distance_errors"):  # the lists' sizes
                self.assertEqual(len(got[key + ("_s" if key == "onset_delays" else "_m")]),
                                 value)
            elif value is None:
                self.assertTrue(math.isnan(got[key]), key)
            else:
                self.assertEqual(got[key], value, key)

    def test_usage_errors_equal_the_tools(self):
        work = self.work.name
        model = cradle.load_model(MODEL)
        log = cradle.read_log(LOG)
        out = os.path.join(work, "never_written.csv")
        for window, mode in ((1, "online"), (0, "fixed-lag"), (100001, "online"), (1, "batch")):
            tool = subprocess.run([TOOL, "estimate", "--model", MODEL, "--log", LOG, "--out",
                                   out, "--window", str(window), "--mode", mode],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            self.assertEqual(tool.returncode, 2)
            message = f"window: Value {window} not in range 2 to 100000"
            self.assertIn("--" + message + " (see", tool.stderr)
            for call in (
                    lambda: cradle.estimate(model, log["t"], log["theta1"], log["theta2"],
                                            mode=mode, window=window),
                    lambda: cradle.estimate_file(MODEL, LOG, out, mode=mode, window=window),
                    lambda: cradle.estimate_files([LOG], MODEL, work, mode=mode,
                                                  window=window),
                    lambda: cradle.WindowEstimator(model, window)):
                with self.assertRaisesRegex(ValueError, "^" + message + "$"):
                    call()
        tool = subprocess.run([TOOL, "estimate", "--model", MODEL, "--log", LOG, "--out", out,
                               "--mode", "smooth"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.assertIn(BAD_MODE[1:-1].join(["--", " (see"]), tool.stderr)
        with self.assertRaisesRegex(ValueError, BAD_MODE):
            cradle.estimate_file(MODEL, LOG, out, mode="smooth")
        with self.assertRaisesRegex(ValueError, BAD_MODE):
            cradle.estimate_files([LOG], MODEL, work, mode="smooth")
        tool = subprocess.run([TOOL, "estimate", "--model", MODEL, "--log", LOG, "--out", out,
                               "--forces", os.path.join(work, "f.csv")],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.assertEqual(tool.returncode, 2)
        with self.assertRaises(ValueError) as raised:
            cradle.estimate(model, log["t"], log["theta1"], log["theta2"], forces=True)
        self.assertIn(str(raised.exception).replace("forces=True", "--forces", 1).replace(
            "this model", MODEL) + " (nothing was written)", tool.stderr)
        self.assertFalse(os.path.exists(out))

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
        self.assertEqual(summary["restarted"], (False, False))  # no sensor gap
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
        # By time: the sample nearest within the tolerance, as computed from k * dt.
        dt = log["t"][1] - log["t"][0]
        self.assertEqual(online.estimate_at(25 * dt), online.estimate(5))
        self.assertEqual(online.estimate_at(log["t"][25] + 4e-7)["t"], log["t"][25])
        self.assertEqual(online.estimate_at(log["t"][25] + 0.3 * dt, tolerance=dt)["t"],
                         log["t"][25])
        for t in (log["t"][25] + 2e-6, log["t"][19]):  # between samples; left the window
            with self.assertRaisesRegex(KeyError, "no window sample within"):
                online.estimate_at(t)
        with self.assertRaisesRegex(ValueError, "tolerance"):
            online.estimate_at(log["t"][25], tolerance=-1.0)
        with self.assertRaisesRegex(ValueError, "not a finite time"):
            online.estimate_at(math.nan)
        online.reset()
        self.assertFalse(online.initialized)
        self.assertEqual(online.window_samples, 0)

    def test_times_in_milliseconds_are_refused(self):
        model = cradle.load_model(MODEL)
        log = cradle.read_log(LOG)
        online = cradle.WindowEstimator(model)
        for k in range(10):
            online.update(1e3 * log["t"][k], log["theta1"][k], log["theta2"][k])
        with self.assertRaisesRegex(ValueError, "milliseconds"):
            online.update(1e3 * log["t"][10], log["theta1"][10], log["theta2"][10])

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
        # Nothing else in out_dir but each output's manifest: no partial or temporary
        # file.
        outputs = [cradle.estimate_output_path(p, out_dir) for p in self.logs]
        self.assertEqual(sorted(os.listdir(out_dir)),
                         sorted(os.path.basename(f) for out in outputs
                                for f in (out, cradle.estimate_manifest_path(out))))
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
        with self.assertRaisesRegex(ValueError, BAD_MODE):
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
        # Nor a file that read_state would refuse: times NaN or not increasing.
        for k, value, message in ((3, math.nan, "not a finite time"),
                                  (3, est["t"][2], "repeats the previous"),
                                  (3, est["t"][1], "is before")):
            bad = dict(est)
            bad["t"] = est["t"].copy()
            bad["t"][k] = value
            with self.assertRaisesRegex(ValueError, r"estimate row 3\b.*" + message):
                cradle.write_state(os.path.join(out_dir, "x.csv"), bad)
        self.assertEqual(sorted(os.listdir(out_dir)), ["e.csv", "w.csv"])


class OutputSafetyTest(unittest.TestCase):
    """The module refuses every output the tool refuses (the same checks, the same
    messages without the tool's '--'), and FIFOs; nothing is read or written then."""

    def setUp(self):
        self.work = tempfile.TemporaryDirectory()
        self.dir = self.work.name
        self.model = os.path.join(self.dir, "model.yaml")
        self.log = os.path.join(self.dir, "log.csv")
        with open(self.model, "wb") as f:
            f.write(read_bytes(MODEL))
        with open(self.log, "wb") as f:
            f.write(read_bytes(LOG))

    def tearDown(self):
        self.work.cleanup()

    def contents(self):
        return {name: read_bytes(os.path.join(self.dir, name))
                for name in sorted(os.listdir(self.dir))
                if os.path.isfile(os.path.join(self.dir, name))}

    def tool(self, *args):
        return subprocess.run([TOOL, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True)

    def test_estimate_file_refuses_what_the_tool_refuses(self):
        d = self.dir
        os.link(self.log, os.path.join(d, "hard.csv"))
        os.symlink("log.csv", os.path.join(d, "soft.csv"))
        os.symlink("model.yaml", os.path.join(d, "soft.yaml"))
        os.makedirs(os.path.join(d, "sub"))
        same = "are the same file; the run would overwrite its input (nothing was written)"
        cases = [  # out, what the message says after "out "
            (self.log, f"{self.log} and log {self.log} {same}"),
            (os.path.join(d, "sub", "..", "log.csv"), f"and log {self.log} {same}"),
            (os.path.join(d, "hard.csv"), f"and log {self.log} {same}"),
            (os.path.join(d, "soft.csv"), f"and log {self.log} {same}"),
            (self.model, f"and model {self.model} {same}"),
            (os.path.join(d, "soft.yaml"), f"and model {self.model} {same}"),
            (os.path.join(d, "sub"), "is a directory"),
            (os.path.join(d, "nowhere", "e.csv"),
             f"the directory {os.path.join(d, 'nowhere')} does not exist"),
        ]
        before = self.contents()
        for out, message in cases:
            tool = self.tool("estimate", "--model", self.model, "--log", self.log, "--out", out)
            self.assertEqual(tool.returncode, 1, out)
            self.assertIn(message, tool.stderr.replace("--", ""), out)
            for mode in ("batch", "online"):
                with self.assertRaises(ValueError) as raised:
                    cradle.estimate_file(self.model, self.log, out, mode=mode)
                self.assertIn(message, str(raised.exception), out)
                self.assertEqual(tool.stderr.strip(), "cradle: error: " + re.sub(
                    r"^(\w+)", r"--\1", re.sub(r" (log|model) /", r" --\1 /",
                                                str(raised.exception))), out)
            self.assertEqual(self.contents(), before, out)
            self.assertTrue(os.path.islink(os.path.join(d, "soft.csv")))
        # Usage errors: a window where the mode has none.
        for mode in ("batch", "direct"):
            tool = self.tool("estimate", "--model", self.model, "--log", self.log, "--out",
                             os.path.join(d, "e.csv"), "--mode", mode, "--window", "20")
            self.assertEqual(tool.returncode, 2)
            self.assertIn("--window applies to --mode online and fixed-lag; --mode " + mode,
                          tool.stderr)
            with self.assertRaisesRegex(ValueError,
                                        "^window applies to mode online and fixed-lag; mode "
                                        + mode):
                cradle.estimate_file(self.model, self.log, os.path.join(d, "e.csv"),
                                     mode=mode, window=20)
        # The module writes files only: a FIFO (which would block it) and "-" are
        # refused, and so is writing an estimate into its log through write_state.
        fifo = os.path.join(d, "e.fifo")
        os.mkfifo(fifo)
        for out in (fifo, "-"):
            with self.assertRaisesRegex(ValueError, "^out: " + re.escape(out) + " is a"):
                cradle.estimate_file(self.model, self.log, out)
            with self.assertRaisesRegex(ValueError, "^path: " + re.escape(out) + " is a"):
                cradle.write_state(out, cradle.read_state(TRUTH))
        with self.assertRaisesRegex(ValueError, "is a directory"):
            cradle.write_state(os.path.join(d, "sub"), cradle.read_state(TRUTH))
        self.assertEqual(self.contents(), before)
        self.assertEqual(sorted(os.listdir(d)), ["e.fifo", "hard.csv", "log.csv", "model.yaml",
                                                 "soft.csv", "soft.yaml", "sub"])

    def test_estimate_files_checks_its_thread_count(self):
        for threads in (0, -1, "2", 1.5, True):
            with self.assertRaisesRegex(ValueError, "threads"):
                cradle.estimate_files([self.log], self.model, self.dir, threads=threads)

    def test_estimate_files_never_waits_on_a_fifo(self):
        """A FIFO where an output, its manifest or a log would be read is refused, not
        opened: opening it would wait for a writer for ever (run in a child with a time
        limit, so that a regression fails instead of hanging the suite)."""
        d = self.dir
        out = cradle.estimate_output_path(self.log, os.path.join(d, "out"))
        os.makedirs(os.path.dirname(out))
        fifo_log = os.path.join(d, "fifo.csv")
        os.mkfifo(fifo_log)
        cases = {
            "manifest": (lambda: os.mkfifo(cradle.estimate_manifest_path(out)), self.log),
            "out": (lambda: os.mkfifo(out), self.log),
            "log": (lambda: None, fifo_log),
        }
        for what, (make, log) in cases.items():
            for path in (out, cradle.estimate_manifest_path(out)):
                if os.path.lexists(path):
                    os.remove(path)
            make()
            code = ("import sys, cradle\n"
                    "r = cradle.estimate_files([sys.argv[1]], sys.argv[2], sys.argv[3],"
                    " mode='direct', skip_existing=sys.argv[4] == '1')\n"
                    "print(r[sys.argv[1]])")
            for skip in ("1", "0"):
                child = subprocess.run(
                    [sys.executable, "-c", code, log, self.model, os.path.dirname(out), skip],
                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=60)
                self.assertEqual(child.returncode, 0, child.stderr)
                self.assertNotEqual(child.stdout.strip(), "written", what)
                self.assertRegex(child.stdout, "FIFO|not a regular file", what)

    def test_estimate_files_refuses_outputs_that_are_inputs(self):
        d = self.dir
        second = os.path.join(d, "log_estimate.csv")  # the output name of log.csv
        with open(second, "wb") as f:
            f.write(read_bytes(LOG))
        before = self.contents()
        summary = cradle.estimate_files([self.log, second], self.model, d, skip_existing=False)
        self.assertEqual(summary[second], "written")
        self.assertEqual(summary[self.log],
                         f"{self.log}: out {second} and log {second} are the same file; the "
                         "run would overwrite its input (nothing was written)")
        self.assertEqual(read_bytes(second), before["log_estimate.csv"])
        # An output that is the model (here through a symbolic link) is refused too.
        out_dir = os.path.join(d, "out")
        os.makedirs(out_dir)
        os.symlink(self.model, os.path.join(out_dir, "log_estimate.csv"))
        summary = cradle.estimate_files([self.log], self.model, out_dir, skip_existing=False)
        self.assertIn(f"and model {self.model} are the same file", summary[self.log])
        self.assertEqual(read_bytes(self.model), before["model.yaml"])

    def test_skipped_only_when_made_from_the_same_inputs(self):
        d = self.dir
        out_dir = os.path.join(d, "estimates")
        out = cradle.estimate_output_path(self.log, out_dir)
        manifest = cradle.estimate_manifest_path(out)

        def run(**kwargs):
            kwargs.setdefault("model", self.model)
            return cradle.estimate_files([self.log], out_dir=out_dir, **kwargs)[self.log]

        def tool(model=self.model, *extra):
            path = os.path.join(d, "tool.csv")
            run_tool("estimate", "--model", model, "--log", self.log, "--out", path,
                     "--quiet", *extra)
            return read_bytes(path)

        self.assertEqual(run(), "written")
        self.assertEqual(run(), "skipped")
        self.assertEqual(read_bytes(out), tool())
        with open(manifest) as f:
            record = json.load(f)
        self.assertEqual(record["mode"], "batch")
        self.assertEqual(record["cradle_version"], cradle.__version__)
        # Another mode, window or model file, a changed log, an edited output or a lost
        # manifest: estimated again, each time the tool's bytes.
        self.assertEqual(run(mode="online"), "written")
        self.assertEqual(read_bytes(out), tool(self.model, "--mode", "online"))
        self.assertEqual(run(mode="online"), "skipped")
        self.assertEqual(run(mode="online", window=20), "written")
        self.assertEqual(read_bytes(out), tool(self.model, "--mode", "online", "--window", "20"))
        other = os.path.join(d, "other.yaml")  # another file (its bytes differ)
        with open(other, "w") as f:
            f.write(read_bytes(MODEL).decode() + "\n# another file\n")
        self.assertEqual(run(mode="online", window=20, model=other), "written")
        self.assertEqual(run(mode="online", window=20, model=other), "skipped")
        with open(other, "a") as f:
            f.write("# edited\n")
        self.assertEqual(run(mode="online", window=20, model=other), "written")
        self.assertEqual(run(), "written")
        with open(self.log, "a") as f:
            f.write("1000,2.0,1.0\n")
        self.assertEqual(run(), "written")
        self.assertEqual(read_bytes(out), tool())
        with open(out, "ab") as f:
            f.write(b"0\n")
        self.assertEqual(run(), "written")
        self.assertEqual(read_bytes(out), tool())
        os.remove(manifest)
        self.assertEqual(run(), "written")
        self.assertEqual(run(), "skipped")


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
                           if isinstance(m, ast.FunctionDef) and not m.name.startswith("_")}
                attributes = {m.target.id for m in stubbed[name].body
                              if isinstance(m, ast.AnnAssign)}
                runtime = {m for m in vars(obj) if not m.startswith("_")}
                self.assertEqual(set(members) | attributes, runtime, name)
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
