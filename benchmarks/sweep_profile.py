"""Where a sweep run's time goes: the phases of ``run_one`` timed one by one.

    python benchmarks/sweep_profile.py [--runs 50] [--repeat 3]

The sweep: the paper's 0.1 rad step (6 s), side-slip PID, fsae-ev, a grid of speeds x kp
(``SPEC`` below), in this process (one core, the serial executor's path). Each run is
made through the same calls as :func:`evdiff.sweeps.runner.run_one`, with a clock between
them; the table is the mean per run over the repeats (warm: the compiled loop is loaded
first). All times are this process's CPU time (``time.process_time``): the machine is
shared, and the wall clock counts the other processes' turns too. Nothing asserts.
"""

from __future__ import annotations

import argparse
import inspect
import statistics
import time

from evdiff.sweeps import Sweep

SPEC = {
    "name": "profile",
    "vehicle": "fsae-ev",
    "controllers": ["side-slip-pid"],
    "scenario": "step-0.1",
    # 5 speeds x 10 gains: 50 runs; the high gains at low speed lose stability (they leave early)
    "grid": {"scenario.speed_mps": [11.0, 13.0, 15.0, 17.0, 19.0],
             "controller.side_slip.kp": [0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0]},
}


def profile_runs(runs, context) -> dict:
    """Seconds spent per phase over ``runs`` (the steps of runner.run_one)."""
    from evdiff.controllers.registry import resolve
    from evdiff.metrics import compute_metrics
    from evdiff.scenarios.scenario import scenario_from_dict
    from evdiff.simulation.simulation import Simulation
    from evdiff.sweeps import runner

    import resource

    faults = 0
    acc = dict.fromkeys(["base vehicle (validation, cached)", "vehicle overrides", "controller", "scenario",
                         "Simulation set-up (pack, plant, checks)", "reset + workspace + initial state",
                         "compiled loop", "Solution", "metrics", "row"], 0.0)
    clock = time.process_time  # CPU time: other processes' turns on a shared machine do not count
    for run in runs:
        t = clock()
        veh, ctrl, scen = {}, {}, {}
        for key, value in run["params"].items():
            prefix, rest = key.split(".", 1)
            {"vehicle": veh, "controller": ctrl, "scenario": scen}[prefix][rest] = value
        vehicle = runner._base_vehicle(context)
        t1 = clock(); acc["base vehicle (validation, cached)"] += t1 - t; t = t1
        if veh:
            vehicle = vehicle.replace(**veh)
        t1 = clock(); acc["vehicle overrides"] += t1 - t; t = t1
        controller = resolve(run["controller"], allow_import=True)(**ctrl)
        t1 = clock(); acc["controller"] += t1 - t; t = t1
        scenario = scenario_from_dict({**context["scenario"], **scen}, origin="scenario")
        t1 = clock(); acc["scenario"] += t1 - t; t = t1
        sim = Simulation(vehicle, controller, scenario, log_every=1)
        t1 = clock(); acc["Simulation set-up (pack, plant, checks)"] += t1 - t; t = t1
        ws = sim.workspace()
        c = sim.controller
        c.reset(vehicle=sim.vehicle, sample_time_s=sim.ts, trim_torque_Nm=sim.trim_torque_Nm)
        cfg, sensing = sim.settings(), sim._sensing()
        t1 = clock(); acc["reset + workspace + initial state"] += t1 - t; t = t1
        from evdiff.simulation.loop import run_compiled
        f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        run_compiled(sim.plant, sim.scenario.drive, c.kernel, ws, sim.vp, sim.tp, sim.rp, sim.dp, c.cp, c.cs,
                     sim.lim, cfg, sensing)
        faults += resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0
        t1 = clock(); acc["compiled loop"] += t1 - t; t = t1
        sol = sim.solution(ws, 0.0)
        t1 = clock(); acc["Solution"] += t1 - t; t = t1
        m = compute_metrics(sol)
        t1 = clock(); acc["metrics"] += t1 - t; t = t1
        row = {"run_id": run["run_id"], **run["params"], **m, "rk_steps": int(sol.rk_steps), "error": None}
        assert row
        t1 = clock(); acc["row"] += t1 - t; t = t1
    acc["page faults in the loop (count, not ms)"] = faults
    return acc


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    from evdiff.sweeps.runner import run_chunk

    sw = Sweep(SPEC)
    runs, ctx = sw.runs, sw.resolved.context
    run_chunk(ctx, runs[:2])  # load the compiled loop
    totals = []
    for _ in range(args.repeat):
        totals.append(profile_runs(runs, ctx))
    t_chunk = []
    for _ in range(args.repeat):
        t0 = time.process_time()
        rows = run_chunk(ctx, runs)
        t_chunk.append(time.process_time() - t0)
    n = len(runs)
    unstable = sum(1 for r in rows if not r["stable"])
    print(f"{n} runs ({unstable} lose stability), mean per run over {args.repeat} repeats (CPU ms):")
    phases = totals[0].keys()
    total = 0.0
    for p in phases:
        if p.startswith("page faults"):
            print(f"  {p:42s} {statistics.median(t[p] for t in totals) / n:7.0f} per run")
            continue
        ms = statistics.median(t[p] for t in totals) / n * 1e3
        total += ms
        print(f"  {p:42s} {ms:7.3f}")
    print(f"  {'sum':42s} {total:7.3f}")
    print(f"run_chunk of all {n} runs: {min(t_chunk) / n * 1e3:.3f} ms per run (best of {args.repeat}), "
          f"{n / min(t_chunk):.1f} runs/s")
    if "batch_size" in inspect.signature(run_chunk).parameters:
        t_b = []
        for _ in range(args.repeat):
            t0 = time.process_time()
            run_chunk(ctx, runs, batch_size=16)
            t_b.append(time.process_time() - t0)
        print(f"the same, batched 16 at a time: {min(t_b) / n * 1e3:.3f} ms per run, {n / min(t_b):.1f} runs/s")


if __name__ == "__main__":
    main()
