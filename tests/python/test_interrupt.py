"""Ctrl-C during a search (README, "Python": it stops the search cleanly and
raises KeyboardInterrupt).

The search runs on a worker thread while the main thread waits for it.  On
Python 3.11, Thread.is_alive() reads False once a KeyboardInterrupt has
interrupted Thread.join(), although the thread still runs: the wait ended
at the first Ctrl-C, the package raised MorphoError with an empty message,
and the search went on in the background over handles being freed.  Here
SIGINT arrives while a long search runs (its full budget takes minutes):
KeyboardInterrupt must come out, and the package must work afterwards.
"""

import os
import signal
import threading
import unittest

import morpho

SRC = os.environ.get("MORPHO_SOURCE", os.path.join(os.path.dirname(__file__), "..", ".."))
SEARCH = os.path.join(SRC, "problems", "opt-waveform-area.json")
CONFIG4 = os.path.join(SRC, "problems", "fig3-config4.json")


class Interrupt(unittest.TestCase):
    def setUp(self):
        self.old = signal.signal(signal.SIGINT, signal.default_int_handler)

    def tearDown(self):
        signal.signal(signal.SIGINT, self.old)

    def test_ctrl_c_raises_keyboard_interrupt(self):
        timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
        timer.start()
        try:
            with self.assertRaises(KeyboardInterrupt):
                morpho.optimize(SEARCH, threads=2)
        finally:
            timer.cancel()
        r = morpho.simulate(CONFIG4)
        self.assertTrue(r.converged)


if __name__ == "__main__":
    unittest.main()
