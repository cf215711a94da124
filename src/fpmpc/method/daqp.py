"""DAQP through its C interface, so that compiled code solves a QP without a round trip to Python.

Through ``daqp.Model``, one warm-started solve of fpmpc's rotation QP costs about 12 us from Python,
of which DAQP itself reports 2.5 us: the arrays are checked and copied on the way in and out, and a
dictionary is built for every result. The daqp extension module also exports DAQP's C
functions (``setup_daqp_main``, ``daqp_update_ldp``, ``daqp_solve``, ...). :class:`DaqpWorkspace`
sets up a workspace through them with ``ctypes``, over vectors that its owner rewrites in place;
:func:`solve_in_place`, compiled, re-solves it. It is the same solver on the same data with the
same settings and warm start as ``daqp.Model``, so the results are identical (``tests/method/test_qp.py``).

The structures below mirror DAQP 0.11's ``types.h`` and ``api.h`` (the dependency is pinned to
0.11). :func:`check_layout` verifies the mirror against the installed library at import, and a
mismatch is an ImportError that names the version, not a crash.
"""

from __future__ import annotations

import ctypes
import importlib.metadata
import weakref

import daqp
import llvmlite.binding
import numba
import numpy as np
from numba import types
from numpy.typing import NDArray

from fpmpc.compiled import W1, compiled, i8

F = NDArray[np.float64]

#: The DAQP release series whose C structures are mirrored here.
SUPPORTED_SERIES = "0.11."
#: DAQP's update flags: the linear cost (``v``) and the constraint bounds (``d``) changed.
UPDATE_COST_AND_BOUNDS = 4 | 8

_int, _dbl, _ptr = ctypes.c_int, ctypes.c_double, ctypes.c_void_p


class _Problem(ctypes.Structure):
    """``DAQPProblem``: ``min 1/2 x'Hx + f'x  s.t.  blower <= [x; A x] <= bupper``."""

    _fields_ = [("n", _int), ("m", _int), ("ms", _int), ("H", _ptr), ("f", _ptr), ("A", _ptr),
                ("bupper", _ptr), ("blower", _ptr), ("sense", _ptr), ("break_points", _ptr),
                ("nh", _int), ("problem_type", _int)]


class _Settings(ctypes.Structure):
    """``DAQPSettings``."""

    _fields_ = [*((name, _dbl) for name in ("primal_tol", "dual_tol", "zero_tol", "pivot_tol",
                                            "progress_tol")),
                ("cycle_tol", _int), ("iter_limit", _int), ("fval_bound", _dbl),
                *((name, _dbl) for name in ("eps_prox", "eta_prox", "rho_soft", "rel_subopt",
                                            "abs_subopt", "sing_tol", "refactor_tol", "time_limit",
                                            "w_soft")),
                ("eq_reduction", _int), ("presolve", _int)]


class _Workspace(ctypes.Structure):
    """``DAQPWorkspace``; fpmpc reads only ``n``, ``m``, ``ms`` and ``settings``."""

    _fields_ = [("qp", _ptr), ("n", _int), ("m", _int), ("ms", _int),
                *((name, _ptr) for name in ("M", "dupper", "dlower", "Rinv", "v", "sense", "scaling",
                                            "RinvD", "x", "xold", "lam", "lam_star", "u")),
                ("fval", _dbl), *((name, _ptr) for name in ("L", "D", "xldl", "zldl")),
                ("reuse_ind", _int), ("WS", _ptr), ("n_active", _int), ("iterations", _int),
                ("sing_ind", _int), ("prox_mask", _ptr), ("n_prox", _int), ("soft_slack", _dbl),
                ("settings", _ptr), ("bnb", _ptr), ("outer_iter", _int),
                *((name, _ptr) for name in ("hierarchy", "avi", "eq", "timer", "Mu", "rho_ls",
                                            "rho_us", "w_ls", "w_us")),
                ("state", _int)]


class _Result(ctypes.Structure):
    """``DAQPResult``; :func:`solve_in_place` reads it as the float64 words of :data:`RESULT_WORDS`."""

    _fields_ = [("x", _ptr), ("lam", _ptr), ("fval", _dbl), ("soft_slack", _dbl),
                ("exitflag", _int), ("iter", _int), ("nodes", _int), ("solve_time", _dbl),
                ("setup_time", _dbl)]


#: Size of ``DAQPResult`` in float64 words; the exit flag and iteration count are the int32 words
#: ``EXITFLAG_INT`` and ``ITER_INT``, the solver's own time [s] the float64 word ``SOLVE_TIME_WORD``.
RESULT_WORDS = ctypes.sizeof(_Result) // 8
EXITFLAG_INT, ITER_INT = _Result.exitflag.offset // 4, _Result.iter.offset // 4
SOLVE_TIME_WORD = _Result.solve_time.offset // 8

_LIB = ctypes.CDLL(daqp.__file__)
_LIB.setup_daqp_main.argtypes = [_ptr, _ptr, _ptr, _int]
_LIB.setup_daqp_main.restype = _int
for _name in ("allocate_daqp_settings", "free_daqp_workspace", "free_daqp_ldp"):
    getattr(_LIB, _name).argtypes = [_ptr]
    getattr(_LIB, _name).restype = None


def _settings(work: _Workspace) -> _Settings:
    """The settings that ``allocate_daqp_settings`` gave ``work``."""
    return ctypes.cast(work.settings, ctypes.POINTER(_Settings)).contents


def check_layout() -> None:
    """Raise ImportError unless the installed DAQP has the structures mirrored here."""
    version = importlib.metadata.version("daqp")
    if not version.startswith(SUPPORTED_SERIES):
        raise ImportError(f"daqp: fpmpc needs DAQP {SUPPORTED_SERIES}x, found {version}")
    # Settings are the one pointer allocate_daqp_settings writes into a zeroed workspace.
    work = _Workspace()
    _LIB.allocate_daqp_settings(ctypes.byref(work))
    try:
        words = np.frombuffer(bytes(work), dtype=np.uint64)
        settings = _settings(work) if work.settings else None
        if (np.flatnonzero(words).tolist() != [_Workspace.settings.offset // 8] or settings is None
                or settings.iter_limit <= 0 or not 0 < settings.primal_tol < 1):
            raise ImportError(f"daqp {version}: its workspace does not have the layout fpmpc expects")
    finally:
        _LIB.free_daqp_workspace(ctypes.byref(work))  # frees the settings


check_layout()
if numba.config.DISABLE_JIT:  # NUMBA_DISABLE_JIT=1: the same C functions, through ctypes
    _update_ldp, _solve = _LIB.daqp_update_ldp, _LIB.daqp_solve
    _update_ldp.argtypes, _update_ldp.restype = [_int, _ptr, _ptr], _int
    _solve.argtypes, _solve.restype = [_ptr, _ptr], None
else:  # compiled code calls DAQP by symbol name, made visible to numba's linker
    llvmlite.binding.load_library_permanently(daqp.__file__)
    _update_ldp = types.ExternalFunction("daqp_update_ldp",
                                         types.int32(types.int32, types.intp, types.intp))
    _solve = types.ExternalFunction("daqp_solve", types.void(types.intp, types.intp))


class DaqpWorkspace:
    """A DAQP workspace set up once over ``H``, ``A`` and the vectors ``f``, ``lower``, ``upper``.

    DAQP keeps pointers to the vectors: the owner rewrites them in place and calls
    :func:`solve_in_place` with :attr:`handles`; the solution is written to :attr:`x`. The
    arrays are kept alive here, and the workspace is freed with this object.
    """

    def __init__(self, H: F, f: F, A: F, lower: F, upper: F, tolerance: float, iter_limit: int,
                 eps_prox: float) -> None:
        for name, vector in (("f", f), ("lower", lower), ("upper", upper)):
            if vector.dtype != np.float64 or not vector.flags.c_contiguous or not vector.flags.writeable:
                raise ValueError(f"{name}: DAQP reads it in place, so it must be a writable, "
                                 "contiguous float64 vector")
        self._H, self._A = np.ascontiguousarray(H, dtype=float), np.ascontiguousarray(A, dtype=float)
        self._vectors = (f, lower, upper)
        m = lower.shape[0]
        self._sense = np.zeros(m, dtype=np.intc)
        self._problem = _Problem(self._H.shape[0], m, m - self._A.shape[0], self._H.ctypes.data,
                                 f.ctypes.data, self._A.ctypes.data, upper.ctypes.data,
                                 lower.ctypes.data, self._sense.ctypes.data, None, 0, 0)
        self._work = _Workspace()
        _LIB.allocate_daqp_settings(ctypes.byref(self._work))
        settings = _settings(self._work)
        settings.primal_tol, settings.iter_limit, settings.eps_prox = tolerance, iter_limit, eps_prox
        setup_time = _dbl(0.0)
        flag = _LIB.setup_daqp_main(ctypes.byref(self._problem), ctypes.byref(self._work),
                                    ctypes.byref(setup_time), 0)
        if flag < 0:
            raise RuntimeError(f"DAQP setup failed with exit flag {flag}")
        if (self._work.n, self._work.m, self._work.ms) != (self._problem.n, m, self._problem.ms):
            raise RuntimeError("DAQP workspace: sizes differ from the problem's after setup")
        weakref.finalize(self, _free, self._work)
        #: [-] the solution vector that DAQP writes
        self.x = np.zeros(self._problem.n)
        self._lam = np.zeros(m)
        #: the result's float64 words, and the same memory as int32 words
        self.result_words = np.zeros(RESULT_WORDS)
        self.result_ints = self.result_words.view(np.intc)
        self._result = _Result.from_buffer(self.result_words)
        self._result.x, self._result.lam = self.x.ctypes.data, self._lam.ctypes.data
        #: ``(workspace, problem, result)`` addresses
        self.handles = (ctypes.addressof(self._work), ctypes.addressof(self._problem),
                        ctypes.addressof(self._result))


def _free(work: _Workspace) -> None:
    _LIB.free_daqp_workspace(ctypes.byref(work))
    _LIB.free_daqp_ldp(ctypes.byref(work))


@compiled(i8, i8, i8, W1, types.Array(types.int32, 1, "A"))
def solve_in_place(work: int, problem: int, result: int, words: F,
                   ints: NDArray[np.int32]) -> tuple[int, int, float]:
    """Re-solve the workspace after its vectors changed: ``(exit flag, iterations, solve time [s])``.

    ``words`` and ``ints`` are the result's float64 and int32 views (:class:`DaqpWorkspace`).
    """
    flag = _update_ldp(UPDATE_COST_AND_BOUNDS, work, problem)
    if flag < 0:
        return flag, 0, 0.0
    _solve(result, work)
    return ints[EXITFLAG_INT], ints[ITER_INT], words[SOLVE_TIME_WORD]
