"""Time the paper's 12 runs (and the benchmark's 15 s run) under the working tree and under
another git revision, in one run, and print the per-run ratios work / base.

    python benchmarks/compare_revisions.py HEAD~3                       # working tree vs HEAD~3
    python benchmarks/compare_revisions.py HEAD~3 --repeats 5 --out cmp.md
    python benchmarks/compare_revisions.py HEAD --work-rev HEAD         # same code on both sides

How it works. BASE_REV (and --work-rev, if given) is checked out with ``git worktree add
--detach`` into a temporary folder, removed at the end. Each side runs in its own child
process of this interpreter with ``PYTHONPATH=<tree>/src`` in front of the venv's editable
install; the child prints where ``evdiff`` came from and refuses to run if it is not that
tree. Each child loads, warms up (one untimed solve of every run: compilation excluded) and
times every run ``--inner`` times round robin, then prints its times as JSON on stdout.
Rounds alternate between the sides (base, work, work, base, base, work, ...), ``--repeats``
rounds each, so drift of the shared machine hits both alike. A run's time is its minimum
over all samples of a side; its noise is how far the per-round minima of one side scatter
above their best, (median - best) / best, the larger of the two sides'. The median, not the
worst round: on this shared machine another tenant's burst slows a whole round (every run
~40 % at once), which says nothing about the code. A run is called slower only when
work / base - 1 exceeds that noise. With ``--clock cpu`` every run is timed by the child
thread's CPU time (``time.thread_time``): a process that waits for a core on a loaded machine
uses none, so the load inflates it far less than the wall time. One process per round, not
one per side: two processes
of the same code may differ by a few per cent (e.g. where the machine code lands in memory),
and with one process per side that would read as a difference between the revisions.

Both sides use this interpreter and its numpy and numba; only evdiff's sources differ.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import hashlib
import json
import math
import os
import platform
import shlex
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from run_benchmarks import cpu_model, n_cpus  # the benchmark's own machine description

HERE = Path(__file__).resolve().parent

# The child uses only entry points that older trees have too (Simulation, load_scenario,
# sine, load_vehicle), so that any revision worth comparing against can run it.
CHILD = r"""
import gc, json, sys, time
from pathlib import Path

out, sys.stdout = sys.stdout, sys.stderr  # only our JSON goes to the parent's pipe
src, inner = Path(sys.argv[1]).resolve(), int(sys.argv[2])
clock = time.thread_time if sys.argv[3] == "cpu" else time.perf_counter

import evdiff
where = Path(evdiff.__file__).resolve()
if src not in where.parents:
    sys.exit(f"evdiff was imported from {where}, not from {src}: PYTHONPATH did not win")

from evdiff.parameters.vehicle import load_vehicle
from evdiff.scenarios import load_scenario, sine
from evdiff.simulation import Simulation

vehicle = load_vehicle("fsae-ev")
controllers = ("equal-torque", "ackermann", "side-slip-pid")
scenarios = {name: load_scenario(name) for name in ("step-0.1", "step-0.12", "sine-0.1", "sine-0.13")}
scenarios["bench-sine-15s"] = sine(0.1, frequency_Hz=1.0 / 6.0, speed_mps=15.0, onset_s=0.0, duration_s=15.0)
runs = [(s, c) for s in scenarios for c in controllers]

t0 = time.perf_counter()
for s, c in runs:
    Simulation(vehicle, c, scenarios[s]).solve()
warm_s = time.perf_counter() - t0

times = {f"{s} / {c}": [] for s, c in runs}
gc.collect()
for _ in range(inner):
    # round robin, so a burst of load hits every run alike
    for s, c in runs:
        sim = Simulation(vehicle, c, scenarios[s])
        t0 = clock()
        sim.solve()
        times[f"{s} / {c}"].append(clock() - t0)

from numba.core import config
json.dump({"evdiff_file": str(where), "warm_s": warm_s, "times": times,
           "numba_cache_dir": config.CACHE_DIR}, out)
"""


class SideFailed(RuntimeError):
    pass


# -- git -------------------------------------------------------------------------------
def git(repo: Path, *args: str) -> str:
    res = subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True)
    if res.returncode:
        raise SystemExit(f"compare_revisions: git {' '.join(args)} failed: {res.stderr.strip()}")
    return res.stdout.strip()


def describe_rev(repo: Path, rev: str) -> dict:
    res = subprocess.run(["git", "-C", str(repo), "rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}"],
                         capture_output=True, text=True)
    if res.returncode:
        raise SystemExit(f"compare_revisions: {rev!r} is not a commit of {repo}")
    sha = res.stdout.strip()
    return {"rev": rev, "hash": sha, "subject": git(repo, "log", "-1", "--format=%s", sha)}


def describe_worktree(repo: Path) -> dict:
    head = describe_rev(repo, "HEAD")
    dirty = [line for line in git(repo, "status", "--porcelain", "--", "src").splitlines() if line.strip()]
    head["rev"] = "working tree"
    head["note"] = f"{len(dirty)} changed or new files under src/ since HEAD" if dirty else "clean, same as HEAD"
    return head


# -- one side, one round ------------------------------------------------------------------
def run_side(label: str, side: dict, inner: int, clock: str = "wall") -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(side["src"]), env.get("PYTHONPATH")) if p)
    # -P: the child's cwd must not put some other evdiff first on sys.path
    res = subprocess.run([sys.executable, "-P", "-c", CHILD, str(side["src"]), str(inner), clock],
                         capture_output=True, text=True, env=env, cwd=side["src"].parent)
    what = f"the {label} side ({side['rev']} = {side['hash'][:10]} '{side['subject']}')"
    if res.returncode:
        tail = "\n".join(res.stderr.strip().splitlines()[-25:])
        raise SideFailed(f"{what} failed (exit {res.returncode}):\n{tail}")
    try:
        return json.loads(res.stdout)
    except json.JSONDecodeError:
        raise SideFailed(f"{what} printed no JSON result:\n{res.stdout[-2000:]}\n{res.stderr[-2000:]}") from None


def drop_numba_cache(tree_src: Path, cache_dir: str | None) -> None:
    """numba names a cache subfolder after the source folder's path (its
    ``get_suitable_cache_subpath``): a temporary tree's compiled kernels are never found
    again, so they would only pile up in evdiff's cache folder. Removes just those."""
    if not cache_dir or not Path(cache_dir).is_dir():
        return
    for d in {p.parent for p in tree_src.rglob("*.py")}:
        sub = Path(cache_dir) / f"{d.name}_{hashlib.sha1(str(d).encode()).hexdigest()}"
        shutil.rmtree(sub, ignore_errors=True)
    try:
        Path(cache_dir).rmdir()  # only if nothing else is in it
    except OSError:
        pass


# -- statistics and report ------------------------------------------------------------------
def summarise(rounds: dict) -> list[dict]:
    rows = []
    for run in rounds["base"][0]["times"]:
        row = {"run": run}
        for label in ("base", "work"):
            minima = [min(r["times"][run]) for r in rounds[label]]
            row[label] = min(minima)
            row[f"{label}_n"] = sum(len(r["times"][run]) for r in rounds[label])
            best = min(minima)
            row[f"{label}_spread"] = (statistics.median(minima) - best) / best if len(minima) > 1 else math.nan
        row["ratio"] = row["work"] / row["base"]
        row["noise"] = max(row["base_spread"], row["work_spread"])
        if math.isnan(row["noise"]):
            row["verdict"] = "? (1 round)"
        elif row["ratio"] - 1 > row["noise"]:
            row["verdict"] = "SLOWER"
        elif 1 - row["ratio"] > row["noise"]:
            row["verdict"] = "faster"
        else:
            row["verdict"] = "same"
        rows.append(row)
    return rows


def table(rows: list[dict]) -> list[str]:
    out = ["| run (scenario / controller) | base best (ms) | work best (ms) | work / base | noise base / work | "
           "samples base / work | |",
           "|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['run']} | {1e3 * r['base']:.2f} | {1e3 * r['work']:.2f} | {r['ratio']:.3f} | "
                   f"{100 * r['base_spread']:.1f} % / {100 * r['work_spread']:.1f} % | {r['base_n']} / {r['work_n']} | "
                   f"{r['verdict']} |")
    return out


def overall(rows: list[dict]) -> list[str]:
    worst = max(rows, key=lambda r: r["ratio"])
    geo = math.exp(statistics.fmean(math.log(r["ratio"]) for r in rows))
    slower = [r["run"] for r in rows if r["verdict"] == "SLOWER"]
    noise = [r["noise"] for r in rows if not math.isnan(r["noise"])]
    lines = [f"Largest ratio work / base: {worst['ratio']:.3f} ({worst['run']}); geometric mean over the "
             f"{len(rows)} runs: {geo:.3f}."]
    if not noise:
        lines.append("Noise unknown with one round per side (use --repeats >= 2).")
    else:
        lines.append(f"Noise ((median - best) / best of one side's per-round minima, the larger side's): median "
                     f"{100 * statistics.median(noise):.1f} %, largest {100 * max(noise):.1f} %.")
        lines.append("Slower beyond the noise: " + (", ".join(slower) if slower else
                                                    f"none of the {len(rows)} runs."))
    return lines


def report(meta: dict, rows: list[dict]) -> str:
    lines = ["# evdiff: working tree vs base revision, the paper's runs", ""]
    lines.append(f"- date: {meta['date']}")
    lines.append(f"- machine: {n_cpus()} CPUs ({os.cpu_count()} online), {cpu_model()}, "
                 f"{platform.system()} {platform.release()}; load average {meta['load_start']} at start, "
                 f"{meta['load_end']} at end")
    lines.append(f"- Python {platform.python_version()} ({sys.executable}), same interpreter for both sides")
    for label in ("base", "work"):
        s = meta[label]
        note = f", {s['note']}" if s.get("note") else ""
        lines.append(f"- {label}: {s['rev']} = `{s['hash']}` \"{s['subject']}\"{note}; evdiff from `{s['evdiff_file']}`")
    lines.append(f"- command: `{meta['command']}` (in {meta['cwd']}; {meta['total_s']:.0f} s)")
    lines.append(f"- {meta['repeats']} rounds per side, alternating ({meta['order']}), each a fresh process that "
                 f"warms up and then times every run {meta['inner']} times; `Simulation(...).solve()` timed "
                 f"({'thread CPU time' if meta['clock'] == 'cpu' else 'wall time'}), "
                 f"the Simulation built outside the timer. 12 paper runs (fsae-ev, 4 scenarios x 3 controllers) "
                 f"and the benchmark's 15 s sine 0.1 sin(pi t/3) at 15 m/s (`bench-sine-15s`).")
    lines.append("")
    lines += table(rows)
    lines.append("")
    lines += overall(rows)
    lines.append("")
    lines.append("best: minimum over all samples of that side. noise: (median - best) / best of that side's "
                 "per-round minima. SLOWER: work / base - 1 exceeds the larger of the two noises.")
    return "\n".join(lines) + "\n"


# -- main -------------------------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("base_rev", metavar="BASE_REV", help="any git revision: HEAD~3, a hash, a branch")
    ap.add_argument("--repeats", type=int, default=8, help="rounds (processes) per side (default 8)")
    ap.add_argument("--inner", type=int, default=5, help="timings of every run within one round (default 5)")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="wall: perf_counter (default); cpu: the child's thread CPU time (thread_time), which "
                         "leaves out the time the process waited for a core on a loaded machine")
    ap.add_argument("--work-rev", metavar="REV", help="time this revision instead of the working tree")
    ap.add_argument("--out", type=Path, help="also write the report as Markdown to this file")
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.inner < 1:
        ap.error("--repeats and --inner must be >= 1")

    repo = Path(git(HERE, "rev-parse", "--show-toplevel"))
    base = describe_rev(repo, args.base_rev)
    work = describe_rev(repo, args.work_rev) if args.work_rev else describe_worktree(repo)
    if not args.work_rev:
        work["src"] = repo / "src"

    # SIGTERM would otherwise skip the finally below and leave the worktree registered
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    tmp = Path(tempfile.mkdtemp(prefix="evdiff-compare-"))
    sides = {"base": base, "work": work}
    worktrees, cache_dirs = {}, {}
    t_start = time.perf_counter()
    meta = {"date": _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
            "load_start": " ".join(f"{x:.2f}" for x in os.getloadavg()),
            "command": shlex.join([sys.executable, *(sys.argv if argv is None else [sys.argv[0], *argv])]),
            "cwd": os.getcwd(), "repeats": args.repeats, "inner": args.inner, "clock": args.clock}
    try:
        for label, side in sides.items():
            if "src" not in side:
                worktrees[label] = tmp / label
                git(repo, "worktree", "add", "--detach", "--quiet", str(worktrees[label]), side["hash"])
                side["src"] = worktrees[label] / "src"
        rounds = {"base": [], "work": []}
        order = []
        for i in range(args.repeats):
            # base, work, work, base, ...: a linear drift of the machine cancels out in pairs
            for label in (("base", "work") if i % 2 == 0 else ("work", "base")):
                t0 = time.perf_counter()
                res = run_side(label, sides[label], args.inner, args.clock)
                rounds[label].append(res)
                sides[label]["evdiff_file"] = res["evdiff_file"]
                cache_dirs[label] = res.get("numba_cache_dir")
                order.append(label)
                print(f"round {i + 1}/{args.repeats} {label}: warm-up {res['warm_s']:.1f} s, "
                      f"{time.perf_counter() - t0:.1f} s in all (evdiff from {res['evdiff_file']})", flush=True)
        meta["order"] = " ".join(order)
    except SideFailed as err:
        print(f"compare_revisions: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("compare_revisions: interrupted", file=sys.stderr)
        return 130
    finally:
        for label, path in worktrees.items():
            drop_numba_cache(path / "src", cache_dirs.get(label))
            subprocess.run(["git", "-C", str(repo), "worktree", "remove", "--force", str(path)],
                           capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)

    meta["load_end"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    meta["total_s"] = time.perf_counter() - t_start
    meta["base"], meta["work"] = base, work
    rows = summarise(rounds)
    text = report(meta, rows)
    print()
    print(text)
    if args.out:
        args.out.write_text(text)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
