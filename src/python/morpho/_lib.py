"""ctypes declarations of libmorpho's public C API (include/morpho/).

Only this module knows C: the rest of the package calls the functions
declared here.  The library is found, in order, at $MORPHO_LIBRARY, at the
path the build or the install wrote into _config.py, and by the linker's
search (ctypes.util.find_library).
"""

import ctypes
import ctypes.util
import os

MO_ERROR_MAX = 1024
MO_PROBLEM_OPTIMIZE = 0
MO_PROBLEM_SWEEP = 1
MO_EINTERRUPTED = 10  # morpho/status.h order; checked against mo_status_name at load


class Error(ctypes.Structure):
    _fields_ = [("msg", ctypes.c_char * MO_ERROR_MAX)]


class Interrupt(ctypes.Structure):
    _fields_ = [("raised", ctypes.c_int)]


class Progress(ctypes.Structure):
    _fields_ = [
        ("task", ctypes.c_char_p),
        ("done", ctypes.c_long),
        ("total", ctypes.c_long),
        ("elapsed_s", ctypes.c_double),
        ("eta_s", ctypes.c_double),
        ("detail", ctypes.c_char_p),
    ]


LOG_FN = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p)
PROGRESS_FN = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.POINTER(Progress))


class Hooks(ctypes.Structure):
    _fields_ = [
        ("log", LOG_FN),
        ("progress", PROGRESS_FN),
        ("user", ctypes.c_void_p),
        ("interrupt", ctypes.POINTER(Interrupt)),
        ("progress_interval_s", ctypes.c_double),
    ]


class SimulateOptions(ctypes.Structure):
    _fields_ = [("hooks", Hooks), ("analysis_thread", ctypes.c_int)]


class SweepOptions(ctypes.Structure):
    _fields_ = [("threads", ctypes.c_int), ("hooks", Hooks), ("journal", ctypes.c_char_p), ("resume", ctypes.c_int)]


class OptimizeOptions(ctypes.Structure):
    _fields_ = [
        ("threads", ctypes.c_int),
        ("seed_set", ctypes.c_int),
        ("seed", ctypes.c_uint),
        ("starts", ctypes.c_int),
        ("max_evals", ctypes.c_int),
        ("max_time", ctypes.c_double),
        ("algorithm", ctypes.c_char_p),
        ("hooks", Hooks),
        ("journal", ctypes.c_char_p),
        ("resume", ctypes.c_int),
        ("strategy", ctypes.c_char_p),
        ("max_total_evals", ctypes.c_long),
    ]


def _find_library():
    env = os.environ.get("MORPHO_LIBRARY")
    if env:
        return env
    try:
        from . import _config  # written by the build or by cmake --install

        if os.path.exists(_config.LIBRARY):
            return _config.LIBRARY
    except ImportError:
        pass
    found = ctypes.util.find_library("morpho")
    if found:
        return found
    raise OSError("libmorpho not found: set MORPHO_LIBRARY to the path of libmorpho.so")


lib = ctypes.CDLL(_find_library())

_vp = ctypes.c_void_p
_pvp = ctypes.POINTER(ctypes.c_void_p)
_perr = ctypes.POINTER(Error)
_size = ctypes.c_size_t


def _declare(name, restype, *argtypes):
    f = getattr(lib, name)
    f.restype = restype
    f.argtypes = list(argtypes)


_declare("mo_version_string", ctypes.c_char_p)
_declare("mo_status_name", ctypes.c_char_p, ctypes.c_int)
_declare("mo_status_is_input", ctypes.c_int, ctypes.c_int)
_declare("mo_interrupt_raise", None, ctypes.POINTER(Interrupt))
_declare("mo_default_hooks", Hooks)
# scenes
_declare("mo_scene_load", ctypes.c_int, ctypes.c_char_p, _pvp, _perr)
_declare("mo_scene_parse", ctypes.c_int, ctypes.c_char_p, _size, ctypes.c_char_p, _pvp, _perr)
_declare("mo_scene_free", None, _vp)
_declare("mo_scene_json", _size, _vp, ctypes.c_char_p, _size)
_declare("mo_scene_set", ctypes.c_int, _vp, ctypes.c_char_p, ctypes.c_char_p, _perr)
_declare("mo_simulate_scene", ctypes.c_int, _vp, ctypes.POINTER(Hooks), _pvp, _perr)
_declare("mo_default_simulate_options", SimulateOptions)
_declare("mo_simulate_scene_with", ctypes.c_int, _vp, ctypes.POINTER(SimulateOptions), _pvp, _perr)
# results
_declare("mo_result_free", None, _vp)
_declare("mo_metric_count", ctypes.c_int)
_declare("mo_metric_name", ctypes.c_char_p, ctypes.c_int)
_declare("mo_metric_unit", ctypes.c_char_p, ctypes.c_int)
_declare("mo_result_metric", ctypes.c_int, _vp, ctypes.c_char_p, ctypes.POINTER(ctypes.c_double), _perr)
_declare("mo_result_converged", ctypes.c_int, _vp)
_declare("mo_result_cycles", ctypes.c_int, _vp)
_declare("mo_result_warning_count", ctypes.c_int, _vp)
_declare("mo_result_warning", ctypes.c_char_p, _vp, ctypes.c_int)
_declare("mo_result_warning_code", ctypes.c_char_p, _vp, ctypes.c_int)
_declare("mo_result_series_columns", ctypes.c_int, _vp)
_declare("mo_result_series_rows", ctypes.c_int, _vp)
_declare("mo_result_series_name", ctypes.c_char_p, _vp, ctypes.c_int)
_declare("mo_result_series_data", ctypes.POINTER(ctypes.c_double), _vp)
_declare("mo_result_summary_json", _size, _vp, ctypes.c_char_p, _size)
_declare("mo_result_write", ctypes.c_int, _vp, ctypes.c_char_p, _perr)
# searches
_declare("mo_problem_load", ctypes.c_int, ctypes.c_char_p, ctypes.c_int, _pvp, _perr)
_declare("mo_problem_parse", ctypes.c_int, ctypes.c_char_p, _size, ctypes.c_char_p, ctypes.c_int, _pvp, _perr)
_declare("mo_problem_free", None, _vp)
_declare("mo_default_sweep_options", SweepOptions)
_declare("mo_sweep", ctypes.c_int, _vp, ctypes.POINTER(SweepOptions), _pvp, _perr)
_declare("mo_sweep_result_free", None, _vp)
_declare("mo_sweep_csv", _size, _vp, _vp, ctypes.c_char_p, _size)
_declare("mo_sweep_write", ctypes.c_int, _vp, _vp, ctypes.c_char_p, _perr)
_declare("mo_default_optimize_options", OptimizeOptions)
_declare("mo_optimize", ctypes.c_int, _vp, ctypes.POINTER(OptimizeOptions), _pvp, _perr)
_declare("mo_opt_result_free", None, _vp)
_declare("mo_opt_json", _size, _vp, _vp, ctypes.c_char_p, _size)
_declare("mo_opt_history_csv", _size, _vp, _vp, ctypes.c_char_p, _size)
_declare("mo_opt_write", ctypes.c_int, _vp, _vp, ctypes.c_char_p, _perr)

if lib.mo_status_name(MO_EINTERRUPTED) != b"MO_EINTERRUPTED":
    raise ImportError("libmorpho's status list does not match this package (MO_EINTERRUPTED)")


def text(fn, *args):
    """Call a (..., char *buf, size_t cap) -> size_t function twice: size, then fill."""
    n = fn(*args, None, 0)
    buf = ctypes.create_string_buffer(n + 1)
    fn(*args, buf, n + 1)
    return buf.value.decode("utf-8")
