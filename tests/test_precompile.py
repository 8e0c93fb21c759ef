"""Compiling ahead of the runs (evdiff.simulation.precompile, `evdiff compile`, and
`evdiff reproduce`'s precompile step): on the one combination the suite compiles anyway
(fsae-ev, equal torque, the open-loop step)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
from typer.testing import CliRunner

from evdiff import _jit
from evdiff.cli import app
from evdiff.simulation import Combo, precompile, simulate

COMBO = Combo("fsae-ev", "equal-torque", "step-0.1")

_FRESH_RUN = r"""
import json
from evdiff.simulation import simulate
from evdiff.simulation.precompile import Combo, loop_of, simulation
sim = simulation(Combo("fsae-ev", "equal-torque", "step-0.1"))
run = loop_of(sim)
sol = sim.solve()
print(json.dumps({"hits": sum(run._cache_hits.values()), "misses": sum(run._cache_misses.values()),
                  "final": sol.final()}))
"""


def test_precompile_then_a_new_process_loads_and_runs_the_same():
    """After precompile (one worker) the combination is compiled or was cached, a second
    call finds it in the cache and starts no worker, and a new process running the whole
    scenario loads its loop from the cache (no compile) and gets this process's numbers to
    the bit: the tiny precompiling run compiled exactly the loop the real run needs."""
    first = precompile([COMBO], workers=1)
    assert first.count == 1 and first.loops == 1
    assert COMBO.describe() in first.compiled + first.cached
    second = precompile([COMBO, Combo("fsae-ev", "equal-torque", "sine-0.1")])
    assert second.workers == 0 and second.compiled == [] and second.loops == 1  # a sine: the same loop
    out = subprocess.run([sys.executable, "-c", _FRESH_RUN], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    fresh = json.loads(out.stdout.strip().splitlines()[-1])
    assert fresh["misses"] == 0 and fresh["hits"] == 1
    here = simulate("fsae-ev", "equal-torque", "step-0.1").final()
    assert fresh["final"].keys() == here.keys()
    assert all(fresh["final"][k] == here[k] or (np.isnan(here[k]) and fresh["final"][k] is None) for k in here)


def test_compile_command_help_and_a_bad_controller():
    """`evdiff compile --help` documents its options; an unknown or a Python-only
    controller is one error line naming --controllers, exit code 2, before anything runs."""
    runner = CliRunner()
    res = runner.invoke(app, ["compile", "--help"])
    assert res.exit_code == 0 and "--controllers" in res.output and "--all" in res.output
    for bad, says in (("nope", "unknown controller 'nope'"), ("mpc", "runs in Python")):
        res = runner.invoke(app, ["compile", "--controllers", f"equal-torque,{bad}"])
        assert res.exit_code == 2, res.output
        lines = res.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: --controllers:") and says in lines[0]


def test_reproduce_precompiles_every_loop_it_runs(tmp_path, monkeypatch):
    """Every closed loop `reproduce` runs (recorded where the compiled loop is called) is
    among the loops of the combinations it hands to precompile first (recorded at the call):
    no run of the study compiles after the parallel step. One car, no sensitivity study."""
    import evdiff.simulation as simulation_pkg
    from evdiff.experiments.reproduce import reproduce
    from evdiff.simulation import loop
    from evdiff.simulation.precompile import loop_key, simulation

    handed, ran = [], set()
    real_precompile, real_batch = simulation_pkg.precompile, loop.run_batch

    def spy_precompile(combos, **kw):
        handed.extend(combos)
        return real_precompile(combos, **kw)

    def spy_batch(plant, driver, control, sense, *arrays):
        run = loop.closed_loop(plant, driver, control) if sense is None else loop.closed_loop(plant, driver, control,
                                                                                              sense)
        ran.add(_jit._identity(run))
        return real_batch(plant, driver, control, sense, *arrays)

    monkeypatch.setattr(simulation_pkg, "precompile", spy_precompile)
    monkeypatch.setattr(loop, "run_batch", spy_batch)
    reproduce(tmp_path / "out", "fsae-ev", sensitivity=False)
    assert handed and ran
    assert ran <= {loop_key(simulation(c)) for c in handed}
    assert len(ran) >= 2  # the ideal-sensing loops and the estimated runs' (automotive sensors + EKF)
