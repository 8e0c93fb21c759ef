"""Sweep throughput per core with batched runs: runs/s of one worker for batch sizes
1/8/16/32/64, against the sweep of another revision (default: the one before batching), in
one run on this machine.

    python benchmarks/sweep_batch.py                   # against 9dc2a6d, 5 rounds
    python benchmarks/sweep_batch.py --base HEAD~3 --rounds 7 --out benchmarks/SWEEP_BATCH.md

The sweep: 64 runs of the paper's 0.1 rad step (6 s), side-slip PID, fsae-ev, a grid of
8 speeds x 8 gains (``SPEC``; the high gains at low speed lose stability and leave their
batch early). Measured: ``run_chunk(context, runs)`` over all 64 runs, one chunk, in this
process's core (what one worker process does per chunk: build, loop, metrics), and the
whole serial ``Sweep.run`` into a fresh folder (with the Parquet store). Each
configuration (the base revision's sweep, and each batch size of the working tree) runs in
a fresh child process of its own (``PYTHONPATH=<tree>/src``; the base tree is ``git
archive`` of ``--base`` into a temporary folder), warmed by one untimed chunk (compilation
excluded), like a worker that runs only it; every configuration once per round, the order
turned each round, and each figure is the best of its rounds (the shared machine's bursts
only ever slow a round). Nothing asserts.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SIZES = (1, 8, 16, 32, 64)  # the issue asks for 1/8/32/64; 16 is the default

SPEC = {
    "name": "batch-bench",
    "vehicle": "fsae-ev",
    "controllers": ["side-slip-pid"],
    "scenario": "step-0.1",
    "grid": {"scenario.speed_mps": [11.0, 12.0, 13.0, 14.0, 15.0, 16.0, 17.0, 18.0],
             "controller.side_slip.kp": [0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 2.0]},
    "chunk_size": 64,
}

CHILD = r"""
import inspect, json, sys, tempfile, time
from pathlib import Path
out, sys.stdout = sys.stdout, sys.stderr
src, spec, label, repeats = Path(sys.argv[1]).resolve(), json.loads(sys.argv[2]), sys.argv[3], int(sys.argv[4])
import evdiff
assert Path(evdiff.__file__).resolve().is_relative_to(src), (evdiff.__file__, src)
from evdiff.sweeps import Sweep
from evdiff.sweeps.runner import run_chunk
sw = Sweep(spec)
runs, ctx = sw.runs, sw.resolved.context
kw = {} if label == "base" else {"batch_size": int(label)}
rows = run_chunk(ctx, runs, **kw)  # warm: load (or compile) the loop, the allocator's steady state
res = {"unstable": sum(1 for r in rows if not r["stable"]), "runs": len(runs), "chunk": [], "sweep": []}
for _ in range(repeats):
    t0 = time.perf_counter()
    run_chunk(ctx, runs, **kw)
    res["chunk"].append(time.perf_counter() - t0)
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        Sweep(spec).run(Path(d) / "out", executor="serial", progress=False, **kw)
        res["sweep"].append(time.perf_counter() - t0)
print(json.dumps(res), file=out)
"""


def run_side(tree_src: Path, label: str, repeats: int) -> dict:
    """One fresh process of ``tree_src`` timing ``label`` ('base': that tree's run_chunk as it
    is; else the batch size): a worker that runs only this configuration."""
    env = {**os.environ, "PYTHONPATH": str(tree_src)}
    p = subprocess.run([sys.executable, "-c", CHILD, str(tree_src), json.dumps(SPEC), label, str(repeats)],
                       capture_output=True, text=True, env=env, timeout=1800)
    if p.returncode:
        raise RuntimeError(p.stderr[-3000:])
    return json.loads(p.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", default="9dc2a6d", help="revision to compare against (default: before batching)")
    ap.add_argument("--rounds", type=int, default=5, help="rounds per side")
    ap.add_argument("--repeats", type=int, default=2, help="timed chunks per batch size in a round")
    ap.add_argument("--out", type=Path, help="also write the report (Markdown) here")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="evdiff-base-") as tmp:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.base, "src"], capture_output=True,
                                 check=True).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        sides = {"base": Path(tmp) / "src", "work": ROOT / "src"}
        labels = ["base", *map(str, SIZES)]
        got: dict = {label: [] for label in labels}
        for r in range(args.rounds):  # every configuration once per round, the order turned each round
            for label in (labels if r % 2 == 0 else labels[::-1]):
                got[label].append(run_side(sides["base" if label == "base" else "work"], label, args.repeats))
                print(f"  round {r} {label}: {json.dumps(got[label][-1])}", file=sys.stderr)
    n, unstable = got["1"][0]["runs"], got["1"][0]["unstable"]
    best = {kind: {label: min(min(g[kind]) for g in got[label]) for label in labels} for kind in ("chunk", "sweep")}
    base_c, base_s = n / best["chunk"]["base"], n / best["sweep"]["base"]
    lines = [f"# Sweep throughput per core, batched runs ({time.strftime('%Y-%m-%d')})", "",
             f"{n} runs of the 0.1 rad step (6 s), side-slip PID, fsae-ev, 8 speeds x 8 gains ({unstable} lose "
             f"stability); base = {args.base}. Each configuration in its own fresh process per round (warmed by one "
             f"untimed chunk), best of {args.rounds} rounds x {args.repeats}; load average at the end "
             f"{os.getloadavg()[0]:.1f}. `python benchmarks/sweep_batch.py` writes this table.", "",
             "| batch size | run_chunk runs/s | vs base | serial Sweep.run runs/s | vs base |", "|---|---|---|---|---|",
             f"| base ({args.base}) | {base_c:.1f} | 1.00 | {base_s:.1f} | 1.00 |"]
    for s in SIZES:
        c, w = n / best["chunk"][str(s)], n / best["sweep"][str(s)]
        lines.append(f"| {s} | {c:.1f} | {c / base_c:.2f} | {w:.1f} | {w / base_s:.2f} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
