"""Optional JIT: the physics kernels are plain scalar Python (math module) compiled by numba
when it is importable.  ``SHROUDFAN_NO_JIT=1`` runs the very same functions as plain Python
(slow, for debugging and for the test that the compiled and interpreted paths agree)."""

import hashlib
import os

FASTMATH = False  # measured: no gain on these kernels (bench/bench_model.py)
ENABLED = os.environ.get("SHROUDFAN_NO_JIT", "") not in ("1", "true", "yes")
try:
    if not ENABLED:
        raise ImportError
    import numba as _numba
except ImportError:  # pragma: no cover - exercised with SHROUDFAN_NO_JIT=1
    _numba = None
    ENABLED = False


def _source_digest():
    """Hash of every kernel source file: numba's on-disk cache does not notice a change in
    a *called* function's module, so the cache directory is keyed by all of them."""
    here = os.path.dirname(os.path.abspath(__file__))
    h = hashlib.sha256()
    for name in sorted(os.listdir(here)):
        if name.endswith(".py"):
            with open(os.path.join(here, name), "rb") as f:
                h.update(name.encode() + b"\0" + f.read())
    return h.hexdigest()[:16]


if _numba is not None and not os.environ.get("NUMBA_CACHE_DIR"):
    _base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    CACHE_DIR = os.path.join(_base, "shroudfan_sim", "numba-" + _source_digest())
    _numba.config.CACHE_DIR = CACHE_DIR


def njit(fn):
    """Compile ``fn`` in nopython mode with an on-disk cache, or return it unchanged.

    error_model="numpy": a division by zero gives inf/nan as in numpy instead of raising,
    so a diverging state propagates as NaN to the caller, which checks for it."""
    if _numba is None:
        return fn
    return _numba.njit(cache=True, fastmath=FASTMATH, nogil=True, error_model="numpy")(fn)


def njit_inline(fn):
    """As njit, inlined into its callers at numba's IR level (the named steps of a kernel
    cost no call: measured 5 % of the rotor evaluation as separate calls)."""
    if _numba is None:
        return fn
    return _numba.njit(
        cache=True, fastmath=FASTMATH, nogil=True, error_model="numpy", inline="always"
    )(fn)


def njit_parallel(fn):
    """As njit, with ``prange`` loops spread over the cores (batch drivers only)."""
    if _numba is None:
        return fn
    return _numba.njit(
        cache=True, fastmath=FASTMATH, nogil=True, parallel=True, error_model="numpy"
    )(fn)


if _numba is None:
    prange = range

    def get_num_threads():
        return 1

else:
    prange = _numba.prange
    get_num_threads = _numba.get_num_threads
