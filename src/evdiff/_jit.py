"""One place that decides how physics kernels are compiled.

Every kernel in evdiff is plain scalar Python over float64 arrays, decorated with
:func:`njit`. With numba it is compiled (and cached on disk, so a second process does not
compile again); with ``NUMBA_DISABLE_JIT=1`` numba hands back the Python function itself,
so the very same source runs as Python for debugging and coverage.

Cache location. numba checks a cached kernel only against its *own* file, so a kernel that
calls one in another file (the vehicle model calls the tyre) would keep stale machine code
after the callee changed. evdiff therefore keeps its cache in a folder named after a
fingerprint of its compiled sources (the kernel folders, `_tables.py`, `layout.py`,
`_mathfn.py`) and the numba version: any change to them starts a fresh cache. The folder is
``$NUMBA_CACHE_DIR/evdiff-<fingerprint>`` if that variable is set (a user's choice wins),
else ``<platform cache>/evdiff/numba/<fingerprint>`` (``$XDG_CACHE_HOME``, by default
``~/.cache``); folders of older sources that no evdiff has started from for 30 days are
removed. Only the functions compiled through :func:`njit` go there: importing evdiff leaves
numba's own cache setting (``numba.config.CACHE_DIR``) alone, so a user's
``@numba.njit(cache=True)`` functions stay where numba puts them.

A cache that survives moving the sources. numba keys a cached function on its file's
modification time and size and files it under a folder derived from the file's absolute
path, so a second clone (or a ``git checkout`` that touches the files) compiles everything
again. evdiff's locator files a function under its path inside the package and stamps it
with the hash of the file's content: two clones of the same sources share one cache.

First use. Compiling a new (plant, driver, controller) combination takes tens of seconds;
:func:`compile_notice` logs one INFO line on the ``evdiff`` logger when a first call is
still running after half a second (a load from the cache is faster than that), so a user
knows why the first run waits.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import itertools
import logging
import os
import threading
from pathlib import Path

import numba
import numba.core.options
import numpy as np
from numba.core.caching import (
    CompileResultCacheImpl, FunctionCache, IndexDataCacheFile, _CacheLocator, _SourceFileBackedLocatorMixin,
)
from numba.core.dispatcher import Dispatcher


# the folders whose sources are compiled (kernels, and the constants they read)
_KERNEL_FOLDERS = ("tyre", "roads", "models", "controllers", "drivers", "scenarios", "sensing", "simulation")
# shared kernels and the layouts they index with, outside those folders
_KERNEL_FILES = (Path(__file__).parent / "_tables.py", Path(__file__).parent / "layout.py",
                 Path(__file__).parent / "_mathfn.py")


def _fingerprint() -> str:
    h = hashlib.sha1(numba.__version__.encode())
    root = Path(__file__).parent
    files = [Path(__file__), *_KERNEL_FILES] + [p for d in _KERNEL_FOLDERS for p in (root / d).rglob("*.py")]
    for p in sorted(files):
        h.update(p.relative_to(root).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def _cache_dir() -> str:
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        return str(Path(user) / f"evdiff-{_fingerprint()}")
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return str(base / "evdiff" / "numba" / _fingerprint())


_STALE_S = 30 * 24 * 3600  # a cache folder no evdiff has started from for 30 days is removed


def _prune_stale(current: Path) -> None:
    """Mark ``current`` as used now and remove sibling evdiff cache folders unused for
    ``_STALE_S`` (left by older versions of the sources). Never fails the import."""
    import shutil
    import time

    try:
        current.mkdir(parents=True, exist_ok=True)
        os.utime(current)
        now = time.time()
        for sibling in current.parent.iterdir():
            # in a user's NUMBA_CACHE_DIR only evdiff's own folders; in evdiff's, all
            own = sibling.name.startswith("evdiff-") if current.name.startswith("evdiff-") else True
            if sibling != current and sibling.is_dir() and own and now - sibling.stat().st_mtime > _STALE_S:
                shutil.rmtree(sibling, ignore_errors=True)
    except OSError:
        pass


CACHE_DIR = _cache_dir()
"""Where evdiff's compiled functions are cached (see the module docstring)."""
_prune_stale(Path(CACHE_DIR))
_ROOT = Path(__file__).resolve().parent


class _EvdiffLocator(_SourceFileBackedLocatorMixin, _CacheLocator):
    """Files a function under :data:`CACHE_DIR`: evdiff's own by their folder inside the
    package, others by a hash of their folder; stamped with the content of their file."""

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        path = Path(py_file).resolve()
        try:
            sub = path.parent.relative_to(_ROOT).as_posix() or "evdiff"
            sub = "evdiff" if sub == "." else f"evdiff-{sub.replace('/', '-')}"
        except ValueError:
            sub = f"{path.parent.name}-{hashlib.sha1(str(path.parent).encode()).hexdigest()[:12]}"
        self._cache_path = os.path.join(CACHE_DIR, sub)

    def get_cache_path(self):
        return self._cache_path

    def get_source_stamp(self):
        return _file_digest(self._py_file)


class _EvdiffCacheImpl(CompileResultCacheImpl):
    _locator_classes = [_EvdiffLocator]


# Processes compiling at once. numba keeps one index file per function (its overloads, by key)
# and numbers the data files in the order they are saved; saving loads the index, picks the
# first free number, writes the index and then the data, with no lock. Two processes that
# compile two overloads of one function at the same time (a process-pool sweep or league on a
# cold cache: every closed loop is an overload of the same closure ``run``) can both pick
# number 1; the index then names one key and the data file holds the other's machine code,
# and every later process loads the wrong code for that key, silently (a league cell of the
# open differential came out as the locked one's). evdiff's cache file names each data file
# after its key, so two keys never share one, and holds a lock on the index while it saves or
# loads, so no entry is lost. tests/test_jit_cache.py races processes on it.
try:
    import fcntl
except ImportError:  # not POSIX: no lock (the keyed names still keep keys apart)
    fcntl = None


class _KeyedIndexDataCacheFile(IndexDataCacheFile):
    """numba's index and data files, safe when several processes save at once (see above)."""

    @contextlib.contextmanager
    def _locked(self, exclusive: bool):
        if fcntl is None:
            yield
            return
        os.makedirs(self._cache_path, exist_ok=True)
        with open(self._index_path + ".lock", "a+b") as fh:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
            try:
                yield
            finally:
                fcntl.flock(fh.fileno(), fcntl.LOCK_UN)

    def _keyed_name(self, key) -> str:
        digest = hashlib.sha1(repr(key).encode()).hexdigest()[:20]
        return self._data_name_pattern.replace("{number:d}", digest)

    def save(self, key, data):
        with self._locked(exclusive=True):
            overloads = self._load_index()
            name = self._keyed_name(key)
            if overloads.get(key) != name:
                overloads[key] = name
                self._save_index(overloads)
            self._save_data(name, data)

    def load(self, key):
        with self._locked(exclusive=False):
            return super().load(key)


class _EvdiffCache(FunctionCache):
    """numba's function cache, in evdiff's folder, keyed by content (module docstring), safe
    for processes that compile at once (above)."""

    _impl_class = _EvdiffCacheImpl

    def __init__(self, py_func):
        super().__init__(py_func)
        self._cache_file = _KeyedIndexDataCacheFile(cache_path=self._cache_path,
                                                     filename_base=self._impl.filename_base,
                                                     source_stamp=self._impl.locator.get_source_stamp())


# Symbol names. numba names a compiled function after its qualified name, its argument types
# and a number from a per-process counter that starts at 1 (numba.core.bytecode.
# FunctionIdentity), and links the functions a kernel calls into its machine code under those
# names as one-definition-rule symbols. Two processes that run the same program compile
# different closures of one factory (the derivatives of two drive layouts) under the same
# name whenever their counters happen to agree, and forked workers inherit the counter. A
# process that then loads both from the cache links the second car's loop to the first car's
# function: the open differential ran the spool's physics in a league run
# (tests/test_jit_cache.py reproduces it with two small closures). evdiff starts the counter
# of every process, and of every forked child, at a random offset below 2**46, so two
# processes' names coincide with a chance of about 1e-10 per pair.
def _spread_function_ids() -> None:
    from numba.core.bytecode import FunctionIdentity

    FunctionIdentity._unique_ids = itertools.count(1 + int.from_bytes(os.urandom(6), "little") % (1 << 46))


_spread_function_ids()
if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_spread_function_ids)

_log = logging.getLogger("evdiff")
NOTICE_AFTER_S = 0.5  # a first call still running after this is compiling, not loading


@contextlib.contextmanager
def compile_notice(dispatcher, what: str):
    """Around the first call of ``dispatcher``: log one INFO line if it is still running
    after :data:`NOTICE_AFTER_S` (it is compiling ``what``)."""
    if not isinstance(dispatcher, Dispatcher) or dispatcher.signatures:
        yield
        return
    timer = threading.Timer(NOTICE_AFTER_S, _log.info,
                            ("compiling %s (first use, ~20-60 s; cached afterwards in %s)", what, CACHE_DIR))
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()

# cache=True writes the compiled machine code to the folder above, which is what makes the
# second process start fast. fastmath stays off: the physics must give the same numbers as
# its Python execution. error_model="numpy" drops the per-division zero checks of Python
# semantics (the kernels guard their own divisions), which is worth ~15 % in the tyre kernel.
_OPTIONS = {"cache": True, "fastmath": False, "nogil": True, "error_model": "numpy"}

# Reference counting. numba's runtime (NRT) keeps an atomic reference count on every array
# a compiled function receives: an atomic increment on entry and a decrement on exit for
# each array argument, and more around inlined calls. Its pruning pass removes only pairs
# that meet in simple control flow, so in branchy scalar code like the tyre most survive
# (numba issues #2345, #2350; the maintainers' advice there is ``_nrt=False``). The kernels
# only read and write arrays their caller owns and never allocate, so they are compiled
# without NRT: on the 15 s closed-loop run this took the time from ~26 ms to ~15 ms (the
# atomics were ~40 % of it). The few functions that do allocate say ``allocates=True``; a
# kernel that allocates without it fails to compile, it cannot run wrong.
_HAS_NRT_OPTION = hasattr(numba.core.options.DefaultOptions, "_nrt")


# Closures. The closed loop is built by a factory from the kernels it runs (the plant's,
# the controller's, the driver's), which it closes over; numba compiles each such closure
# with the kernels as constants, so the calls are direct and inlinable. numba's own cache key
# for a closure hashes the pickled cell contents, and a pickled dispatcher carries a
# per-process id, so a closure would compile again in every process (numba issue #6264).
# evdiff keys a closure's cache entry on what its cells *are* instead: the module and
# qualified name of each kernel (recursively for kernels that are closures themselves) and
# the value of anything else, and the hash of each kernel's source file, so that editing a
# user's kernel in its file compiles it again (as numba itself does, a kernel that calls one
# in another file of the user's does not notice that file's edits; evdiff's own files are in
# the cache folder's fingerprint above).
def _identity(obj):
    if isinstance(obj, Dispatcher):
        f = obj.py_func
        return ("kernel", f.__module__, f.__qualname__, _file_digest(f.__code__.co_filename),
                tuple(_identity(c.cell_contents) for c in f.__closure__ or ()))
    if isinstance(obj, (tuple, list)):
        return (type(obj).__qualname__, tuple(_identity(o) for o in obj))
    if isinstance(obj, np.ndarray):  # its repr elides all but the ends of a long array
        return ("array", obj.dtype.str, obj.shape, hashlib.sha1(np.ascontiguousarray(obj).tobytes()).hexdigest())
    return ("value", type(obj).__qualname__, repr(obj))


@functools.lru_cache(maxsize=None)
def _file_digest(filename: str) -> str:
    """Hash of a kernel's source file: a user's controller edited in its file is a new key
    (evdiff's own files are in the folder's fingerprint already)."""
    try:
        return hashlib.sha1(Path(filename).read_bytes()).hexdigest()[:16]
    except OSError:
        return ""


class _ClosureCache(_EvdiffCache):
    """numba's function cache with a closure key that holds across processes."""

    def _index_key(self, sig, codegen):
        f = self._py_func
        cells = repr(tuple(_identity(c.cell_contents) for c in f.__closure__ or ())).encode()
        return (sig, codegen.magic_tuple(),
                (hashlib.sha256(f.__code__.co_code).hexdigest(), hashlib.sha256(cells).hexdigest()))


def njit(func=None, *, allocates: bool = False, **kwargs):
    """Compile ``func`` with evdiff's numba options (usable with or without arguments).

    ``allocates=True`` keeps numba's runtime for a function that creates arrays; every other
    kernel is compiled without it (see the reference-counting note above). A closure is
    cached under the names of the kernels it closes over (see the closures note above).
    """
    options = {**_OPTIONS, **kwargs}
    if _HAS_NRT_OPTION and not allocates:
        options["_nrt"] = False

    def compile_(f):
        dispatcher = numba.njit(**options)(f)
        if isinstance(dispatcher, Dispatcher) and options.get("cache"):
            dispatcher._cache = _ClosureCache(f) if f.__closure__ else _EvdiffCache(f)
        return dispatcher

    return compile_ if func is None else compile_(func)
