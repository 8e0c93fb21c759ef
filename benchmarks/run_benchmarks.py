"""evdiff benchmarks, measured in one run on this machine; prints a table and writes
``benchmarks/RESULTS.md``. Nothing here asserts: targets are reported as PASS/FAIL.

    python benchmarks/run_benchmarks.py            # the full set (~1-2 min on 2 cores)
    python benchmarks/run_benchmarks.py --quick    # fewer repeats, a smaller sweep
    python benchmarks/run_benchmarks.py --no-dask  # skip the Dask LocalCluster

What is measured:

1. evdiff, one run: the 15 s sine steer 0.1 sin(pi t/3) rad at 15 m/s, controller at 1 kHz,
   the paper's nonlinear model (Heun at 1 ms, logging every sample), compiled and warm:
   best and median wall time of ``Simulation(...).solve()`` over N runs (and of the whole
   ``simulate()`` call, with building the simulation), and the real-time factor, for each
   built-in controller. Target: <= 30 ms (500x real time).
1b. The same run on every shipped drive layout (two rear motors, one rear motor through a
   limited-slip differential, two front motors, four motors), with equal torque and the
   side-slip PID, and with one motor through an open or a locked differential. Issue 14's
   target: the paper's run <= 7 ms (>= 90x CommonRoad).
2. CommonRoad's multi-body model (``vehiclemodels.vehicle_dynamics_mb``, parameters
   ``parameters_vehicle2()``, initial state ``init_mb`` at 15 m/s) integrated by
   ``scipy.integrate.odeint`` (LSODA, default tolerances) over the same 15 s: its inputs
   are the steering *velocity*, d/dt 0.1 sin(pi t/3) = 0.1 (pi/3) cos(pi t/3), and the
   longitudinal acceleration, here a proportional speed hold 1.0 (15 - vx) m/s^2; output
   every 1 ms (as evdiff's log). Ratio CommonRoad / evdiff. Target >= 40x. To explain the
   ratio, the cost of one right-hand-side evaluation of each (evdiff's over its logged
   states, CommonRoad's called over odeint's states) and how many each run needs.
3. A user's controller in plain Python (an equal-torque PI speed loop class with the
   controller interface) through the Python path: real-time factor. Target >= 50x.
3b. The Gymnasium environment's step rate (steps/s, a constant action, whole episodes):
   no target; it must not fall between releases.
4. Disk cache: from starting a new Python process to the end of its first 15 s run
   (``subprocess``, interpreter start included). Target <= 3 s.
5. Sweep throughput (runs/s) on one set of runs (grid of sine steers of 15 s, 3
   controllers), executors started and warmed before timing (the steady state a long sweep
   sees; the cold figures, with starting the workers, are printed too): 1 worker process,
   2 worker processes, a Dask LocalCluster of 2 workers on 127.0.0.1. Targets:
   2 proc / 1 proc >= 1.6, Dask / 2 proc >= 0.75.
5b. Sweep runs/s of one worker (one core) for batch sizes 1/8/32/64 (``sweep_batch.py``'s
   64-run sweep, each size in its own fresh process). Issue 14's target: >= 3x batch 1.
6. Cold start: a new process with an empty cache (fresh XDG_CACHE_HOME, no NUMBA_CACHE_DIR),
   to the end of its first 15 s run: everything compiles; and the install route, ``evdiff
   compile`` in a fresh cache (timed), then the same process (timed). Target <= 5 s (the
   first run after the install step). ``--only cold`` runs just this part.
7. Peak memory (the process's own high-water mark, VmHWM) of a process running one 1 h run at 1 kHz, for log_every 1, 10,
   100. Target well under 1 GiB.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DURATION_S = 15.0
SPEED_MPS = 15.0


# -- helpers ---------------------------------------------------------------------------
def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def n_cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def timed(fn, n: int):
    times = []
    out = None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times), out


def verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def paper_sine():
    from evdiff.scenarios import sine

    return sine(0.1, frequency_Hz=1.0 / 6.0, speed_mps=SPEED_MPS, onset_s=0.0, duration_s=DURATION_S,
                name="0.1 sin(pi t/3), 15 s")


# -- 1. evdiff single run -----------------------------------------------------------------
def bench_single(repeats: int) -> dict:
    from evdiff.controllers import make_controller, names
    from evdiff.parameters.vehicle import load_vehicle
    from evdiff.simulation import Simulation

    vehicle = load_vehicle("fsae-ev")
    scen = paper_sine()
    BUILTIN = names()
    for name in BUILTIN:
        Simulation(vehicle, name, scen).solve()  # load/compile
    # round robin over the controllers, so a burst of load on this shared machine hits all alike
    solve = {n: [] for n in BUILTIN}
    full = {n: [] for n in BUILTIN}
    sols = {}
    for _ in range(repeats):
        for name in BUILTIN:
            sim = Simulation(vehicle, make_controller(name), scen)
            t0 = time.perf_counter()
            sols[name] = sim.solve()
            solve[name].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            Simulation(vehicle, make_controller(name), scen).solve()
            full[name].append(time.perf_counter() - t0)
    out = {"_rhs": bench_rhs(vehicle, sols["side-slip-pid"])}
    for name in BUILTIN:
        best, med = min(solve[name]), statistics.median(solve[name])
        out[name] = {"best_s": best, "median_s": med, "full_best_s": min(full[name]),
                     "full_median_s": statistics.median(full[name]), "rtf_best": DURATION_S / best,
                     "rtf_median": DURATION_S / med, "stable": sols[name].stable,
                     "rk_steps": sols[name].rk_steps, "rows": len(sols[name])}
    return out


def bench_rhs(vehicle, sol, repeats: int = 7) -> dict:
    """Cost of one evaluation of evdiff's right-hand side (E2-E10, E19, four MF 6.1 tyres),
    over the states and inputs the run logged, compiled and warm."""
    import numpy as np

    from evdiff._jit import njit
    from evdiff.models import layout as L
    from evdiff.models import vehicle as V

    rhs = V.rhs_for(vehicle, braking=False)  # the model the run itself ran: no braking in it

    @njit(cache=False)
    def evaluate_all(xs, us, vp, tp, rp, dx, aux):
        acc = 0.0
        for k in range(xs.shape[0]):
            rhs(xs[k], us[k], vp, tp, rp, dx, aux)
            acc += dx[L.S_R]
        return acc

    tyre = vehicle.magic_formula()
    vp, tp = V.pack_vehicle(vehicle, tyre), tyre.params
    xs = np.ascontiguousarray(sol.vectors(L.STATE))
    us = np.ascontiguousarray(sol.vectors(L.INPUT))
    drv = np.zeros(L.DRIVER.size)
    for k in range(len(us)):  # the held steer's cosines, which the log leaves out
        drv[L.D_STEER] = us[k, L.U_DELTA]
        V.apply_driver(us[k], vp, drv)
    dx, aux = np.zeros(L.N_STATE), np.zeros(L.N_AUX)
    rp = V.UNIFORM_ROAD
    evaluate_all(xs, us, vp, tp, rp, dx, aux)
    best, _, _ = timed(lambda: evaluate_all(xs, us, vp, tp, rp, dx, aux), repeats)
    return {"per_eval_s": best / len(xs), "evals": len(xs)}


# -- 1b. one run per drive layout ---------------------------------------------------------
LAYOUT_CARS = ("fsae-ev", "fsae-ev-lsd", "fsae-ev-fwd", "fsae-ev-awd")
"""The shipped drive layouts: two rear motors (the paper's), one rear motor through a
limited-slip differential, two front motors, four motors."""
LAYOUT_CONTROLLERS = ("equal-torque", "side-slip-pid", "open-differential", "locked-differential")


def bench_layouts(repeats: int) -> dict:
    """The same 15 s run on every shipped drive layout, with equal torque and the side-slip
    PID, and on the paper's car with the mechanical differentials (one motor through an open
    or a locked differential): best / median of ``repeats``, round robin. A combination
    that cannot be built is reported, not timed."""
    from evdiff.errors import EvdiffInputError
    from evdiff.parameters.baselines import resolve
    from evdiff.parameters.vehicle import load_vehicle
    from evdiff.simulation import Simulation

    scen = paper_sine()
    cases = [(car, c) for car in LAYOUT_CARS for c in LAYOUT_CONTROLLERS[:2]]
    cases += [("fsae-ev", c) for c in LAYOUT_CONTROLLERS[2:]]
    out, ok = {}, {}
    for car, c in cases:
        try:
            built = resolve(load_vehicle(car), c)  # a mechanical baseline: its one-motor car, equal torque
            Simulation(*built, scen).solve()  # load/compile
            ok[(car, c)] = built
        except EvdiffInputError as exc:
            out[f"{car} / {c}"] = {"error": str(exc).splitlines()[0][:160]}
    times = {case: [] for case in ok}
    for _ in range(repeats):
        for (car, c), built in ok.items():
            sim = Simulation(*built, scen)
            t0 = time.perf_counter()
            sim.solve()
            times[(car, c)].append(time.perf_counter() - t0)
    for (car, c), ts in times.items():
        out[f"{car} / {c}"] = {"best_s": min(ts), "median_s": statistics.median(ts)}
    return out


# -- 2. CommonRoad multi-body reference -----------------------------------------------------
def bench_commonroad(repeats: int, dt_out: float = 1e-3) -> dict:
    import numpy as np
    from scipy.integrate import odeint
    from vehiclemodels.init_mb import init_mb
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
    from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb

    p = parameters_vehicle2()
    x0 = init_mb([0.0, 0.0, 0.0, SPEED_MPS, 0.0, 0.0, 0.0], p)
    t = np.linspace(0.0, DURATION_S, int(round(DURATION_S / dt_out)) + 1)
    w = math.pi / 3.0
    calls = [0]

    def rhs(x, ti):
        calls[0] += 1
        steer_rate = 0.1 * w * math.cos(w * ti)  # d/dt of 0.1 sin(pi t / 3)
        accel = 1.0 * (SPEED_MPS - x[3])          # hold 15 m/s
        return vehicle_dynamics_mb(x, [steer_rate, accel], p)

    def run():
        calls[0] = 0
        return odeint(rhs, x0, t)

    best, med, X = timed(run, repeats)
    run_calls = calls[0]
    # one call of vehicle_dynamics_mb alone, over the states odeint returned
    sample = X[:: max(1, len(X) // 2000)]
    ts_ = t[:: max(1, len(X) // 2000)]
    rhs_best, _, _ = timed(lambda: [rhs(xi, ti) for xi, ti in zip(sample, ts_)], 3)
    return {"best_s": best, "median_s": med, "rtf_best": DURATION_S / best, "rhs_calls": run_calls,
            "per_eval_s": rhs_best / len(sample),
            "outputs": len(t), "dt_out_s": dt_out, "final_vx": float(X[-1, 3]),
            "peak_yaw_rate": float(np.max(np.abs(X[:, 5]))), "peak_steer": float(np.max(X[:, 2]))}


# -- 3. a user's Python controller ------------------------------------------------------------
class PythonEqualTorquePI:
    """What a user writes: both rear motors get one torque from a PI loop on the speed."""

    name = "python-equal-torque-pi"

    def __init__(self, kp_Nm_per_mps: float = 200.0, ki_Nm_per_m: float = 400.0):
        self.kp, self.ki = kp_Nm_per_mps, ki_Nm_per_m

    def reset(self, *, vehicle, sample_time_s, trim_torque_Nm):
        self.ts, self.integral, self.trim = sample_time_s, 0.0, trim_torque_Nm

    def step(self, m):
        err = m.vx_target_mps - m.vx_mps
        self.integral += err * self.ts
        torque = self.trim + self.kp * err + self.ki * self.integral
        return {"torque_rr_Nm": torque, "torque_rl_Nm": torque}


def bench_python_controller(repeats: int) -> dict:
    from evdiff.parameters.vehicle import load_vehicle
    from evdiff.simulation import Simulation

    vehicle = load_vehicle("fsae-ev")
    scen = paper_sine()
    Simulation(vehicle, PythonEqualTorquePI(), scen).solve()
    best, med, sol = timed(lambda: Simulation(vehicle, PythonEqualTorquePI(), scen).solve(), repeats)
    # the built-in equal-torque controller through the same Python loop, for comparison
    from evdiff.controllers import make_controller

    bbest, _, _ = timed(lambda: Simulation(vehicle, make_controller("equal-torque"), scen, compiled=False).solve(),
                        max(1, repeats // 2))
    return {"best_s": best, "median_s": med, "rtf_best": DURATION_S / best, "rtf_median": DURATION_S / med,
            "stable": sol.stable, "builtin_python_path_best_s": bbest}


# -- 3b. the Gymnasium environment's step rate ------------------------------------------------
def bench_env(repeats: int) -> dict:
    """Steps/s of ``TorqueVectoringEnv("fsae-ev", "step-0.1")`` (an agent at 100 Hz on the 1 kHz
    plant: 10 plant samples a step) with a constant action, over whole episodes; thread CPU
    time, best of ``repeats`` episodes. None if gymnasium is not installed."""
    import numpy as np

    try:
        from evdiff.env import TorqueVectoringEnv
    except ImportError:
        return None
    env = TorqueVectoringEnv("fsae-ev", "step-0.1")
    action = np.full(env.action_space.shape, 0.1, dtype=np.float32)
    per_step = []
    for _ in range(repeats + 1):  # the first episode loads the compiled code
        env.reset(seed=0)
        n, done, t0 = 0, False, time.thread_time()
        while not done:
            _, _, terminated, truncated, _ = env.step(action)
            n, done = n + 1, terminated or truncated
        per_step.append((time.thread_time() - t0) / n)
    best = min(per_step[1:])
    return {"steps": n, "best_step_s": best, "steps_per_s": 1.0 / best}


# -- 4. cold start of a new process ---------------------------------------------------------------
CHILD = r"""
import time
t0 = time.perf_counter()
from evdiff.scenarios import sine
from evdiff.simulation import simulate
sol = simulate("fsae-ev", "side-slip-pid", sine(0.1, frequency_Hz=1/6, speed_mps=15.0, onset_s=0.0, duration_s=15.0))
print(f"{time.perf_counter() - t0:.4f} {sol.stable}")
"""


def bench_cold_start(repeats: int) -> dict:
    walls, inner = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, check=True)
        walls.append(time.perf_counter() - t0)
        inner.append(float(res.stdout.split()[0]))
    return {"best_s": min(walls), "median_s": statistics.median(walls), "worst_s": max(walls),
            "in_process_median_s": statistics.median(inner)}


def bench_cold_compile() -> dict:
    """A fresh clone's first run, two ways, each in a fresh XDG_CACHE_HOME without
    NUMBA_CACHE_DIR, as a new user's is: the CHILD on an empty cache (everything compiles),
    and the install route: ``evdiff compile`` (the README's install step, timed), then the
    CHILD (timed: the first run on a fresh clone after installing)."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    out = {}
    with tempfile.TemporaryDirectory(prefix="evdiff-cold-") as tmp:
        env["XDG_CACHE_HOME"] = tmp
        t0 = time.perf_counter()
        res = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, check=True, env=env)
        out.update(wall_s=time.perf_counter() - t0, in_process_s=float(res.stdout.split()[0]))
    with tempfile.TemporaryDirectory(prefix="evdiff-install-") as tmp:
        env["XDG_CACHE_HOME"] = tmp
        t0 = time.perf_counter()
        res = subprocess.run([sys.executable, "-m", "evdiff", "compile"], capture_output=True, text=True, check=True,
                             env=env)
        out.update(compile_s=time.perf_counter() - t0, compile_line=res.stdout.strip().splitlines()[-1])
        t0 = time.perf_counter()
        res = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, check=True, env=env)
        out.update(installed_wall_s=time.perf_counter() - t0, installed_in_process_s=float(res.stdout.split()[0]))
    return out


def cold_compile_section(cc: dict) -> list[str]:
    """Section 6 of RESULTS.md from :func:`bench_cold_compile`'s figures."""
    return [
        "## 6. Cold start: a fresh clone's first run, with and without the install step",
        "",
        "The same child as in 4, each in a fresh `XDG_CACHE_HOME` with no `NUMBA_CACHE_DIR`. Empty cache: every "
        "kernel and the closed loop compile in the child. Install route: `evdiff compile` first (the README's "
        "install step: the closed loops of `evdiff reproduce` and the README's first commands, in parallel over "
        "the cores), then the child, which loads them. One sample each (they are long, and the machine is shared: "
        "read them with the load above).",
        "",
        "| route | wall (s) | in-process part (s) | target <= 5 s |",
        "|---|---|---|---|",
        f"| empty cache, first run | {cc['wall_s']:.1f} | {cc['in_process_s']:.1f} | {verdict(cc['wall_s'] <= 5.0)} |",
        f"| `evdiff compile` (install step) | {cc['compile_s']:.1f} | | |",
        f"| first run after `evdiff compile` | {cc['installed_wall_s']:.2f} | {cc['installed_in_process_s']:.2f} | "
        f"{verdict(cc['installed_wall_s'] <= 5.0)} |",
        "",
        f"`evdiff compile` said: {cc['compile_line']}",
        "",
    ]


# -- 7. peak memory of a 1 h run ---------------------------------------------------------------
MEMORY_CHILD = r"""
import resource, sys
from evdiff.scenarios import sine
from evdiff.simulation import Simulation
def peak_bytes():
    # VmHWM: this process's own high-water mark. ru_maxrss is not: Linux carries the parent's
    # resident set at fork over exec, so a child of a large benchmark process reads as large
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
def sim(duration_s, log_every):
    return Simulation("fsae-ev", "side-slip-pid", sine(0.1, frequency_Hz=1/6, speed_mps=15.0, onset_s=0.0,
                      duration_s=duration_s), log_every=log_every)
sim(15.0, 1).solve()
base = peak_bytes()
sol = sim(float(sys.argv[1]), int(sys.argv[2])).solve()
peak = peak_bytes()
print(base, peak, len(sol), sol.stable)
"""


def bench_memory(duration_s: float = 3600.0, log_every=(1, 10, 100)) -> dict:
    """Peak resident memory (VmHWM) of a process running one 1 h run at 1 kHz, after a
    15 s warm-up run (import, compiled code), for each ``log_every``; a 1 h log of every
    sample exceeds the default log limit (MAX_LOG_BYTES) and is refused before it allocates."""
    out = {}
    # one child first, so that the compiled code is in the disk cache (a child that compiles
    # would show LLVM's peak as the run's memory)
    subprocess.run([sys.executable, "-c", MEMORY_CHILD, "15.0", "1"], capture_output=True, text=True)
    for every in log_every:
        res = subprocess.run([sys.executable, "-c", MEMORY_CHILD, str(duration_s), str(every)],
                             capture_output=True, text=True)
        if res.returncode != 0:
            out[every] = {"refused": res.stderr.strip().splitlines()[-1][:160]}
            continue
        base, peak, rows, stable = res.stdout.split()
        out[every] = {"base_MiB": int(base) / 2**20, "peak_MiB": int(peak) / 2**20, "rows": int(rows),
                      "stable": stable == "True"}
    return out


# -- 5. sweep throughput ---------------------------------------------------------------------
def sweep_spec(quick: bool) -> dict:
    amps = [0.03, 0.05, 0.07, 0.09] if quick else [0.03, 0.05, 0.07, 0.09, 0.11]
    # 480 runs in the full set (~12 s on 2 workers): since batched runs and cheaper metrics,
    # the 120 of the last version took ~2.7 s on any pool, short enough for its fixed costs
    # and the shared machine's noise to decide the ratios (2 processes / 1 read 1.00-1.32)
    speeds = [12.0, 15.0, 18.0] if quick else [11.0 + 0.25 * i for i in range(32)]
    return {"name": "benchmark", "vehicle": "fsae-ev", "controllers": ["equal-torque", "ackermann", "side-slip-pid"],
            "scenario": {"kind": "sine", "amplitude_rad": 0.1, "frequency_Hz": 1.0 / 6.0, "onset_s": 0.0,
                         "speed_mps": SPEED_MPS, "duration_s": DURATION_S},
            "grid": {"scenario.amplitude_rad": amps, "scenario.speed_mps": speeds}}


def bench_sweeps(quick: bool, repeats: int, dask: bool) -> dict:
    from evdiff.sweeps import DaskExecutor, ProcessExecutor, SerialExecutor, Sweep

    sw = Sweep(sweep_spec(quick))
    n = len(sw.runs)
    tmp = Path(tempfile.mkdtemp(prefix="evdiff-bench-"))
    results = {"runs": n}
    counter = [0]

    def one(ex) -> float:
        counter[0] += 1
        d = tmp / f"run{counter[0]}"
        t0 = time.perf_counter()
        df = sw.run(d, executor=ex, progress=False)
        dt = time.perf_counter() - t0
        assert len(df) == n and sw.summary.computed == n
        results.setdefault("stable_runs", int(df["stable"].sum()))
        results.setdefault("sim_seconds", float(df["wall_time_s"].sum()))
        shutil.rmtree(d, ignore_errors=True)
        return dt

    def measure(label, make, warm):
        t0 = time.perf_counter()
        ex = make()
        ex.start()
        warm(ex)
        startup = time.perf_counter() - t0
        try:
            times = [one(ex) for _ in range(repeats)]
            described = ex.describe()
        finally:
            ex.close()
        best = min(times)
        results[label] = {"best_s": best, "median_s": statistics.median(times), "runs_per_s": n / best,
                          "startup_s": startup, "cold_runs_per_s": n / (startup + times[0]),
                          "executor": described}

    def warm_serial(ex):
        from evdiff.sweeps.runner import warm_up

        warm_up()

    try:
        measure("serial", SerialExecutor, warm_serial)
        measure("proc1", lambda: ProcessExecutor(1), lambda ex: ex.warm())
        measure("proc2", lambda: ProcessExecutor(2), lambda ex: ex.warm())
        if dask:
            measure("dask2", lambda: DaskExecutor(workers=2), lambda ex: None)  # warms on start
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return results


# -- 5b. sweep runs/s per core against the batch size ---------------------------------------
BATCH_SIZES = (1, 8, 32, 64)


def bench_batch_sizes(rounds: int, repeats: int = 2) -> dict:
    """One worker's runs/s (one core) for each batch size, with ``sweep_batch.py``'s 64-run
    sweep (the paper's step, side-slip PID, 8 speeds x 8 gains): each size in a fresh process
    of its own per round (warmed, compilation excluded), the order turned each round, best
    of the rounds. Batch size 1 is the unbatched loop, one run after the other."""
    import sweep_batch

    got = {s: [] for s in BATCH_SIZES}
    for r in range(rounds):
        for size in (BATCH_SIZES if r % 2 == 0 else BATCH_SIZES[::-1]):
            got[size].append(sweep_batch.run_side(HERE.parent / "src", str(size), repeats))
    n = got[BATCH_SIZES[0]][0]["runs"]
    return {"runs": n, "unstable": got[BATCH_SIZES[0]][0]["unstable"], "rounds": rounds,
            "chunk_runs_per_s": {s: n / min(min(g["chunk"]) for g in got[s]) for s in BATCH_SIZES},
            "sweep_runs_per_s": {s: n / min(min(g["sweep"]) for g in got[s]) for s in BATCH_SIZES}}


# -- report ---------------------------------------------------------------------------------
def report(res: dict, args) -> str:
    import numba
    import numpy
    import scipy

    import evdiff

    single, cr, py, cold, sw = res["single"], res["commonroad"], res["python"], res["cold"], res["sweeps"]
    paper = single["side-slip-pid"]
    runs = {name: r for name, r in single.items() if not name.startswith("_")}
    lines = []
    add = lines.append
    add("# evdiff benchmarks")
    add("")
    add(f"- date: {res['date']}")
    add(f"- machine: {n_cpus()} CPUs ({os.cpu_count()} online), {cpu_model()}, {platform.system()} {platform.release()}")
    add(f"- load average at start: {res['load']}")
    add(f"- Python {platform.python_version()}, evdiff {evdiff.__version__}, numpy {numpy.__version__}, "
        f"numba {numba.__version__}, scipy {scipy.__version__}")
    add(f"- command: `python benchmarks/run_benchmarks.py{' ' + ' '.join(args) if args else ''}` "
        f"(total {res['total_s']:.0f} s)")
    add("")
    add("## 1. One run: 15 s sine steer 0.1 sin(pi t/3) rad at 15 m/s, controller at 1 kHz")
    add("")
    add(f"Compiled closed loop, Heun at 1 ms, every sample logged; best / median of {res['repeats']} runs.")
    add("`solve` times `Simulation.solve()` alone, `simulate` also builds the simulation "
        "(tyre file, gain schedule).")
    add("")
    add("| controller | solve best (ms) | solve median (ms) | simulate median (ms) | real time x (best) | target <= 30 ms |")
    add("|---|---|---|---|---|---|")
    for name, r in runs.items():
        add(f"| {name} | {1e3 * r['best_s']:.1f} | {1e3 * r['median_s']:.1f} | {1e3 * r['full_median_s']:.1f} | "
            f"{r['rtf_best']:.0f} | {verdict(r['best_s'] <= 0.030)} |")
    add("")
    if "layouts" in res:
        add("## 1b. One run per drive layout")
        add("")
        add(f"The same 15 s run on each shipped drive layout and with the mechanical differentials; best / median "
            f"of {res['layout_repeats']} runs, compiled and warm.")
        add("")
        add("| car / controller | solve best (ms) | solve median (ms) |")
        add("|---|---|---|")
        for case, r in res["layouts"].items():
            if "error" in r:
                add(f"| {case} | not built: {r['error']} | |")
            else:
                add(f"| {case} | {1e3 * r['best_s']:.1f} | {1e3 * r['median_s']:.1f} |")
        add("")
    add("## 2. CommonRoad multi-body model with scipy odeint, same manoeuvre")
    add("")
    add(f"`vehicle_dynamics_mb`, `parameters_vehicle2()`, `init_mb` at 15 m/s; inputs: steering velocity "
        f"0.1 (pi/3) cos(pi t/3) rad/s and a speed hold 1.0 (15 - vx) m/s^2; odeint (LSODA, default tolerances), "
        f"outputs every {1e3 * cr['dt_out_s']:g} ms ({cr['outputs']} points), {cr['rhs_calls']} right-hand-side calls; "
        f"peak yaw rate {cr['peak_yaw_rate']:.3f} rad/s, final speed {cr['final_vx']:.2f} m/s.")
    add("")
    add("| | best (s) | median (s) | real time x |")
    add("|---|---|---|---|")
    add(f"| CommonRoad MB + odeint | {cr['best_s']:.3f} | {cr['median_s']:.3f} | {cr['rtf_best']:.1f} |")
    add("")
    ev = single["_rhs"]
    add("Where the ratio comes from: evaluations of the right-hand side per 15 s run, and the cost of one "
        "(evdiff: `rhs_for(vehicle)` over the side-slip-pid run's logged states, compiled; CommonRoad: "
        "`vehicle_dynamics_mb` called from Python over odeint's states).")
    add("")
    add("| | evaluations per run | one evaluation (us) |")
    add("|---|---|---|")
    add(f"| evdiff (Heun, 2 per 1 ms step) | {2 * paper['rk_steps']} | {1e6 * ev['per_eval_s']:.2f} |")
    add(f"| CommonRoad MB + odeint | {cr['rhs_calls']} | {1e6 * cr['per_eval_s']:.1f} |")
    add("")
    add("| evdiff controller | CommonRoad / evdiff (best / best) | target >= 40x |")
    add("|---|---|---|")
    for name, r in runs.items():
        ratio = cr["best_s"] / r["best_s"]
        add(f"| {name} | {ratio:.1f}x | {verdict(ratio >= 40)} |")
    add("")
    add("## 3. A user's controller in plain Python (Python path)")
    add("")
    add("An equal-torque PI speed loop class (`reset`/`step`), same 15 s run; the plant stays compiled, "
        "the controller is called from Python once per 1 ms sample.")
    add("")
    add("| | best (ms) | median (ms) | real time x (median) | target >= 50x |")
    add("|---|---|---|---|---|")
    add(f"| user Python controller | {1e3 * py['best_s']:.0f} | {1e3 * py['median_s']:.0f} | {py['rtf_median']:.0f} | "
        f"{verdict(py['rtf_median'] >= 50)} |")
    add(f"| built-in equal-torque through the Python path | {1e3 * py['builtin_python_path_best_s']:.0f} | | | |")
    add("")
    if res.get("env"):
        e = res["env"]
        add("## 3b. The Gymnasium environment's step rate")
        add("")
        add(f"`TorqueVectoringEnv(\"fsae-ev\", \"step-0.1\")`, a constant action, whole episodes of {e['steps']} "
            "steps (100 Hz agent, 10 plant samples a step); thread CPU time, best episode.")
        add("")
        add("| us per step | steps/s |")
        add("|---|---|")
        add(f"| {1e6 * e['best_step_s']:.1f} | {e['steps_per_s']:.0f} |")
        add("")
    add("## 4. Disk cache: a new process to the end of its first run")
    add("")
    add(f"`python -c 'simulate(...)'` of the 15 s run in a subprocess, interpreter start included, "
        f"{res['cold_repeats']} times.")
    add("")
    add("| best (s) | median (s) | worst (s) | in-process part, median (s) | target <= 3 s |")
    add("|---|---|---|---|---|")
    add(f"| {cold['best_s']:.2f} | {cold['median_s']:.2f} | {cold['worst_s']:.2f} | {cold['in_process_median_s']:.2f} | "
        f"{verdict(cold['median_s'] <= 3.0)} |")
    add("")
    add("## 5. Sweep throughput")
    add("")
    add(f"{sw['runs']} runs: 15 s sine steers (grid of amplitude x speed) x 3 controllers, "
        f"{sw['stable_runs']} stable; {sw['sim_seconds']:.1f} s of run time in all. Each executor started and "
        f"warmed first, then the sweep timed into a fresh directory (best of {res['sweep_repeats']}); "
        f"'cold' adds the start-up. Results written to Parquet as chunks finish, in every case.")
    add("")
    add("| executor | best (s) | runs/s | start-up (s) | cold runs/s |")
    add("|---|---|---|---|---|")
    for key in ("serial", "proc1", "proc2", "dask2"):
        if key in sw:
            r = sw[key]
            add(f"| {r['executor']} | {r['best_s']:.2f} | {r['runs_per_s']:.1f} | {r['startup_s']:.2f} | "
                f"{r['cold_runs_per_s']:.1f} |")
    add("")
    r21 = sw["proc2"]["runs_per_s"] / sw["proc1"]["runs_per_s"]
    add("| ratio | value | target | |")
    add("|---|---|---|---|")
    add(f"| 2 processes / 1 process | {r21:.2f} | >= 1.6 | {verdict(r21 >= 1.6)} |")
    if "dask2" in sw:
        rd = sw["dask2"]["runs_per_s"] / sw["proc2"]["runs_per_s"]
        add(f"| Dask LocalCluster (2) / 2 processes | {rd:.2f} | >= 0.75 | {verdict(rd >= 0.75)} |")
    add("")
    if "batch" in res:
        b = res["batch"]
        c1, s1 = b["chunk_runs_per_s"][1], b["sweep_runs_per_s"][1]
        add("## 5b. Sweep runs/s per core against the batch size")
        add("")
        add(f"One worker process (one core): {b['runs']} runs of the paper's 0.1 rad step (6 s), side-slip PID, "
            f"8 speeds x 8 gains ({b['unstable']} lose stability and leave their batch); each batch size in a fresh "
            f"process per round, warmed, best of {b['rounds']} rounds (`benchmarks/sweep_batch.py`'s sweep). "
            "`run_chunk` is what a worker does per chunk (build, loop, metrics); the serial sweep adds the "
            "Parquet store. Batch size 1 runs the runs one after the other.")
        add("")
        add("| batch size | run_chunk runs/s | x batch 1 | serial Sweep.run runs/s | x batch 1 |")
        add("|---|---|---|---|---|")
        for size, c in b["chunk_runs_per_s"].items():
            w = b["sweep_runs_per_s"][size]
            add(f"| {size} | {c:.1f} | {c / c1:.2f} | {w:.1f} | {w / s1:.2f} |")
        add("")
    if "cold_compile" in res:
        lines += cold_compile_section(res["cold_compile"])
    if "memory" in res:
        add("## 7. Peak memory of a 1 h run (3.6 million samples at 1 kHz)")
        add("")
        add("A process that runs the 15 s run once (import and compiled code), then one 3600 s run of the same "
            "sine; peak resident set (VmHWM, the process's own: ru_maxrss would carry the benchmark parent's over fork and exec). The log is the only thing that grows with the run: "
            "(samples / log_every + 2) rows of the plant's logged columns.")
        add("")
        add("| log_every | log rows | RSS after warm-up (MiB) | peak RSS (MiB) | |")
        add("|---|---|---|---|---|")
        for every, m in res["memory"].items():
            if "refused" in m:
                add(f"| {every} | | | | refused before allocating: {m['refused']} |")
            else:
                add(f"| {every} | {m['rows']} | {m['base_MiB']:.0f} | {m['peak_MiB']:.0f} | "
                    f"{verdict(m['peak_MiB'] < 1024)} < 1 GiB |")
        add("")
    add("## Summary")
    add("")
    add("| target | measured | |")
    add("|---|---|---|")
    add(f"| one run <= 30 ms (side-slip-pid, best) | {1e3 * paper['best_s']:.1f} ms | {verdict(paper['best_s'] <= 0.03)} |")
    ratio = cr["best_s"] / paper["best_s"]
    add(f"| >= 40x CommonRoad MB + odeint (side-slip-pid) | {ratio:.1f}x | {verdict(ratio >= 40)} |")
    add(f"| one run <= 7 ms (issue 14; side-slip-pid, best) | {1e3 * paper['best_s']:.1f} ms | "
        f"{verdict(paper['best_s'] <= 0.007)} |")
    add(f"| >= 90x CommonRoad MB + odeint (issue 14) | {ratio:.1f}x | {verdict(ratio >= 90)} |")
    if "batch" in res:
        best = max(res["batch"]["chunk_runs_per_s"].values()) / res["batch"]["chunk_runs_per_s"][1]
        add(f"| batched sweep >= 3x runs/s per core over one by one (best batch size, run_chunk) | {best:.2f}x | "
            f"{verdict(best >= 3)} |")
    add(f"| Python controller >= 50x real time | {py['rtf_median']:.0f}x | {verdict(py['rtf_median'] >= 50)} |")
    add(f"| new process to first run <= 3 s | {cold['median_s']:.2f} s | {verdict(cold['median_s'] <= 3)} |")
    add(f"| 2 proc / 1 proc >= 1.6 | {r21:.2f} | {verdict(r21 >= 1.6)} |")
    if "dask2" in sw:
        add(f"| Dask / 2 proc >= 0.75 | {rd:.2f} | {verdict(rd >= 0.75)} |")
    if "cold_compile" in res:
        cc = res["cold_compile"]
        add(f"| fresh clone's first run after `evdiff compile` <= 5 s | {cc['installed_wall_s']:.2f} s "
            f"(compile step {cc['compile_s']:.0f} s; empty cache {cc['wall_s']:.0f} s) | "
            f"{verdict(cc['installed_wall_s'] <= 5)} |")
    add("")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and a smaller sweep")
    ap.add_argument("--no-dask", action="store_true", help="skip the Dask LocalCluster")
    ap.add_argument("--no-cold-compile", action="store_true",
                    help="skip 6, the first run with an empty cache (20-60 s of compiling)")
    ap.add_argument("--out", type=Path, default=None, help="where to write the markdown report (default "
                    "benchmarks/RESULTS.md; with --only, nothing is written unless given)")
    ap.add_argument("--only", choices=["cold"], help="run one part and print its section: 'cold', 6 (the empty "
                    "cache and the install route, ~2-4 min)")
    args = ap.parse_args(argv)
    raw_args = sys.argv[1:] if argv is None else list(argv)
    if args.only == "cold":
        load = " ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a"
        print(f"6 cold start: empty cache and the install route (load {load}) ...", flush=True)
        text = "\n".join(cold_compile_section(bench_cold_compile()))
        print(text)
        if args.out is not None:
            args.out.write_text(text)
        return 0
    if args.out is None:
        args.out = HERE / "RESULTS.md"

    t0 = time.perf_counter()
    repeats = 7 if args.quick else 21
    res = {"date": _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
           "load": " ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a",
           "repeats": repeats}
    print("1/5 evdiff single run ...", flush=True)
    res["single"] = bench_single(repeats)
    print("1b drive layouts ...", flush=True)
    res["layout_repeats"] = 5 if args.quick else 11
    res["layouts"] = bench_layouts(res["layout_repeats"])
    print("2/5 CommonRoad multi-body + odeint ...", flush=True)
    res["commonroad"] = bench_commonroad(2 if args.quick else 3)
    print("3/5 Python controller ...", flush=True)
    res["python"] = bench_python_controller(3 if args.quick else 5)
    print("3b Gymnasium environment ...", flush=True)
    res["env"] = bench_env(3 if args.quick else 7)
    print("4/5 new process to first run ...", flush=True)
    res["cold_repeats"] = 3 if args.quick else 5
    res["cold"] = bench_cold_start(res["cold_repeats"])
    print("5/5 sweep throughput ...", flush=True)
    res["sweep_repeats"] = 2 if args.quick else 3
    res["sweeps"] = bench_sweeps(args.quick, res["sweep_repeats"], dask=not args.no_dask)
    print("5b sweep runs/s per core against the batch size ...", flush=True)
    res["batch"] = bench_batch_sizes(1 if args.quick else 3)
    if not args.no_cold_compile:
        print("6/7 cold start with an empty cache (compiles everything) ...", flush=True)
        res["cold_compile"] = bench_cold_compile()
    print("7/7 peak memory of a 1 h run ...", flush=True)
    res["memory"] = bench_memory()
    res["total_s"] = time.perf_counter() - t0
    text = report(res, raw_args)
    print()
    print(text)
    args.out.write_text(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
