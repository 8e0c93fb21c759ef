"""Compile closed loops ahead of the runs that need them: :func:`precompile`.

The first run of a (car, driver, controller) combination compiles its closed loop
(:func:`evdiff.simulation.loop.closed_loop`), tens of seconds, and numba compiles in the
process that asks, one loop after the other. ``precompile(combos)`` compiles the loops of
several combinations at once, one process per core, into evdiff's disk cache
(:mod:`evdiff._jit`: keyed by content, safe for processes that write it at once), so that
the runs afterwards, in this process or any other on the same sources, load them instead
(a load takes well under a second).

What a combination is. The compiled loop is made for a *plant* (the car's drive layout,
whether its road's grip varies, whether it may brake), a *driver*, a compiled *controller*
and, if the controller sees the car through sensors and an estimator, their *sensing*
kernel. A :class:`Combo` names them the way a run does: a vehicle, a controller name and a
scenario (which gives the driver, the road and the braking), with optional sensors and
estimator. Two combos that build the same loop (two scenarios of one driver, two cars of
one layout) are one compile.

How. Each combination missing from the cache is compiled in a worker process by a run of
:data:`TINY_SAMPLES` controller samples (a few ms of simulated time) through the very path
a real run takes (:meth:`Simulation.solve`), so it compiles exactly the loop the real run
asks for; the worker reports whether numba compiled it or found it cached. Before any
worker starts, the cache's index of each loop is read (no compile, no load, a few ms a
loop): when every combination is there, no pool is started at all.

Workers are new interpreters (``python -c``, not ``multiprocessing``: no state of this
process, and no main module imported again, so a script needs no ``__main__`` guard).
Most of a first compile is the kernels every loop shares (the tyre, the vehicle model),
which numba compiles on their own and caches; so the first worker starts alone, and the
others start once its first loop is done and load those kernels from the cache
(:func:`_run_pool` has the measured times).
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass, field
from typing import Callable, Iterable

from evdiff import _jit
from evdiff.errors import EvdiffInputError

TINY_SAMPLES = 3
"""Controller samples of a precompiling run (chosen: the loop needs two to be a run at all
(``Simulation`` refuses fewer); three also passes through ``finish`` and a logged row
between two ``begin``\\ s; the machine code compiled is the same whatever the length)."""

_log = logging.getLogger("evdiff")


class PrecompileError(RuntimeError):
    """Compiling a combination failed in its worker process: names the combination."""


@dataclass(frozen=True)
class Combo:
    """One closed loop to compile, named as a run names it.

    ``vehicle``: a Vehicle, a preset name or a YAML path; ``controller``: a built-in
    controller with a compiled kernel ('equal-torque', ...); ``scenario``: a Scenario, a
    built-in scenario name or a YAML path, or a driver's name ('open-loop': the 0.1 rad step
    with that driver); ``sensors`` and ``estimator`` as :class:`Simulation` takes them."""

    vehicle: object = "fsae-ev"
    controller: str = "side-slip-pid"
    scenario: object = "step-0.1"
    sensors: object = None
    estimator: str | None = None

    def describe(self) -> str:
        """A short name: ``vehicle / controller / scenario [/ sensors + estimator]``."""
        def name(x):
            return x if isinstance(x, str) else getattr(x, "name", type(x).__name__)

        text = f"{name(self.vehicle)} / {self.controller} / {name(self.scenario)}"
        if self.sensors is not None or self.estimator is not None:
            text += f" / {name(self.sensors) if self.sensors is not None else 'ideal'} sensors"
            text += f" + {self.estimator}" if self.estimator else ""
        return text


@dataclass
class PrecompileResult:
    """What :func:`precompile` did: the combinations it ``compiled`` (a worker compiled
    the loop), those not compiled (found in the cache by this process's check or by a
    worker, or building the same loop as a combination before them), each by :meth:`Combo.describe`; the
    ``seconds`` each worker took per compiled one; the wall time, the workers started (0:
    no pool), the distinct closed loops the combinations build, and the cache folder."""

    compiled: list = field(default_factory=list)
    cached: list = field(default_factory=list)
    seconds: dict = field(default_factory=dict)
    wall_time_s: float = 0.0
    workers: int = 0
    loops: int = 0
    cache_dir: str = _jit.CACHE_DIR

    @property
    def count(self) -> int:
        return len(self.compiled) + len(self.cached)


def _scenario(spec):
    from evdiff.drivers import registry as drivers
    from evdiff.scenarios.scenario import Scenario, load_scenario

    if isinstance(spec, Scenario):
        return spec
    if isinstance(spec, str) and spec in drivers.names():
        base = load_scenario("step-0.1")
        return Scenario(**{**base.model_dump(), "driver": spec})
    return load_scenario(spec)


def simulation(combo: Combo, samples: int | None = None):
    """The :class:`Simulation` of ``combo`` (its whole scenario, or ``samples`` controller
    samples of it); bad input is an :class:`EvdiffInputError` naming the combination."""
    from evdiff.simulation.simulation import Simulation

    try:
        sim = Simulation(combo.vehicle, combo.controller, _scenario(combo.scenario), sensors=combo.sensors,
                         estimator=combo.estimator)
        if not sim.compiled:
            raise EvdiffInputError(f"controller '{combo.controller}' has no compiled kernel (it runs in Python): "
                                   "there is nothing to compile")
        if samples is not None:
            short = sim.scenario.model_copy(update={"duration_s": samples * sim.ts})
            sim = Simulation(sim.vehicle, combo.controller, short, sensors=combo.sensors, estimator=combo.estimator,
                             sample_time_s=sim.ts)
    except (EvdiffInputError, ValueError) as exc:
        kind = type(exc) if isinstance(exc, EvdiffInputError) else EvdiffInputError
        raise kind(f"precompile {combo.describe()}: {exc}") from None
    return sim


def loop_of(sim):
    """The compiled closed loop (a numba dispatcher; a plain function without JIT) that
    ``sim.solve()`` runs, as :func:`~evdiff.simulation.loop.run_batch` picks it."""
    from evdiff.simulation.loop import closed_loop

    sense = sim._sensing().kernel
    c = sim.controller.kernel
    return closed_loop(sim.plant, sim.scenario.drive, c) if sense is None else \
        closed_loop(sim.plant, sim.scenario.drive, c, sense)


def loop_key(sim):
    """What identifies ``sim``'s compiled loop across processes (the kernels it closes
    over, by module, name and source; the cache's own key, :mod:`evdiff._jit`): two
    simulations with equal keys run the same machine code."""
    return _jit._identity(loop_of(sim))


def is_cached(sim) -> bool:
    """Whether ``sim``'s closed loop is in the disk cache for this numba and this machine
    (read from the cache's index: nothing is compiled or loaded). True without JIT."""
    from numba.core.dispatcher import Dispatcher

    run = loop_of(sim)
    if not isinstance(run, Dispatcher):
        return True
    if run.signatures:  # compiled or loaded in this process already
        return True
    cache = run._cache
    # the index key is (argument types, machine, (bytecode, closure)): the loop is only ever
    # called with the one set of float64 arrays a run passes, so the last two decide
    _, machine, code = cache._index_key(None, run.targetctx.codegen())
    cf = cache._cache_file
    with cf._locked(exclusive=False):
        index = cf._load_index()
    return any(k[1] == machine and k[2] == code for k in index)


def _compile_one(combo: Combo) -> tuple[bool, float]:
    """Run ``combo`` for :data:`TINY_SAMPLES` samples; (whether numba compiled its loop
    rather than loading it, seconds)."""
    t0 = time.perf_counter()
    sim = simulation(combo, TINY_SAMPLES)
    run = loop_of(sim)
    sim.solve()
    misses = getattr(run, "_cache_misses", None)
    compiled = bool(misses and sum(misses.values()))
    return compiled, time.perf_counter() - t0


def _worker_main() -> None:
    """A worker process: compile the combinations the parent sends on stdin, one at a time
    (a length-prefixed pickle of ``(index, Combo)``; None ends it), printing one JSON line
    per combination: its index and the outcome, or the error."""
    import json
    import pickle
    import sys

    stdin = sys.stdin.buffer
    while True:
        head = stdin.read(8)
        if len(head) < 8:
            return
        item = pickle.loads(stdin.read(int.from_bytes(head, "little")))
        if item is None:
            return
        i, combo = item
        try:
            compiled, seconds = _compile_one(combo)
            line = {"i": i, "compiled": compiled, "seconds": seconds}
        except Exception as exc:  # noqa: BLE001 - reported to the parent, which names the combination
            line = {"i": i, "error": f"{type(exc).__name__}: {exc}", "input": isinstance(exc, EvdiffInputError)}
        print(json.dumps(line), flush=True)


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def precompile(combos: Iterable[Combo], workers: int | None = None,
               progress: Callable[[str], None] | None = None) -> PrecompileResult:
    """Compile the closed loops of ``combos`` (:class:`Combo`\\ s, or tuples of its fields)
    into the disk cache, in ``workers`` processes at once (default: the cores, at most one
    per loop to compile). Combinations whose loop is cached already, or repeats another's,
    are not compiled again; when all are cached no process is started. ``progress`` is
    called with a short message once per combination done. Bad input (an unknown car or
    controller, a Python-only controller) is an :class:`EvdiffInputError` before any
    worker starts; a worker's failure a :class:`PrecompileError`; both name the combination.
    """
    t0 = time.perf_counter()
    combos = [c if isinstance(c, Combo) else Combo(*c) for c in combos]
    result = PrecompileResult()
    todo: dict = {}  # loop key -> combo, the first of each loop still to compile
    seen: set = set()
    for combo in combos:
        sim = simulation(combo)
        key = loop_key(sim)
        first = key not in seen
        seen.add(key)
        if not first or is_cached(sim):
            result.cached.append(combo.describe())
            if progress is not None:
                progress(f"cached: {combo.describe()}")
        else:
            todo[key] = combo
    result.loops = len(seen)
    if todo:
        n = min(int(workers) if workers else default_workers(), len(todo))
        if n < 1:
            raise EvdiffInputError(f"workers: must be >= 1, got {workers!r}")
        _log.info("compiling %d closed loop%s in %d process%s (first use; cached afterwards in %s)",
                  len(todo), "" if len(todo) == 1 else "s", n, "" if n == 1 else "es", _jit.CACHE_DIR)
        _run_pool(list(todo.values()), n, result, progress)
    result.wall_time_s = time.perf_counter() - t0
    return result


class _Worker:
    """One worker process (``python -c``), fed one combination at a time."""

    def __init__(self, wid: int, env: dict, lines):
        import subprocess
        import sys
        import tempfile
        import threading

        code = "from evdiff.simulation.precompile import _worker_main; _worker_main()"
        self.err = tempfile.TemporaryFile(mode="w+")
        self.proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=self.err, env=env)
        self.busy = None  # the index it is compiling

        def read():
            for raw in self.proc.stdout:
                lines.put((wid, raw))
            lines.put((wid, None))  # it ended

        threading.Thread(target=read, daemon=True).start()

    def send(self, item) -> None:
        import pickle

        data = pickle.dumps(item)
        self.busy = None if item is None else item[0]
        self.proc.stdin.write(len(data).to_bytes(8, "little") + data)
        self.proc.stdin.flush()
        if item is None:
            self.proc.stdin.close()

    def stderr_tail(self) -> str:
        self.err.seek(0)
        return " ".join(self.err.read().strip().splitlines()[-3:])[-400:]

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        self.err.close()


def _run_pool(combos: list, workers: int, result: PrecompileResult, progress) -> None:
    """Compile ``combos`` in up to ``workers`` new interpreters (``python -c``: no main
    module to import again, so a script needs no ``__main__`` guard). The first worker
    starts alone: its first loop compiles (and caches) the kernels every loop shares, the
    tyre and the vehicle model, most of a first compile; the others start when it is done
    and load those from the cache, and each worker is given the next combination as it
    finishes one (measured on the reproduce's four loops, 2 cores: the first 22 s, each
    further one 5-8 s in the same process, ~8-12 s in a new one)."""
    import json
    import queue
    from collections import deque
    from pathlib import Path

    env = dict(os.environ)
    src = str(Path(__file__).resolve().parents[2])  # the folder holding this evdiff
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    lines: queue.Queue = queue.Queue()
    items = deque(enumerate(combos))
    pool = [_Worker(0, env, lines)]
    try:
        pool[0].send(items.popleft())
        while any(w.busy is not None for w in pool):
            wid, raw = lines.get()
            w = pool[wid]
            if raw is None:
                if w.busy is not None:  # it died (a crash, the out-of-memory killer) before reporting
                    w.proc.wait()
                    tail = w.stderr_tail()
                    raise PrecompileError(f"precompile {combos[w.busy].describe()}: its worker process ended with "
                                          f"exit code {w.proc.returncode}{': ' + tail if tail else ''}")
                continue
            line = json.loads(raw)
            combo = combos[line["i"]]
            w.busy = None
            if "error" in line:
                kind = EvdiffInputError if line["input"] else PrecompileError
                raise kind(f"precompile {combo.describe()}: {line['error']}")
            (result.compiled if line["compiled"] else result.cached).append(combo.describe())
            result.seconds[combo.describe()] = line["seconds"]
            if progress is not None:
                progress(f"{'compiled' if line['compiled'] else 'cached'}: {combo.describe()} "
                         f"({line['seconds']:.1f} s)")
            while len(pool) < min(workers, len(items) + 1):  # the shared kernels are cached now
                pool.append(_Worker(len(pool), env, lines))
            for idle in pool:
                if idle.busy is None and items and idle.proc.stdin and not idle.proc.stdin.closed:
                    idle.send(items.popleft())
        for w in pool:
            if not w.proc.stdin.closed:
                w.send(None)
            w.proc.wait()
        result.workers = len(pool)
    finally:
        for w in pool:  # after a failure the others' compiles are not waited for
            w.close()
