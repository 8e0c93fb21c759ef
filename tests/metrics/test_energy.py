"""The energy ledger (docs/energy.md): the work of the motors, brakes, tyres, rolling
resistance and roll damper, and the change of the stored energy, from a run's own logs.
Energy conservation is a law the model obeys whatever its controller: the ledger closes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from evdiff.errors import EvdiffInputError
from evdiff.metrics import compute_metrics, contact_slip_velocity
from evdiff.metrics.energy import TOTALS
from evdiff.parameters.vehicle import load_vehicle
from evdiff.scenarios import Scenario, sine
from evdiff.simulation import Simulation, StabilityLimits

WHEELS = ("fl", "fr", "rr", "rl")
# a 1 Hz sine at 20 m/s: the roll mode worked hard (the uncoupled roll model's weak spot)
SINE_1HZ = sine(0.04, frequency_Hz=1.0, speed_mps=20.0, onset_s=0.5, duration_s=3.5, name="sine 1 Hz at 20 m/s")
COUPLED = {"chassis.roll_coupling": "inertial"}  # docs/model.md E2c
NO_CAMBER = {"suspension.camber_per_roll_front_rad_per_rad": 0.0, "suspension.camber_per_roll_rear_rad_per_rad": 0.0}


def _closes(ledger, scale):
    assert abs(ledger["residual_J"]) <= 1e-3 * scale, ledger


@pytest.mark.parametrize("controller", ["equal-torque", "side-slip-pid"])
@pytest.mark.parametrize("scenario", ["step-0.1", "sine-0.1", "step-0.12", "sine-0.13"])
def test_the_ledger_closes_on_the_papers_runs(run, controller, scenario):
    """All work done on the car equals the change of its stored energy, to 1e-3 of the
    motors' absolute work (found: <= 1.8e-4, the steer step's one jump; the sines 1e-5 or
    less), with wheels lifting in the 0.12 step: no term is missing or double-counted."""
    sol = run(controller, scenario)
    ledger = sol.energy()
    assert ledger["motor_abs_work_J"] > 1e4  # the scale is real work (10-50 kJ)
    _closes(ledger, ledger["motor_abs_work_J"])
    # the tyres take most of it: the motors work against slip and rolling resistance
    assert ledger["tyre_slip_work_J"] < -0.5 * ledger["motor_work_J"] and ledger["rolling_resistance_work_J"] < 0


@pytest.mark.parametrize("controller", ["equal-torque", "side-slip-pid"])
@pytest.mark.parametrize("scenario", ["step-0.1", "sine-0.1", "step-0.12", "sine-0.13"])
def test_the_ledger_closes_on_the_papers_runs_with_the_inertial_coupling(controller, scenario):
    """With the rolling sprung mass coupled to the lateral and yaw equations (E2c) the roll
    work is paid by the translation: no source term, and the same bound as the uncoupled
    model's, the coupling's kinetic cross term in the roll energy (found <= 1.8e-4, as uncoupled). A cross
    term on the wrong side or a missing mass-matrix term would leave the roll work (tens of J)
    and the coupling's kinetic energy open."""
    car = load_vehicle("fsae-ev", **COUPLED)
    e = Simulation(car, controller, scenario).solve().energy()
    assert e["roll_coupling_source_J"] == 0.0
    _closes(e, e["motor_abs_work_J"])


@pytest.mark.parametrize("controller", ["equal-torque", "side-slip-pid"])
def test_the_ledger_closes_on_a_1hz_sine_and_roll_takes_its_energy_from_nowhere(controller):
    """The model's roll equation is uncoupled from the planar motion, so the ledger splits
    into two that close on their own: the planar one (motors, brakes, tyres, rolling
    resistance against translation, yaw and wheel spin) and the roll one, in which the
    lateral forces' roll work (roll_coupling_source_J, 32-41 J here) feeds the damper and
    the roll energies. Either closing on its own fails if a term is on the wrong side."""
    sol = Simulation("fsae-ev", controller, SINE_1HZ).solve()
    e = sol.energy()
    _closes(e, e["motor_abs_work_J"])
    roll = e["roll_coupling_source_J"] + e["roll_damping_work_J"] - (
        e["kinetic_roll_change_J"] + e["potential_roll_spring_change_J"] + e["potential_gravity_change_J"])
    # to 1e-2 of the damper's work (found 3.7e-3: the overdamped roll mode, c/Ix = 360 1/s, is
    # fast for the 1 ms trapezoid; a term on the wrong side would miss by 60 J)
    assert abs(roll) <= 1e-2 * abs(e["roll_damping_work_J"])
    assert e["roll_coupling_source_J"] > 0.5 * -e["roll_damping_work_J"] > 10.0  # it drives the roll mode
    planar = (e["motor_work_J"] + e["brake_work_J"] + e["tyre_slip_work_J"] + e["rolling_resistance_work_J"]
              - e["kinetic_translation_change_J"] - e["kinetic_yaw_change_J"] - e["kinetic_wheel_spin_change_J"])
    assert abs(planar) <= 1e-3 * e["motor_abs_work_J"]


@pytest.mark.parametrize("controller", ["equal-torque", "side-slip-pid"])
def test_with_the_inertial_coupling_the_translation_pays_for_the_roll(controller):
    """With the inertial coupling (E2c) nothing comes from nowhere: the source term is 0, the
    whole ledger closes to 1e-3 of the motors' absolute work (found 2.3e-4 and 6e-5), and the
    planar part alone no longer closes: it misses by what the roll mode took (the damper's
    work and the roll energies, 27-34 J here), to 5 % of it (found 4 %: the roll balance's
    own quadrature). The coupling moves the energy; it does not make it."""
    sol = Simulation(load_vehicle("fsae-ev", **COUPLED), controller, SINE_1HZ).solve()
    e = sol.energy()
    assert e["roll_coupling_source_J"] == 0.0
    _closes(e, e["motor_abs_work_J"])
    roll_took = (e["kinetic_roll_change_J"] + e["potential_roll_spring_change_J"] + e["potential_gravity_change_J"]
                 - e["roll_damping_work_J"])
    assert roll_took > 10.0
    planar = (e["motor_work_J"] + e["brake_work_J"] + e["tyre_slip_work_J"] + e["rolling_resistance_work_J"]
              - e["kinetic_translation_change_J"] - e["kinetic_yaw_change_J"] - e["kinetic_wheel_spin_change_J"])
    assert planar == pytest.approx(roll_took, rel=0.05)


def test_the_residual_halves_with_the_sample_time():
    """The residual is the quadrature's (docs/energy.md section 4): the trapezoid is second
    order, but the held steer jumps at every sample and the log has the tyre forces only
    after the jump, which leaves a part of first order: half the sample time, half the
    residual (found 2.1)."""
    res = [Simulation("fsae-ev", "equal-torque", SINE_1HZ, sample_time_s=ts).solve().energy()["residual_J"]
           for ts in (1e-3, 5e-4)]
    assert 1.8 < res[0] / res[1] < 2.4


def test_tyre_slip_power_is_never_positive_without_camber_thrust():
    """A tyre's force on its sliding contact patch opposes the slip: F . v_slip <= 0 at every
    wheel, every instant, longitudinally and laterally, driving and regenerating. Camber
    thrust is excluded by running with camber_per_roll 0 (upright wheels: no inclination,
    no thrust); with the preset's camber the lateral power does turn positive (the thrust
    pushes the patch the way it slides), which is why it is excluded."""
    for changes, upright in ((NO_CAMBER, True), ({}, False)):
        car = load_vehicle("fsae-ev", **changes)
        sol = Simulation(car, "side-slip-pid", SINE_1HZ).solve()
        slip = contact_slip_velocity(sol, car)
        worst = max(float(np.max(sol[f"fy_{w}_N"] * slip[w][1])) for w in WHEELS)
        for w in WHEELS:
            p_long, p_lat = sol[f"fx_{w}_N"] * slip[w][0], sol[f"fy_{w}_N"] * slip[w][1]
            assert np.min(p_lat) < -100.0  # the wheels work: hundreds of W
            assert np.max(p_long) <= 0.0
            if upright:
                assert np.max(p_lat) <= 0.0
        if not upright:
            assert worst > 0.0
        e = sol.energy(car)
        for w in WHEELS:
            assert e[f"tyre_slip_longitudinal_{w}_J"] < 0 and e[f"tyre_slip_lateral_{w}_J"] < 0


def test_the_friction_brakes_remove_the_kinetic_energy():
    """Braking to rest from 15 m/s: the brakes take most of the kinetic energy the car
    loses (~90 %); the rest goes to tyre slip, most of it on the rear wheels, which lock
    under the forward load transfer and slide (a locked wheel's brake does no work: its
    share is the tyre's), and to rolling resistance; each brake only takes energy, never
    gives it; the ledger closes to 1e-4 of the energy lost."""
    stop = Scenario(kind="step", amplitude_rad=0.0, onset_s=0.5, speed_mps=15.0, duration_s=6.0,
                    speed_profile={"times_s": [0.0, 0.5, 0.51], "speed_mps": [15.0, 15.0, 0.0]},
                    brake_profile={"times_s": [0.0, 0.5, 0.51], "demand": [0.0, 0.0, 0.6]})
    sol = Simulation("fsae-ev", "equal-torque", stop, limits=StabilityLimits(slip_ratio_lock=1.01)).solve()
    assert sol.cause == "stopped"
    e = sol.energy()
    lost = -e["energy_change_J"]
    assert lost > 0.9 * 0.5 * 318.0 * 14.0**2  # from 15 m/s to below 1 m/s
    assert abs(e["residual_J"]) <= 1e-4 * lost
    assert 0.8 * lost < -e["brake_work_J"] < lost
    assert -e["brake_work_J"] - e["tyre_slip_work_J"] - e["rolling_resistance_work_J"] > 0.98 * lost
    for w in ("rr", "rl"):  # the sliding rear wheels' tyres take more than the rolling fronts'
        assert e[f"tyre_slip_longitudinal_{w}_J"] < 2.0 * e["tyre_slip_longitudinal_fl_J"]
    assert e["motor_work_J"] < 0.01 * lost  # the motors do not brake here
    cum = sol.energy(cumulative=True)
    for w in WHEELS:
        assert np.all(np.diff(cum[f"brake_{w}_work_J"]) <= 0.0)


@pytest.mark.parametrize("preset", ["fsae-ev", "fsae-ev-fwd", "fsae-ev-awd", "fsae-ev-lsd"])
def test_the_ledger_closes_on_every_drive_layout(preset):
    """Front, rear or four-wheel drive, or an axle motor through a limited-slip
    differential: the same ledger closes. The LSD's clutch dissipates 440 J in the 0.1 rad
    step, 100 times the residual: without that term the ledger would not close."""
    sol = Simulation(preset, "equal-torque", "step-0.1").solve()
    e = sol.energy()
    _closes(e, e["motor_abs_work_J"])
    if preset == "fsae-ev-lsd":
        assert e["differential_friction_work_J"] < -100.0 * abs(e["residual_J"])
    else:
        assert e["differential_friction_work_J"] == 0.0


def test_the_ledger_in_a_solution_and_in_the_metrics(run, fsae):
    """The cumulative ledger ends at the totals; the metrics carry them. The ledger uses the
    vehicle the solution carries; a vehicle whose static loads are not the run's is refused,
    and so is a modified vehicle a solution does not carry and cannot name (one error), not
    guessed: its metric columns are None."""
    sol = run("side-slip-pid", "step-0.1")
    totals = sol.energy()
    assert set(TOTALS) <= set(totals)
    cum = sol.energy(cumulative=True)
    assert cum.columns[0] == "time_s" and len(cum) == len(sol)
    for k in ("motor_work_J", "tyre_slip_work_J", "residual_J"):
        assert cum[k].iloc[-1] == pytest.approx(totals[k], rel=1e-12, abs=1e-6) and cum[k].iloc[0] == 0.0
    assert totals["motor_drive_work_J"] + totals["motor_regen_work_J"] == pytest.approx(totals["motor_work_J"])
    assert totals["motor_regen_work_J"] < 0  # the PID brakes the inner wheel electrically
    m = compute_metrics(sol)
    assert m["energy_motor_work_J"] == totals["motor_work_J"] and m["energy_residual_J"] == totals["residual_J"]

    heavy = fsae.replace(**{"chassis.mass_kg": 340.0})
    hsol = Simulation(heavy, "side-slip-pid", "step-0.1").solve()
    _closes(hsol.energy(), hsol.energy()["motor_abs_work_J"])  # the vehicle the solution carries
    with pytest.raises(EvdiffInputError, match="static loads"):
        hsol.energy(fsae)  # the preset's loads are not this run's
    bare = dataclasses.replace(hsol, meta={})  # a solution that does not carry its (modified) vehicle
    with pytest.raises(EvdiffInputError, match="pass the Vehicle"):
        bare.energy()
    assert compute_metrics(bare)["energy_residual_J"] is None
    assert bare.energy(heavy) == hsol.energy()


@pytest.mark.parametrize("preset", ["fsae-ev", "fsae-ev-lsd"])
def test_the_totals_are_the_cumulative_ledger_at_the_end(preset):
    """The totals (what the metrics ask of every run) are computed without per-interval
    arrays, the cumulative ledger with them: two paths over the same powers. Every term,
    per motor, wheel and axle too, must end the same to 1e-12 of the motors' absolute work
    (found <= 2e-15: rounding); a term taken with the wrong jump (the torque state for the
    output, the demand not held) or missing in one path misses by far more (the PID's
    regeneration, 6.5 kJ; the LSD clutch, 449 J)."""
    controller = "side-slip-pid" if preset == "fsae-ev" else "equal-torque"
    sol = Simulation(preset, controller, "step-0.1").solve()
    totals, cum = sol.energy(), sol.energy(cumulative=True)
    assert set(totals) == set(cum.columns) - {"time_s"}
    scale = totals["motor_abs_work_J"]
    for key, value in totals.items():
        assert abs(cum[key].iloc[-1] - value) <= 1e-12 * scale, key
