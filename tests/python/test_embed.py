"""The package embedded in a threaded Python program, and errors of a dict scene.

1. A scene given as a dict is read as json.dumps(scene, indent=2): its
   errors name a line and column of that text (they all said "line 1" when
   the dict was dumped on one line), and MorphoError.text is the text they
   point into.
2. Python threads running morpho.simulate at once (the library is called
   through ctypes.CDLL, which releases the GIL during each call) give the
   same results, bit for bit, as the runs one after the other.
"""

import json
import os
import threading
import unittest

import numpy as np

import morpho

SRC = os.environ.get("MORPHO_SOURCE", os.path.join(os.path.dirname(__file__), "..", ".."))
PROBLEMS = os.path.join(SRC, "problems")
SCENES = [os.path.join(PROBLEMS, n + ".json") for n in ("fig3-config4", "fig4-metachrony")]
THREADS = 3
RUNS = 6


def load(path):
    with open(path) as f:
        return json.load(f)


class DictErrors(unittest.TestCase):
    def located(self, scene):
        with self.assertRaises(morpho.MorphoError) as cm:
            morpho.simulate(scene, base_dir=PROBLEMS)
        msg = str(cm.exception)
        where = msg.split(": ", 1)[0]
        line, col = (int(v) for v in where.rsplit(":", 2)[1:])
        self.assertIsNotNone(cm.exception.text, msg)
        self.assertGreater(line, 1, msg)  # a dict dumped on one line put every error on line 1
        return msg, cm.exception.text.splitlines()[line - 1], col

    def test_value_error_points_at_its_line(self):
        scene = load(SCENES[0])
        scene["restrictors"][1]["diameter"] = -1.0
        msg, line, col = self.located(scene)
        self.assertIn("restrictors[1].diameter", msg)
        self.assertTrue(line.strip().startswith('"diameter"'), msg)
        self.assertTrue(line[col - 1:].startswith("-1"), msg)

    def test_unknown_key_points_at_its_line(self):
        scene = load(SCENES[0])
        scene["actuators"][1]["typ"] = "NM-low"
        msg, line, col = self.located(scene)
        self.assertTrue(line[col - 1:].startswith('"typ"'), msg)

    def test_text_scene_keeps_its_own_lines(self):
        text = '{\n  "name": "bad",\n  "sources": []\n}\n'
        with self.assertRaises(morpho.MorphoError) as cm:
            morpho.simulate(text)
        self.assertIn(":3:", str(cm.exception))
        self.assertEqual(cm.exception.text, text)

    def test_file_scene_has_no_text(self):
        with self.assertRaises(morpho.MorphoError) as cm:
            morpho.simulate(os.path.join(PROBLEMS, "no-such-scene.json"))
        self.assertIsNone(cm.exception.text)


def fingerprint(r):
    return (r.cycles, r.warnings, sorted((k, np.float64(v).tobytes()) for k, v in r.metrics.items()),
            {k: v.tobytes() for k, v in r.series.items()})


class Threads(unittest.TestCase):
    def test_concurrent_runs_are_identical(self):
        serial = [fingerprint(morpho.simulate(p, analysis_thread=False)) for p in SCENES]
        got = [None] * RUNS
        errors = []

        def work(t):
            try:
                for j in range(t, RUNS, THREADS):
                    got[j] = fingerprint(morpho.simulate(SCENES[j % 2], analysis_thread=False))
            except Exception as e:  # noqa: BLE001 - reported below
                errors.append(e)

        threads = [threading.Thread(target=work, args=(t,)) for t in range(THREADS)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        self.assertEqual(errors, [])
        for j in range(RUNS):
            self.assertEqual(got[j], serial[j % 2], f"run {j}")


if __name__ == "__main__":
    unittest.main()
