"""Tests of the Python package (src/python/morpho) over the built library.

Run by CTest with PYTHONPATH naming the staged package (build/python) and
MORPHO_SOURCE the source tree.  Configuration 4 must give the committed
swept area (tests/answers, 1e-4 relative, the regression tolerance), through
a file, a dict and JSON text alike; searches return their tables; errors
raise MorphoError with the located message.
"""

import json
import math
import os
import tempfile
import unittest

import numpy as np

import morpho

SRC = os.environ.get("MORPHO_SOURCE", os.path.join(os.path.dirname(__file__), "..", ".."))
CONFIG4 = os.path.join(SRC, "problems", "fig3-config4.json")


def committed(name, key):
    with open(os.path.join(SRC, "tests", "answers", name + ".json")) as f:
        return json.load(f)[key]


class Simulate(unittest.TestCase):
    def test_file_dict_and_text_agree(self):
        want = committed("fig3-config4", "swept_area_m2")
        r = morpho.simulate(CONFIG4)
        self.assertTrue(r.converged)
        self.assertAlmostEqual(r.metrics["swept_area_m2"] / want, 1.0, delta=1e-4)
        with open(CONFIG4) as f:
            scene = json.load(f)
        d = morpho.simulate(scene, base_dir=os.path.dirname(CONFIG4))
        t = morpho.simulate(json.dumps(scene), base_dir=os.path.dirname(CONFIG4))
        self.assertEqual(d.metrics["swept_area_m2"], r.metrics["swept_area_m2"])
        self.assertEqual(t.metrics["swept_area_m2"], r.metrics["swept_area_m2"])

    def test_summary_and_series(self):
        r = morpho.simulate(CONFIG4)
        self.assertEqual(r.summary["scene"], "fig3-config4")
        self.assertEqual(r.summary["cycles_simulated"], r.cycles)
        self.assertAlmostEqual(r.summary["cilium"]["swept_area_m2"], r.metrics["swept_area_m2"], delta=1e-15)
        x, y, t = r.series["x_tip_m"], r.series["y_tip_m"], r.series["t_s"]
        self.assertEqual(x.shape, (2000,))
        self.assertEqual(t[0], 0.0)
        self.assertAlmostEqual(t[-1], r.summary["period_s"])
        self.assertEqual(len(r.series), 11)  # t, 1 source, 3 x 2 actuators, tip x and y, 1 flow
        # the base is joined rigidly to the supply: it sits at the source pressure
        self.assertTrue(np.array_equal(r.series["p_base_Pa"], r.series["p_supply_Pa"]))
        self.assertTrue(np.all(np.isfinite(y)) and np.all(y > 0.0))
        self.assertTrue(math.isnan(r.metrics["phase_inflation_rad"]))
        self.assertGreater(r.stroke(0), 0.0)
        # configuration 4's needle under the laminar law runs at Re ~1e4: one flow-regime warning, in the summary too
        self.assertEqual(r.warning_codes, ["flow-regime"])
        self.assertEqual([w["code"] for w in r.summary["warnings"]], ["flow-regime"])
        self.assertEqual(r.summary["warnings"][0]["element"], "r1")

    def test_analysis_thread(self):
        carpet = os.path.join(SRC, "problems", "carpet-16x16.json")
        # whole: its 4 rows apart (run/parts.h) are too small for the analysis thread
        small = {"patterns[0].rows": 4, "patterns[0].cols": 5, "simulate.split": False}
        one = morpho.simulate(carpet, set=small, analysis_thread=False)
        two = morpho.simulate(carpet, set=small, analysis_thread=True)
        self.assertEqual(one.summary["periodic"]["threaded_analysis_passes"], 0)
        self.assertGreaterEqual(two.summary["periodic"]["threaded_analysis_passes"], 1)
        self.assertEqual(one.metrics["carpet_area_mean_m2"], two.metrics["carpet_area_mean_m2"])
        self.assertGreater(one.metrics["carpet_area_mean_m2"], 0.0)
        np.testing.assert_array_equal(one.series["t_s"], two.series["t_s"])

    def test_set_paths(self):
        base = morpho.simulate(CONFIG4).metrics["swept_area_m2"]
        wide = morpho.simulate(CONFIG4, set={"restrictors[1].diameter": 2e-4}).metrics["swept_area_m2"]
        self.assertNotEqual(base, wide)

    def test_write(self):
        with tempfile.TemporaryDirectory() as d:
            morpho.simulate(CONFIG4).write(d)
            self.assertTrue(os.path.exists(os.path.join(d, "summary.json")))
            self.assertTrue(os.path.exists(os.path.join(d, "timeseries.csv")))


class Errors(unittest.TestCase):
    def test_located_message(self):
        with open(CONFIG4) as f:
            scene = json.load(f)
        scene["restrictors"][1]["diameter"] = -1.0
        with self.assertRaises(morpho.MorphoError) as cm:
            morpho.simulate(scene, base_dir=os.path.dirname(CONFIG4))
        self.assertEqual(cm.exception.status, "MO_ESCENE")
        self.assertTrue(cm.exception.is_input)
        self.assertIn("restrictors[1].diameter", str(cm.exception))

    def test_line_and_column_of_a_file(self):
        with tempfile.TemporaryDirectory() as d:
            p = os.path.join(d, "bad.json")
            with open(p, "w") as f:
                f.write('{\n  "name": "bad",\n  "sources": []\n}\n')
            with self.assertRaises(morpho.MorphoError) as cm:
                morpho.simulate(p)
            self.assertTrue(str(cm.exception).startswith(p + ":3:"), str(cm.exception))

    def test_bad_set_path(self):
        with self.assertRaises(morpho.MorphoError):
            morpho.simulate(CONFIG4, set={"restrictors[9].diameter": 1e-4})


class Searches(unittest.TestCase):
    def test_sweep_table(self):
        t = morpho.sweep(os.path.join(SRC, "tests", "data", "sweep-grid.json"))
        self.assertIn("index", t)
        n = len(t["index"])
        self.assertGreater(n, 1)
        self.assertTrue(np.all(t["ok"] == 1))
        self.assertEqual(len(t["message"]), n)

    def test_optimize(self):
        o = morpho.optimize(os.path.join(SRC, "tests", "data", "opt-small.json"), starts=2, max_evals=12, seed=3)
        self.assertIn("best", o)
        h = o["history"]
        self.assertEqual(len(h["evaluation"]), o["evaluations"])
        # history.csv has 10 significant digits
        self.assertAlmostEqual(float(np.min(h["objective"])), o["best"]["evaluation"]["objective"], delta=1e-8)

    def test_progress_callback(self):
        seen = []
        morpho.sweep(os.path.join(SRC, "tests", "data", "sweep-grid.json"), progress=seen.append)
        for p in seen:
            self.assertIn("sweep", p["task"])


class Registry(unittest.TestCase):
    def test_names(self):
        names = morpho.metric_names()
        self.assertIn("swept_area_m2", names)
        self.assertIn("stroke[i]", names)
        self.assertRegex(morpho.version(), r"^\d+\.\d+\.\d+$")


if __name__ == "__main__":
    unittest.main()
