"""One closed loop: the compiled loop, a Python controller and the Gymnasium environment run
the same stepper and give the same logs; measurements are taken at the sample instant."""

from __future__ import annotations

import numpy as np
import pytest

from evdiff.controllers import SideSlipPID, make_controller
from evdiff.models import layout as L
from evdiff.models import vehicle as V
from evdiff.scenarios import sine, step
from evdiff.simulation import Simulation


class Delegate:
    """A plain-Python controller that asks a built-in for its torques (its kernel, called
    from Python): whatever differs from the compiled run is the loop's doing."""

    def __init__(self, name):
        self.inner = make_controller(name)

    def reset(self, **kw):
        self.inner.reset(**kw)

    def step(self, m):
        return self.inner.step(m)


@pytest.mark.parametrize("name", ["equal-torque", "ackermann", "side-slip-pid"])
def test_python_controller_and_compiled_controller_give_identical_logs(fsae, name):
    sc = sine(0.1, onset_s=0.2, duration_s=1.5)
    compiled = Simulation(fsae, name, sc).solve()
    python = Simulation(fsae, Delegate(name), sc).solve()
    assert compiled.meta["compiled"] and not python.meta["compiled"]
    np.testing.assert_array_equal(compiled.log, python.log)


def test_the_environment_runs_the_same_stepper(fsae):
    """A policy that acts every sample with the built-in controller's torques gives the
    compiled run's log (to the rounding of torque / cap * cap)."""
    from evdiff.env import TorqueVectoringEnv
    from evdiff.controllers.base import Measurement

    sc = step(0.1, onset_s=0.2, duration_s=1.2)
    env = TorqueVectoringEnv(fsae, sc, policy_frequency_Hz=1.0 / fsae.controllers.sample_time_s, record=True)
    ctrl = SideSlipPID()
    _, info = env.reset(seed=0)
    ctrl.reset(vehicle=fsae, sample_time_s=env.ts, trim_torque_Nm=V.trim_torque_per_wheel(fsae))
    cap = fsae.powertrain.motors.rr.torque_cap_Nm  # = the left one's
    done = False
    while not done:
        m = Measurement(L.MEASUREMENT.pack(info["measurement"]))
        torques = ctrl.step(m)
        _, _, term, trunc, info = env.step(np.array([torques[n] / cap for n in env.action_names]))
        done = term or trunc
    episode = env.solution()
    compiled = Simulation(fsae, "side-slip-pid", sc).solve()
    assert episode.stable and len(episode) == len(compiled)
    np.testing.assert_allclose(episode.log, compiled.log, rtol=1e-9, atol=1e-9)


def test_measurement_is_taken_from_the_state_at_the_sample_instant(fsae):
    """What the controller sees (ay, ax) and what the loss check sees (slip ratios) equal a
    fresh evaluation of the logged state, not a Runge-Kutta stage's."""
    seen = []

    class Recorder(Delegate):
        def step(self, m):
            seen.append(m.as_dict())
            return super().step(m)

    sc = sine(0.12, frequency_Hz=1.0, onset_s=0.1, duration_s=1.0)
    sim = Simulation(fsae, Recorder("side-slip-pid"), sc)
    sol = sim.solve()
    assert len(seen) == len(sol) - 1  # one measurement per sample, the end row has none
    vp, tp = sim.vp, sim.tp
    aux, dx = np.zeros(L.N_AUX), np.zeros(L.N_STATE)
    states, inputs = sol.vectors(L.STATE), sol.vectors(L.INPUT)
    rhs = V.rhs_for(fsae)
    logged_aux = [(i, r.name) for i, r in enumerate(L.AUX) if r.name in sol.columns]
    worst = {"ay": 0.0, "fz": 0.0}
    for k in range(0, len(seen), 37):
        x, u = states[k].copy(), inputs[k].copy()
        drv = L.DRIVER.pack({"steer_rad": u[L.U_DELTA], "vx_target_mps": 15.0, "brake_demand": u[L.U_BRAKE],
                             "throttle_released": 0.0, "driver_time_s": -1.0, "driver_index": 0.0})
        V.apply_driver(u, vp, drv)  # the held steer's cosines, which the log leaves out
        rhs(x, u, vp, tp, sim.rp, dx, aux)  # a fresh evaluation of the state of sample k
        assert seen[k]["t_s"] == sol.t[k]
        assert seen[k]["ay_mps2"] == aux[L.A_AY] and seen[k]["ax_mps2"] == aux[L.A_AX]
        for i, name in logged_aux:  # loads, slips, forces, torques
            assert sol[name][k] == aux[i], name
        worst["ay"] = max(worst["ay"], abs(aux[L.A_AY]))
        worst["fz"] = max(worst["fz"], np.ptp(aux[L.A_FZ:L.A_FZ + 4]))
    assert worst["ay"] > 5.0 and worst["fz"] > 300.0  # a manoeuvre, not a trivial zero


def test_a_run_that_is_lost_ends_on_the_state_that_was_checked(fsae):
    """The lock is found on the logged state itself: the last row locks, no row before does."""
    sol = Simulation(fsae, "side-slip-pid", step(0.1, speed_mps=10.0, duration_s=4.0)).solve()
    assert sol.cause == "wheel lock" and sol.t[-1] == pytest.approx(sol.t_loss_s)
    slips = np.column_stack([sol[f"slip_ratio_{w}"] for w in ("fl", "fr", "rr", "rl")])
    assert slips[-1].min() < -0.8 and slips[:-1].min() >= -0.8
