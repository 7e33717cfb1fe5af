"""morpho: design fluidic soft-actuator networks sequenced by their own mechanics.

Python bindings over the C library (libmorpho.so, through ctypes).

    import morpho
    r = morpho.simulate("problems/fig3-config4.json")       # or a dict
    r.metrics["swept_area_m2"], r.summary["cycles_simulated"]
    x, y = r.series["x_tip_m"], r.series["y_tip_m"]          # NumPy arrays

    table = morpho.sweep("problems/figS5-sweep.json")       # columns of sweep.csv
    best = morpho.optimize("problems/opt-waveform-area.json", starts=8)

A scene is a path to a JSON file, JSON text, or a dict with the same keys
(README, "Scenes").  Relative curve files of a dict or text scene are read
from base_dir (default: the current directory).  Errors raise MorphoError,
whose message names the place: "file:line:col: path: what is wrong,
expected ...".  A dict is read as json.dumps(scene, indent=2), the text
(MorphoError.text) that line:col point into.  Ctrl-C during a search stops it cleanly (the best design
so far is kept) and then raises KeyboardInterrupt.
"""

import csv
import ctypes
import io
import json
import os
import threading

import numpy as np

from . import _lib

__all__ = ["MorphoError", "Result", "simulate", "sweep", "optimize", "metric_names", "version"]


class MorphoError(Exception):
    """A failure reported by the library: .status (e.g. "MO_ESCENE") and the message.

    .text is the JSON text that the message's line:col point into when the
    scene was given as text or as a dict (a dict is read as
    json.dumps(scene, indent=2)), and None for a scene file.
    """

    def __init__(self, status, message, text=None):
        super().__init__(message)
        self.text = text
        self.status = _lib.lib.mo_status_name(status).decode()
        self.code = status
        self.is_input = bool(_lib.lib.mo_status_is_input(status))


def version():
    """The library's version, e.g. "0.2.0"."""
    return _lib.lib.mo_version_string().decode()


def metric_names():
    """Names of the metrics a result defines (indexed ones as name[i])."""
    return [_lib.lib.mo_metric_name(i).decode() for i in range(_lib.lib.mo_metric_count())]


def _check(status, err, text=None):
    if status != 0:
        raise MorphoError(status, err.msg.decode("utf-8", "replace"), text)


def _source(scene, base_dir):
    """(path, None) for a scene file, or (None, (text, origin)) for text and dicts."""
    if isinstance(scene, dict):
        text = json.dumps(scene, indent=2)  # one key a line: messages' line:col point into it
    elif isinstance(scene, (str, os.PathLike)) and not str(scene).lstrip().startswith("{"):
        return os.fspath(scene), None
    else:
        text = str(scene)
    base = os.path.abspath(base_dir if base_dir is not None else os.getcwd())
    return None, (text.encode("utf-8"), os.path.join(base, "<scene>").encode())


class _Handle:
    """An owned C pointer freed with its free function."""

    def __init__(self, free):
        self.ptr = ctypes.c_void_p()
        self._free = free
        self.text = None  # the JSON text a scene or problem was parsed from (None: a file)

    def close(self):
        if self.ptr:
            self._free(self.ptr)
            self.ptr = ctypes.c_void_p()

    def __del__(self):
        self.close()


def _load_scene(scene, base_dir):
    h = _Handle(_lib.lib.mo_scene_free)
    err = _lib.Error()
    path, text = _source(scene, base_dir)
    h.text = text[0].decode("utf-8") if text else None
    if path is not None:
        st = _lib.lib.mo_scene_load(path.encode(), ctypes.byref(h.ptr), ctypes.byref(err))
    else:
        st = _lib.lib.mo_scene_parse(text[0], len(text[0]), text[1], ctypes.byref(h.ptr), ctypes.byref(err))
    _check(st, err, h.text)
    return h


def _load_problem(scene, kind, base_dir):
    h = _Handle(_lib.lib.mo_problem_free)
    err = _lib.Error()
    path, text = _source(scene, base_dir)
    h.text = text[0].decode("utf-8") if text else None
    if path is not None:
        st = _lib.lib.mo_problem_load(path.encode(), kind, ctypes.byref(h.ptr), ctypes.byref(err))
    else:
        st = _lib.lib.mo_problem_parse(text[0], len(text[0]), text[1], kind, ctypes.byref(h.ptr), ctypes.byref(err))
    _check(st, err, h.text)
    return h


class _Run:
    """Hooks for one call: progress and log callbacks, and an interrupt flag
    that Ctrl-C raises while the call runs on a worker thread."""

    def __init__(self, progress=None, log=None):
        self.flag = _lib.Interrupt(0)
        self.hooks = _lib.lib.mo_default_hooks()
        self.hooks.interrupt = ctypes.pointer(self.flag)
        self._keep = []
        if progress is not None:

            def on_progress(user, p):
                q = p.contents
                progress(
                    {
                        "task": q.task.decode(),
                        "done": q.done,
                        "total": q.total,
                        "elapsed_s": q.elapsed_s,
                        "eta_s": q.eta_s if q.eta_s >= 0 else None,
                        "detail": q.detail.decode() if q.detail else "",
                    }
                )

            cb = _lib.PROGRESS_FN(on_progress)
            self._keep.append(cb)
            self.hooks.progress = cb
            self.hooks.progress_interval_s = 1.0
        if log is not None:
            cb = _lib.LOG_FN(lambda user, level, line: log(level, line.decode()))
            self._keep.append(cb)
            self.hooks.log = cb

    def call(self, fn, *args):
        """fn(*args) on a worker thread; Ctrl-C raises the flag, waits, then re-raises.

        The wait is on an event the worker sets when fn returns, not on
        Thread.is_alive(): on Python 3.11 that reads False once a
        KeyboardInterrupt has interrupted join(), while the thread still runs.
        """
        out = {}
        done = threading.Event()

        def work():
            try:
                out["status"] = fn(*args)
            finally:
                done.set()

        threading.Thread(target=work, daemon=True).start()
        interrupted = False
        while True:
            try:
                if done.wait(0.1):
                    break
            except KeyboardInterrupt:
                _lib.lib.mo_interrupt_raise(ctypes.byref(self.flag))
                interrupted = True
        return out.get("status", _lib.MO_EINTERRUPTED), interrupted


class Result:
    """The result of a simulation.

    summary   the summary as a dict (README, "Outputs")
    metrics   every named metric (NaN where the scene does not define it)
    series    the converged cycle on the output grid: column name -> NumPy array
    warnings  list of warning lines
    warning_codes  their codes (README, "Warnings"), e.g. "flow-regime"
    converged whether the periodic steady state was reached
    """

    def __init__(self, handle):
        lib, r = _lib.lib, handle.ptr
        self.summary = json.loads(_lib.text(lib.mo_result_summary_json, r))
        self.converged = bool(lib.mo_result_converged(r))
        self.cycles = lib.mo_result_cycles(r)
        self.warnings = [lib.mo_result_warning(r, i).decode() for i in range(lib.mo_result_warning_count(r))]
        self.warning_codes = [lib.mo_result_warning_code(r, i).decode() for i in range(lib.mo_result_warning_count(r))]
        self.metrics = {}
        err = _lib.Error()
        value = ctypes.c_double()
        for name in metric_names():
            if name.endswith("[i]"):
                continue
            _check(lib.mo_result_metric(r, name.encode(), ctypes.byref(value), ctypes.byref(err)), err)
            self.metrics[name] = value.value
        ncol, nrow = lib.mo_result_series_columns(r), lib.mo_result_series_rows(r)
        data = lib.mo_result_series_data(r)
        table = np.ctypeslib.as_array(data, shape=(nrow, ncol)).copy() if nrow and ncol else np.zeros((0, ncol))
        self.series = {lib.mo_result_series_name(r, j).decode(): table[:, j] for j in range(ncol)}
        self._handle = handle

    def stroke(self, i):
        """Curvature stroke of the i-th array actuator (of actuator i without an array), 1/m."""
        err = _lib.Error()
        value = ctypes.c_double()
        _check(_lib.lib.mo_result_metric(self._handle.ptr, f"stroke[{i}]".encode(), ctypes.byref(value), ctypes.byref(err)), err)
        return value.value

    def write(self, folder):
        """Write summary.json and timeseries.csv into folder."""
        err = _lib.Error()
        _check(_lib.lib.mo_result_write(self._handle.ptr, os.fspath(folder).encode(), ctypes.byref(err)), err)


def _spare_core():
    """Whether this process may use a second core (as `morpho simulate` decides)."""
    try:
        return len(os.sched_getaffinity(0)) >= 2
    except AttributeError:
        return (os.cpu_count() or 1) >= 2


def simulate(scene, set=None, base_dir=None, log=None, analysis_thread=None):
    """Simulate a scene to its periodic steady state and return a Result.

    set: {scene path: value} applied first, e.g. {"restrictors[1].diameter": 2e-4}.
    analysis_thread: analyse the converged cycle on a second thread while it is
    integrated (the same results, bit for bit; it pays from 32 actuators up).
    None (default): when this process may use two cores or more, as `morpho
    simulate` does; pass False when you run simulations in parallel yourself.
    """
    h = _load_scene(scene, base_dir)
    err = _lib.Error()
    for path, value in (set or {}).items():
        _check(_lib.lib.mo_scene_set(h.ptr, path.encode(), json.dumps(value).encode(), ctypes.byref(err)), err, h.text)
    run = _Run(log=log)
    opts = _lib.lib.mo_default_simulate_options()
    opts.hooks = run.hooks
    opts.analysis_thread = int(_spare_core() if analysis_thread is None else bool(analysis_thread))
    r = _Handle(_lib.lib.mo_result_free)
    st, interrupted = run.call(_lib.lib.mo_simulate_scene_with, h.ptr, ctypes.byref(opts), ctypes.byref(r.ptr), ctypes.byref(err))
    if interrupted:
        raise KeyboardInterrupt
    _check(st, err)
    return Result(r)


def _table(text):
    """CSV text -> {column: NumPy float array, or a list of strings}."""
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return {}
    names, body = rows[0], rows[1:]
    out = {}
    for j, name in enumerate(names):
        col = [row[j] if j < len(row) else "" for row in body]
        try:
            out[name] = np.array([float(v) for v in col])
        except ValueError:
            out[name] = col
    return out


def sweep(scene, threads=2, out=None, base_dir=None, progress=None, log=None):
    """Evaluate the scene's "sweep" block; returns the columns of sweep.csv.

    out: a folder to write sweep.csv and sweep.png into as well.
    """
    P = _load_problem(scene, _lib.MO_PROBLEM_SWEEP, base_dir)
    run = _Run(progress, log)
    o = _lib.lib.mo_default_sweep_options()
    o.threads = threads
    o.hooks = run.hooks
    R = _Handle(_lib.lib.mo_sweep_result_free)
    err = _lib.Error()
    st, interrupted = run.call(_lib.lib.mo_sweep, P.ptr, ctypes.byref(o), ctypes.byref(R.ptr), ctypes.byref(err))
    _check(st, err)
    if out is not None:
        _check(_lib.lib.mo_sweep_write(P.ptr, R.ptr, os.fspath(out).encode(), ctypes.byref(err)), err)
    table = _table(_lib.text(_lib.lib.mo_sweep_csv, P.ptr, R.ptr))
    if interrupted:
        raise KeyboardInterrupt
    return table


def optimize(scene, threads=2, seed=None, starts=None, max_evals=None, max_time=None, algorithm=None, out=None,
             base_dir=None, progress=None, log=None, strategy=None, max_total_evals=None):
    """Search the scene's "optimize" block; returns optimum.json as a dict, with
    every evaluation (history.csv) under "history" as columns.

    out: a folder to write optimum.json, history.csv, best-scene.json and
    convergence.png into as well.  strategy: "race" or "fixed" (starts alone
    selects "fixed"); max_total_evals: evaluations of the whole search.
    """
    P = _load_problem(scene, _lib.MO_PROBLEM_OPTIMIZE, base_dir)
    run = _Run(progress, log)
    o = _lib.lib.mo_default_optimize_options()
    o.threads = threads
    if seed is not None:
        o.seed_set, o.seed = 1, seed
    o.starts = starts or 0
    o.max_evals = max_evals or 0
    o.max_time = max_time or 0.0
    alg = algorithm.encode() if algorithm else None
    o.algorithm = alg
    strat = strategy.encode() if strategy else None
    o.strategy = strat
    o.max_total_evals = max_total_evals or 0
    o.hooks = run.hooks
    R = _Handle(_lib.lib.mo_opt_result_free)
    err = _lib.Error()
    st, interrupted = run.call(_lib.lib.mo_optimize, P.ptr, ctypes.byref(o), ctypes.byref(R.ptr), ctypes.byref(err))
    _check(st, err)
    if out is not None:
        _check(_lib.lib.mo_opt_write(P.ptr, R.ptr, os.fspath(out).encode(), ctypes.byref(err)), err)
    result = json.loads(_lib.text(_lib.lib.mo_opt_json, P.ptr, R.ptr))
    result["history"] = _table(_lib.text(_lib.lib.mo_opt_history_csv, P.ptr, R.ptr))
    if interrupted:
        raise KeyboardInterrupt
    return result
