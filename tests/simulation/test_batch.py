"""Runs batched through one compiled loop are the runs made alone, to the bit."""

from __future__ import annotations

import numpy as np
import pytest

from evdiff.controllers import make_controller
from evdiff.metrics import compute_metrics
from evdiff.scenarios import step
from evdiff.simulation import Simulation
from evdiff.simulation.batch import solve_batch

# (speed, kp): the high gain at 11 m/s locks a wheel within 0.3 s, the others stay stable
CASES = [(15.0, 0.3), (11.0, 3.0), (13.0, 1.0), (17.0, 0.1), (16.0, 0.6)]


def _sims(fsae, cases=CASES, controller="side-slip-pid"):
    return [Simulation(fsae, make_controller(controller, **{"side_slip.kp": kp}),
                       step(0.1, speed_mps=v, onset_s=0.2, duration_s=1.5, window_s=1.3)) for v, kp in cases]


def test_a_batch_gives_each_run_exactly_its_own_solve(fsae):
    """Each run of a batch goes through the same begin/control/finish as alone, one after
    the other: every logged column, the end (cause, time of loss), the Runge-Kutta steps and
    the metrics must be those of solve(), bit for bit, including a run that loses
    stability early in the middle of the batch (the run after it must start clean)."""
    alone = [s.solve() for s in _sims(fsae)]
    batched = solve_batch(_sims(fsae), batch_size=3)  # a batch of 3 and a batch of 2
    assert [s.stable for s in alone] == [True, False, True, True, True], [s.cause for s in alone]
    assert alone[1].t_loss_s < 0.5  # it leaves the batch early
    for a, b in zip(alone, batched):
        assert a.columns == b.columns and a.cause == b.cause and a.t_loss_s == b.t_loss_s
        assert a.rk_steps == b.rk_steps
        assert np.array_equal(a.log, b.log)
        ma, mb = compute_metrics(a), compute_metrics(b)
        assert ma.keys() == mb.keys()
        assert all(ma[k] == mb[k] for k in ma), {k: (ma[k], mb[k]) for k in ma if ma[k] != mb[k]}
    # the runs differ (speeds and gains reach the loop per run, not the first run's for all)
    assert len({round(float(s["side_slip_rad"][-1]), 9) for s in batched}) == len(batched)


def test_runs_of_different_combinations_are_batched_apart(fsae):
    """A batch holds one (plant, driver, controller) combination: an equal-torque run among
    side-slip PID runs is run with its own kernel, and every run still matches its solve()."""
    sims = _sims(fsae, CASES[:2])
    sims.insert(1, Simulation(fsae, "equal-torque", step(0.1, onset_s=0.2, duration_s=1.5, window_s=1.3)))
    alone = [s.solve() for s in (_sims(fsae, CASES[:1]) + [Simulation(fsae, "equal-torque", sims[1].scenario)]
                                 + _sims(fsae, CASES[1:2]))]
    batched = solve_batch(sims, batch_size=8)
    assert [s.controller for s in batched] == ["side-slip-pid", "equal-torque", "side-slip-pid"]
    for a, b in zip(alone, batched):
        assert np.array_equal(a.log, b.log) and a.cause == b.cause


def test_a_batch_size_below_one_is_refused(fsae):
    """A batch of no runs cannot run: one clear error naming the bound."""
    with pytest.raises(ValueError, match="batch_size must be >= 1"):
        solve_batch(_sims(fsae, CASES[:1]), batch_size=0)
