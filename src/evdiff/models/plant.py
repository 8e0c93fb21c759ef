"""What a vehicle model gives the closed loop: its compiled kernels, by role.

The loop (:mod:`evdiff.simulation.loop`) is written once against this interface and
compiled once per (plant, controller, driver); a second vehicle model is a second
:class:`Plant`, not a copy of the loop. The arrays are those of :mod:`evdiff.models.layout`
(``x`` state, ``u`` input, ``aux`` outputs, ``vp`` vehicle parameters, ``tp`` tyre
coefficients, ``rp`` the road (:mod:`evdiff.roads`), ``meas`` measurement, ``cmd`` motor command, ``drv`` driver command, ``lim``
stability limits).

The right-hand side comes in two parts so that the controller can be given the outputs at
the sample instant without a third evaluation per step: ``outputs`` is everything the state
and the held steer determine (tyre forces, loads, slips, accelerations), and
``derivatives`` adds what the commanded torques change (the wheel spin and motor
equations). A model whose forces depended on the commanded torques directly would compute
them in ``derivatives`` too; the split is a promise that ``outputs`` does not read the
torque commands.
"""

from __future__ import annotations

from typing import Callable, NamedTuple


class Plant(NamedTuple):
    outputs: Callable
    """``outputs(x, u, vp, tp, rp, aux)``: fill ``aux`` at state ``x`` on the road ``rp`` (no
    torque command read)."""
    derivatives: Callable
    """``derivatives(x, u, vp, tp, aux, dx)``: fill ``dx`` (and the applied torques in
    ``aux``) from ``outputs``' ``aux`` and the commanded torques."""
    apply_driver: Callable
    """``apply_driver(u, vp, drv)``: the driver's command (steer, brake) into the input."""
    apply_command: Callable
    """``apply_command(u, vp, cmd)``: the motor torque command into the input."""
    measure: Callable
    """``measure(x, u, aux, drv, t, meas)``: the controller's measurement at a sample."""
    loss_cause: Callable
    """``loss_cause(x, aux, lim, drv) -> int``: why the state counts as lost, or 0."""
    stiffness: Callable
    """``stiffness(x, vp, tp, aux) -> float``: the largest rate (1/s) of the stiff modes,
    which bounds the integrator's step."""
    end_step: Callable
    """``end_step(x, x0, u, vp, aux, h)``: after each integration step of ``h`` s from ``x0``,
    the events the smooth equations cannot carry (a wheel braked to rest, a clutch that grabs)."""
    step_events: bool = True
    """False if ``end_step`` never reads ``x0`` (the loop then does not keep it)."""
    integrated: tuple = ()
    """Names of the :data:`~evdiff.models.layout.STATE` rows this plant has: those the
    right-hand side reads or whose derivative it can make non-zero. The loop carries only
    these through the integration stages; the others (a motor slot the car has not, the
    brakes of a run that never brakes) keep their initial value and are never read. Empty:
    every row."""
    logged: tuple = ()
    """Names of the :data:`~evdiff.models.layout.LOG` rows a run of this plant writes (the
    time first); the others it leaves out of its log."""
    fixed: tuple = ()
    """Signals the plant holds fixed in such a run (not logged; the simulation knows their
    value: brakes never applied, a uniform road's friction)."""
