"""The compiled-code cache is keyed by the kernel sources, and stale folders are pruned."""

from __future__ import annotations

import os
import time

import numba

from evdiff import _jit


def test_cache_folder_is_named_after_the_kernel_sources():
    """Editing any compiled source must start a fresh cache (stale cross-file machine code)."""
    assert _jit.CACHE_DIR.endswith(_jit._fingerprint())


_IMPORT = r"""
import json, numba, evdiff.simulation
from evdiff import _jit
print(json.dumps([numba.config.CACHE_DIR, _jit.CACHE_DIR]))
"""


def test_importing_evdiff_leaves_numbas_cache_setting_alone(tmp_path):
    """A user's own @njit(cache=True) functions must not land in evdiff's pruned folder:
    evdiff's cache is under the platform's cache directory, numba's setting stays unset."""
    import json
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    out = subprocess.run([sys.executable, "-c", _IMPORT], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    numba_dir, ours = json.loads(out.stdout.strip().splitlines()[-1])
    assert numba_dir == "" and ours.startswith(str(tmp_path / "evdiff" / "numba"))


def test_the_cache_survives_moving_the_sources(tmp_path):
    """Two clones of the same file share a cache entry: the stamp is the file's content and
    evdiff's files are filed by their place in the package, not by their absolute path."""
    import evdiff.tyre.mf61 as mf61

    a, b = tmp_path / "a" / "k.py", tmp_path / "b" / "k.py"
    for p in (a, b):
        p.parent.mkdir()
        p.write_text("def f(x):\n    return x\n")
    os.utime(b, (1.0, 1.0))  # a different time stamp, as after a fresh clone
    la, lb = (_jit._EvdiffLocator(mf61.mf_fx_fy_mz.py_func, str(p)) for p in (a, b))
    assert la.get_source_stamp() == lb.get_source_stamp()
    own = _jit._EvdiffLocator(mf61.mf_fx_fy_mz.py_func, mf61.__file__)
    assert own.get_cache_path() == os.path.join(_jit.CACHE_DIR, "evdiff-tyre")


def test_stale_sibling_folders_are_removed(tmp_path):
    root = tmp_path / "numba"
    old, recent, current = root / "aaaa", root / "bbbb", root / "cccc"
    for d in (old, recent):
        d.mkdir(parents=True)
    past = time.time() - _jit._STALE_S - 10
    os.utime(old, (past, past))
    _jit._prune_stale(current)
    assert current.is_dir() and recent.is_dir() and not old.exists()


def test_a_users_numba_cache_keeps_its_other_folders(tmp_path):
    user = tmp_path / "numba"
    theirs, ours_old = user / "someproject", user / "evdiff-aaaa"
    for d in (theirs, ours_old):
        d.mkdir(parents=True)
        past = time.time() - _jit._STALE_S - 10
        os.utime(d, (past, past))
    _jit._prune_stale(user / "evdiff-bbbb")
    assert theirs.is_dir() and not ours_old.exists()


# -- kernels are compiled without numba's reference counting -------------------------------
import numpy as np  # noqa: E402
import pytest  # noqa: E402

jit_disabled = pytest.mark.skipif(numba.config.DISABLE_JIT, reason="needs the compiler")


@jit_disabled
def test_a_kernel_that_allocates_without_saying_so_fails_to_compile():
    @_jit.njit(cache=False)
    def sums_a_new_array(n):
        a = np.zeros(n)
        a[0] = 1.0
        return a.sum()

    # without the runtime numba cannot type the allocation: a compile error, never a leak
    with pytest.raises(numba.core.errors.TypingError):
        sums_a_new_array(3)


def test_a_kernel_that_says_it_allocates_can():
    @_jit.njit(cache=False, allocates=True)
    def makes_an_array(n):
        a = np.zeros(n)
        a[1] = 2.0
        return a

    assert makes_an_array(3).tolist() == [0.0, 2.0, 0.0]


def test_kernels_without_reference_counting_read_and_write_their_callers_arrays():
    @_jit.njit(cache=False)
    def scale_rows(m, f):
        for i in range(m.shape[0]):
            row = m[i]  # a view: no reference count is taken, the caller owns m
            for j in range(row.shape[0]):
                row[j] *= f[i]

    m = np.ones((3, 2))
    scale_rows(m, np.array([1.0, 2.0, 3.0]))
    assert m.tolist() == [[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]


@jit_disabled
def test_a_first_call_that_compiles_says_so(caplog, monkeypatch):
    """A cold start takes tens of seconds: the user must see one line saying why."""
    import logging

    monkeypatch.setattr(_jit, "NOTICE_AFTER_S", 0.0)

    @_jit.njit(cache=False)
    def twice(x):
        return 2.0 * x

    with caplog.at_level(logging.INFO, logger="evdiff"):
        with _jit.compile_notice(twice, "twice"):
            assert twice(1.5) == 3.0
        with _jit.compile_notice(twice, "twice"):  # compiled now: no second line
            twice(2.0)
    lines = [r.getMessage() for r in caplog.records if "compiling" in r.getMessage()]
    assert len(lines) == 1 and "twice" in lines[0]


# -- the closed loop, a closure over its kernels, is cached across processes ---------------
_LOOP_CACHE = r"""
import json
from evdiff.controllers.side_slip_pid import step as pid
from evdiff.models.vehicle import plant_for
from evdiff.parameters.vehicle import load_vehicle
from evdiff.drivers.open_loop import drive
from evdiff.simulation import loop, simulate
simulate("fsae-ev", "side-slip-pid", "step-0.1")
from evdiff.simulation import Simulation
sim = Simulation("fsae-ev", "side-slip-pid", "step-0.1")
s = loop.closed_loop(sim.plant, drive, pid).stats
print(json.dumps([sum(s.cache_hits.values()), sum(s.cache_misses.values())]))
"""


@jit_disabled
def test_a_new_process_loads_the_compiled_loop_from_the_cache():
    import json
    import subprocess
    import sys

    runs = [subprocess.run([sys.executable, "-c", _LOOP_CACHE], capture_output=True, text=True, timeout=600)
            for _ in range(2)]
    assert all(r.returncode == 0 for r in runs), runs[-1].stderr[-2000:]
    hits, misses = json.loads(runs[-1].stdout.strip().splitlines()[-1])
    assert hits == 1 and misses == 0  # the second process compiled nothing


def test_a_closure_is_keyed_by_what_it_closes_over(tmp_path):
    """Two loops over different kernels get different keys; editing a kernel's file too."""
    from evdiff.controllers.ackermann import step as ack
    from evdiff.controllers.side_slip_pid import step as pid

    assert _jit._identity(ack) != _jit._identity(pid)
    mod = tmp_path / "k.py"
    mod.write_text("def f(x):\n    return x\n")
    before = _jit._file_digest(str(mod))
    mod.write_text("def f(x):\n    return 2 * x\n")
    _jit._file_digest.cache_clear()
    assert _jit._file_digest(str(mod)) != before


def test_closures_over_long_arrays_that_differ_inside_get_different_keys():
    """numpy's repr shows only the ends of a long array: a closure over a table (a steer
    history, a map) must be keyed by all of it, or two tables would share machine code."""
    import numpy as np

    a = np.zeros(5000)
    b = a.copy()
    b[2500] = 1.0
    assert repr(a) == repr(b)
    assert _jit._identity(a) != _jit._identity(b)
    assert _jit._identity((1, a)) != _jit._identity((1, b))
    assert _jit._identity((1, a)) == _jit._identity((1, a.copy()))


def _save_at_once(i, path, rounds, barrier):
    for r in range(rounds):
        cache_file = _jit._KeyedIndexDataCacheFile(path, f"kernel-{r}", "stamp")
        barrier.wait()  # every process saves its own overload of the same function at once
        cache_file.save(("signature", i), ("machine code", i))


def test_processes_compiling_one_function_at_once_never_swap_its_machine_code(tmp_path):
    """A process-pool run on a cold cache compiles several overloads of one function at once
    (every closed loop is an overload of the same closure). numba's own cache file can then
    file one overload's machine code under another's key (measured: 10-74 of 800 loads wrong
    in this race), and every later process runs the wrong car. evdiff's must hand each key its
    own code and keep every entry."""
    import multiprocessing as mp

    n, rounds = 4, 60
    ctx = mp.get_context("fork")
    barrier = ctx.Barrier(n)
    procs = [ctx.Process(target=_save_at_once, args=(i, str(tmp_path), rounds, barrier)) for i in range(n)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(120)
    assert all(p.exitcode == 0 for p in procs)
    loaded = [_jit._KeyedIndexDataCacheFile(str(tmp_path), f"kernel-{r}", "stamp").load(("signature", i))
              for r in range(rounds) for i in range(n)]
    assert loaded == [("machine code", i) for r in range(rounds) for i in range(n)]


def _factory_source() -> str:
    """A factory of closures whose inner kernel is too large for LLVM to inline, so the outer
    one calls it by its symbol name (as the closed loop calls a drive layout's derivatives)."""
    lines = ["import math", "from evdiff._jit import njit", "", "def make(k):", "    @njit", "    def inner(x, y):",
             "        s = x"]
    for i in range(150):
        lines.append(f"        s = s + math.sin(s * {0.1 + i * 0.01:.3f} + k) * math.cos(y + {i}) + math.atan(s * k * 1e-3)")
        lines.append(f"        if s > {1e6 + i}:\n            s = math.sqrt(s)")
    lines += ["        return s", "", "    @njit", "    def outer(x):", "        t = 0.0", "        for j in range(3):",
              "            t += inner(x + j, t)", "        return t", "    return outer", ""]
    return "\n".join(lines)


_CLOSURE_RUN = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
from factory import make
print(json.dumps([make(float(k))(1.0) for k in sys.argv[2:]]))
"""


def test_closures_compiled_in_two_processes_keep_their_own_code_when_loaded_together(tmp_path):
    """Two processes that compile two closures of one factory (two drive layouts' derivatives)
    used to give them the same symbol name; a third that loaded both from the cache ran the
    first one's code for both (the league's open differential ran the spool's physics).
    Each closure loaded from the cache must give what it gave when it was compiled."""
    import json
    import subprocess
    import sys

    (tmp_path / "factory.py").write_text(_factory_source())
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def run(*ks):
        out = subprocess.run([sys.executable, "-c", _CLOSURE_RUN, str(tmp_path), *ks], capture_output=True, text=True,
                             env=env, timeout=600)
        assert out.returncode == 0, out.stderr[-2000:]
        return json.loads(out.stdout.strip().splitlines()[-1])

    compiled = run("1") + run("2")  # each in its own process, both saved to the cache
    assert compiled[0] != compiled[1]
    assert run("1", "2") == compiled
    assert run("2", "1") == compiled[::-1]
