"""The energy ledger of a run (docs/energy.md): where the motors' work went, computed from
the run's logged signals and the vehicle's parameters.

The mechanical energy the model carries (docs/model.md E2, E3c, E4, E19) is

    E = 1/2 m (vx^2 + vy^2) + 1/2 Iz r^2 + 1/2 Ix p^2 + sum_i 1/2 J_i w_i^2
        + 1/2 (k_f + k_r) phi^2 + m_s g h_s (cos(phi) - 1)          (the last if the gravity roll moment is on)

(with the inertial roll coupling, docs/model.md E2c, the roll term is that of the rolling
sprung mass, 1/2 (Ix + m_s h_s^2) p^2 + S r vx - S' p (vy + x_s r)), and along the model's
equations its rate is the sum of the powers of this module: the motors, the friction
brakes, the tyres' slip (F . v_slip at each contact patch), the rolling resistance, the
roll damper, a limited-slip clutch, and, in the uncoupled form (E2 has no inertial coupling
of roll to the planar motion), the roll work of the lateral tyre forces,
p (m_s h_s / m) sum_i Fyb_i, which it puts into roll without taking it from the
translation: ``roll_coupling_source_J`` (0 with the coupling). ``residual_J`` is what the
ledger leaves over.

Every term is a work done *on* the car's mechanical energy over the run (J): > 0 puts
energy in (a driving motor), < 0 takes it out (a brake, a slipping tyre, the damper).

Quadrature: the trapezoidal rule over the logged rows, each interval with the value just
after its start (the row: the held input of the coming period) and the value just before
its end (the motor torques the state records, the brake demand held): the powers that
depend on the held input jump at the sample instants. Second order, like Heun's method;
the steer's own jumps (tyre forces at the new steer) are taken at the row, which leaves a
first-order part (docs/energy.md section 4).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Mapping

import numpy as np

from evdiff.layout import WHEELS
from evdiff.errors import EvdiffInputError
from evdiff.models.layout import DIFF_LSD, VEHICLE
from evdiff.models.vehicle import G

_AXLES = {"front": ("fl", "fr"), "rear": ("rl", "rr")}  # (left, right)
_FRONT = ("fl", "fr")

TOTALS = (
    "motor_work_J", "motor_drive_work_J", "motor_regen_work_J", "motor_abs_work_J",
    "brake_work_J", "tyre_slip_work_J", "tyre_slip_longitudinal_work_J", "tyre_slip_lateral_work_J",
    "rolling_resistance_work_J", "roll_damping_work_J", "differential_friction_work_J",
    "roll_coupling_source_J",
    "kinetic_translation_change_J", "kinetic_yaw_change_J", "kinetic_roll_change_J", "kinetic_wheel_spin_change_J",
    "potential_roll_spring_change_J", "potential_gravity_change_J", "energy_change_J",
    "work_J", "residual_J",
)
"""The run totals every ledger has (per-motor and per-wheel terms come besides)."""


def vehicle_params(vehicle) -> dict[str, float]:
    """The packed vehicle parameters by name (:data:`~evdiff.models.layout.VEHICLE`) of a
    :class:`~evdiff.parameters.vehicle.Vehicle`, or a mapping of them as it is."""
    if isinstance(vehicle, Mapping):
        return dict(vehicle)
    hit = _PACKED.get(id(vehicle))
    if hit is not None and hit[0] is vehicle:  # vehicles are frozen: packed once (a sweep asks per run)
        return dict(hit[1])
    from evdiff.models.vehicle import pack_vehicle

    vp = VEHICLE.unpack(pack_vehicle(vehicle, vehicle.magic_formula()))
    if len(_PACKED) >= 32:
        _PACKED.clear()
    _PACKED[id(vehicle)] = (vehicle, vp)
    return dict(vp)


_PACKED: dict[int, tuple[object, dict]] = {}


def run_vehicle_params(sol, vehicle=None) -> dict[str, float]:
    """The parameters (:func:`vehicle_params`) of the vehicle a solution was run with:
    ``vehicle`` if given, else the one the solution carries (``sol.meta["vehicle"]``), else
    its preset or file by ``sol.vehicle_name``. Checked against the run's own log: the axle
    loads at t = 0 (straight running, no transfer yet) must be the vehicle's static ones,
    m g lr/l and m g lf/l, to 1e-9 m g. Raises :class:`~evdiff.errors.EvdiffInputError` if
    the vehicle cannot be found or does not match."""
    if vehicle is None:
        vehicle = (sol.meta or {}).get("vehicle")
    if vehicle is None:
        try:
            vp = _named_params(sol.vehicle_name, _mtime(sol.vehicle_name))
        except (EvdiffInputError, OSError, ValueError) as exc:
            raise EvdiffInputError(
                f"energy ledger of a run of '{sol.vehicle_name}': that vehicle cannot be loaded by its name "
                f"({type(exc).__name__}); pass the Vehicle the run used: sol.energy(vehicle)") from None
    else:
        vp = vehicle_params(vehicle)
    if len(sol):
        front = float(sol["fz_fl_N"][0] + sol["fz_fr_N"][0])
        rear = float(sol["fz_rr_N"][0] + sol["fz_rl_N"][0])
        l = vp["lf_m"] + vp["lr_m"]
        weight = vp["mass_kg"] * G
        want = (weight * vp["lr_m"] / l, weight * vp["lf_m"] / l)
        if abs(front - want[0]) > 1e-9 * weight or abs(rear - want[1]) > 1e-9 * weight:
            raise EvdiffInputError(
                f"energy ledger of a run of '{sol.vehicle_name}': its axle loads at t = 0 ({front:.3f} N front, "
                f"{rear:.3f} N rear) are not the static loads of the vehicle given ({want[0]:.3f} N, {want[1]:.3f} N, "
                f"within 1e-9 m g): pass the Vehicle the run used: sol.energy(vehicle)")
    return vp


def _mtime(name: str) -> int:
    """A vehicle file's modification time (0 for a preset name): part of the cache key."""
    try:
        return Path(name).stat().st_mtime_ns
    except OSError:
        return 0


@functools.lru_cache(maxsize=16)
def _named_params(name: str, mtime: int) -> dict[str, float]:
    """:func:`vehicle_params` of a preset or vehicle file, loaded once (a sweep asks per run)."""
    from evdiff.parameters.vehicle import load_vehicle

    return vehicle_params(load_vehicle(name))


def contact_slip_velocity(signals, vehicle) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Velocity (m/s) of each wheel's contact patch over the ground, in the wheel's axes:
    ``{wheel: (longitudinal, lateral)}`` = (vx_i - R w_i, vy_i), with vx_i, vy_i the
    wheel-centre velocity of E8 from the logged vx, vy, r and the wheel's logged steer (roll
    steer included) and the rolling radius R of E7 (the patch of a wheel rolling at
    R w_i = vx_i does not slide). The tyre's power on it, Fx v_long + Fy v_lat, is what the
    slip dissipates (<= 0 when the forces oppose the slip)."""
    sig = _reader(signals)
    return _slip_velocity(vehicle_params(vehicle), sig, _steer_trig(sig))


def _reader(signals):
    """``sig(name)``: a signal as a contiguous float array, read from ``signals`` once (a
    column of a row-ordered log is strided: copied once, it is read fast by every use)."""
    s = {}

    def sig(name):
        if name not in s:
            s[name] = np.ascontiguousarray(signals[name], dtype=float)
        return s[name]

    return sig


def _steer_trig(sig) -> dict[str, tuple[np.ndarray, np.ndarray] | None]:
    """``{wheel: (cos(delta), sin(delta))}`` of each wheel's logged steer, computed once for
    the slip velocity and the body-axis forces alike (the trigonometry is the costliest
    part of the ledger); None for a wheel that never steered (delta = 0 at every row: the
    wheel's axes are the body's, cos 1 and sin 0 exactly, as a rear wheel without roll steer)."""
    out = {}
    for wh in WHEELS:
        delta = sig(f"steer_{wh}_rad")
        out[wh] = (np.cos(delta), np.sin(delta)) if delta.any() else None
    return out


def _slip_velocity(vp, sig, trig):
    """:func:`contact_slip_velocity` of signals read by ``sig`` (:func:`_reader`)."""
    vx, vy, r = sig("vx_mps"), sig("vy_mps"), sig("yaw_rate_radps")
    lf, lr, df, dr = vp["lf_m"], vp["lr_m"], vp["track_front_m"], vp["track_rear_m"]
    pos = {"fl": (lf, 0.5 * df), "fr": (lf, -0.5 * df), "rr": (-lr, -0.5 * dr), "rl": (-lr, 0.5 * dr)}
    out = {}
    for wh in WHEELS:
        xi, yi = pos[wh]
        ux, uy = vx - yi * r, vy + xi * r  # wheel-centre velocity, body frame (E8)
        vxi, vyi = ux, uy  # ... in the wheel frame
        if trig[wh] is not None:
            cd, sd = trig[wh]
            vxi, vyi = ux * cd + uy * sd, -ux * sd + uy * cd
        out[wh] = (vxi - vp["wheel_radius_m"] * sig(f"wheel_speed_{wh}_radps"), vyi)
    return out


def _interval(plus, minus, dt):
    """Work over each interval [t_k, t_k+1] of length ``dt[k]``: trapezoid of the value just
    after t_k (``plus[k]``) and just before t_k+1 (``minus[k+1]``)."""
    return 0.5 * (plus[:-1] + minus[1:]) * dt


def _cumulative(dw):
    return np.concatenate(([0.0], np.cumsum(dw)))


def _integrator(t, cumulative: bool):
    """``work(plus, minus=None)``: the quadrature of a power over the run (minus None: the
    power has no jumps, plus is both). With ``cumulative`` the work of each interval
    (:func:`_interval`); else only its total, the same sum as the intervals' taken as dot
    products with the steps (no array per interval: what the metrics ask of every run)."""
    dt = np.diff(t)
    if cumulative:
        return lambda plus, minus=None: _interval(plus, plus if minus is None else minus, dt)
    # sum_k 0.5 (plus_k + minus_k+1) dt_k = 0.5 (plus[:-1] . dt + minus[1:] . dt); without a
    # jump sum_k plus_k w_k with the trapezoid's weights w_k = 0.5 (dt_k-1 + dt_k)
    weights = 0.5 * (np.concatenate((dt, [0.0])) + np.concatenate(([0.0], dt)))

    def work(plus, minus=None):
        if minus is None:
            return float(plus @ weights)
        return 0.5 * (float(plus[:-1] @ dt) + float(minus[1:] @ dt))

    return work


def _coupling_kinetic(vp, vx, vy, r, phi, p, sh):
    """The kinetic energy of the inertial coupling (docs/model.md E2c, T_c): the sprung mass
    rolled off C, S r vx - S' p (vy + x_s r) with S = m_s h_s sin(phi), S' = m_s h_s cos(phi)
    and x_s the sprung mass centre ahead of C (J)."""
    l = vp["lf_m"] + vp["lr_m"]
    lr_s = (vp["mass_kg"] * vp["lr_m"] - vp["unsprung_mass_front_kg"] * l) / vp["sprung_mass_kg"]
    xs = lr_s - vp["lr_m"]
    return sh * np.sin(phi) * r * vx - sh * np.cos(phi) * p * (vy + xs * r)


def _stored_energy(vp, vx, vy, r, phi, p, w) -> dict[str, np.ndarray]:
    """The mechanical energy the model stores (the module's E), by part, at the rows given."""
    coupled = vp["roll_coupling_inertial"] != 0.0
    sh = vp["sprung_mass_kg"] * vp["sprung_height_above_roll_axis_m"]  # m_s h_s
    inertia = {wh: vp["spin_inertia_front_kgm2"] if wh in _FRONT else vp["spin_inertia_rear_kgm2"] for wh in WHEELS}
    k_roll = vp["roll_stiffness_front_Nm_per_rad"] + vp["roll_stiffness_rear_Nm_per_rad"]
    m_s_g_hs = vp["gravity_roll_moment"] * vp["sprung_mass_kg"] * G * vp["sprung_height_above_roll_axis_m"]
    return {
        "kinetic_translation_change_J": 0.5 * vp["mass_kg"] * (vx * vx + vy * vy),
        "kinetic_yaw_change_J": 0.5 * vp["yaw_inertia_kgm2"] * r * r,
        "kinetic_roll_change_J": (0.5 * (vp["roll_inertia_kgm2"] + sh * vp["sprung_height_above_roll_axis_m"]) * p * p
                                  + _coupling_kinetic(vp, vx, vy, r, phi, p, sh)) if coupled
                                 else 0.5 * vp["roll_inertia_kgm2"] * p * p,
        "kinetic_wheel_spin_change_J": sum(0.5 * inertia[wh] * w[wh] ** 2 for wh in WHEELS),
        "potential_roll_spring_change_J": 0.5 * k_roll * phi * phi,
        "potential_gravity_change_J": m_s_g_hs * (np.cos(phi) - 1.0),  # the sprung CG sinks as it rolls out
    }


def energy_ledger(signals, vehicle, motors, cumulative: bool = False):
    """The energy ledger of a run.

    ``signals``: the run's signals by name (a :class:`~evdiff.solution.Solution` or a
    mapping of arrays: ``time_s``, the body and wheel states, the tyre forces and loads, the
    wheels' steer, drive and brake torques, each motor's applied torque and torque state,
    ``brake_demand``, each axle motor's ``diff_<a>_transfer_Nm``); ``vehicle``: its
    :class:`~evdiff.parameters.vehicle.Vehicle` (or :func:`vehicle_params`); ``motors``: the
    car's motors (``("rr", "rl")``).

    Returns a dict of run totals in J (:data:`TOTALS`, and per motor
    ``motor_<m>_work_J``/``_drive_work_J``/``_regen_work_J``, per wheel
    ``tyre_slip_longitudinal_<w>_J``, ``tyre_slip_lateral_<w>_J``, ``brake_<w>_work_J``,
    ``rolling_resistance_<w>_J``, per axle motor ``differential_friction_<a>_J``); with
    ``cumulative`` a dict of arrays instead, each the same quantity from the start of the run
    to every logged instant (and ``time_s``).
    """
    vp = vehicle_params(vehicle)
    sig = _reader(signals)
    t = sig("time_s")
    if len(t) < 1:
        raise EvdiffInputError("the run logged no rows: it has no energy ledger")
    work = _integrator(t, cumulative)

    vx, vy, r = sig("vx_mps"), sig("vy_mps"), sig("yaw_rate_radps")
    phi, p = sig("roll_rad"), sig("roll_rate_radps")
    w = {wh: sig(f"wheel_speed_{wh}_radps") for wh in WHEELS}
    coupled = vp["roll_coupling_inertial"] != 0.0
    sh = vp["sprung_mass_kg"] * vp["sprung_height_above_roll_axis_m"]  # m_s h_s

    dw: dict = {}  # work by term: over each interval (cumulative), else over the run

    # --- motors: P_m = T_m w_m (E20); the torque just before a sample is the one the state records
    for m in motors:
        speed = sum(w[x] for x in _AXLES[m]) / 2.0 if m in _AXLES else w[m]
        plus = sig(f"torque_{m}_Nm") * speed
        lagged = vp[f"motor_{m}_time_constant_s"] > 0.0  # a lagged torque is continuous: the output is both
        t_minus = sig(f"torque_{m}_Nm") if lagged else sig(f"torque_{m}_state_Nm")
        if lagged:
            dw[f"motor_{m}_drive_work_J"] = work(np.maximum(plus, 0.0))
            dw[f"motor_{m}_regen_work_J"] = work(np.minimum(plus, 0.0))
            dw[f"motor_{m}_abs_work_J"] = work(np.abs(plus))
        else:
            minus = t_minus * speed
            dw[f"motor_{m}_drive_work_J"] = work(np.maximum(plus, 0.0), np.maximum(minus, 0.0))
            dw[f"motor_{m}_regen_work_J"] = work(np.minimum(plus, 0.0), np.minimum(minus, 0.0))
            dw[f"motor_{m}_abs_work_J"] = work(np.abs(plus), np.abs(minus))
        if m in _AXLES and vp[f"diff_{m}_type"] == DIFF_LSD:
            # limited-slip clutch: it passes `transfer` from the right wheel to the left, so the
            # wheels take T w_m + transfer (w_l - w_r); slipping, |transfer| is its capacity
            # 0.5 (preload + locking |T|) against the slip (stuck, the slip is 0)
            left, right = _AXLES[m]
            slip = w[left] - w[right]
            d_plus = sig(f"diff_{m}_transfer_Nm") * slip
            cap = 0.5 * (vp[f"diff_{m}_preload_Nm"] + vp[f"diff_{m}_locking"] * np.abs(t_minus))
            d_minus = -cap * np.abs(slip)
            dw[f"differential_friction_{m}_J"] = work(d_plus, d_minus)

    # --- per wheel: tyre slip power F . v_slip, rolling resistance, friction brake (E8, E19)
    trig = _steer_trig(sig)
    slip = _slip_velocity(vp, sig, trig)
    sum_fyb = np.zeros_like(t)
    brake_lagged = vp["brake_time_constant_s"] > 0.0
    if not brake_lagged:
        demand = sig("brake_demand")
        held = np.concatenate(([0.0], demand[:-1]))  # the demand held over the period ending here
    for wh in WHEELS:
        fx, fy, fz = sig(f"fx_{wh}_N"), sig(f"fy_{wh}_N"), sig(f"fz_{wh}_N")
        dw[f"tyre_slip_longitudinal_{wh}_J"] = work(fx * slip[wh][0])
        dw[f"tyre_slip_lateral_{wh}_J"] = work(fy * slip[wh][1])
        # rolling resistance a Fz, against the spin and smoothed through w = 0 (E19)
        p_rr = -vp["rolling_resistance_arm_m"] * fz * w[wh] ** 2 / np.maximum(np.abs(w[wh]), 1.0)
        dw[f"rolling_resistance_{wh}_J"] = work(p_rr)
        # friction brake: signed against the spin; without a brake lag it follows the held demand
        b_plus = sig(f"brake_torque_{wh}_Nm") * w[wh]
        if brake_lagged:
            dw[f"brake_{wh}_work_J"] = work(b_plus)
        else:
            b_max = vp["brake_max_front_wheel_Nm"] if wh in _FRONT else vp["brake_max_rear_wheel_Nm"]
            dw[f"brake_{wh}_work_J"] = work(b_plus, -np.abs(w[wh]) * held * b_max)
        if not coupled:  # the lateral force in body axes (E3b)
            if trig[wh] is None:
                sum_fyb = sum_fyb + fy
            else:
                sum_fyb = sum_fyb + fx * trig[wh][1] + fy * trig[wh][0]

    # --- roll: damper (E4), and the lateral forces' roll work that the uncoupled model takes from
    # nowhere: p (m_s h_s / m) sum Fyb (E3c); 0 with the inertial coupling (E2c), which pays for it
    c_roll = vp["roll_damping_front_Nms_per_rad"] + vp["roll_damping_rear_Nms_per_rad"]
    dw["roll_damping_work_J"] = work(-c_roll * p * p)
    dw["roll_coupling_source_J"] = work(np.zeros_like(t) if coupled else p * (sh / vp["mass_kg"]) * sum_fyb)

    # --- stored energy (state only: exact at the samples): at every row, or for the totals at
    # the first and the last only
    rows = slice(None) if cumulative else [0, len(t) - 1]
    stored = _stored_energy(vp, vx[rows], vy[rows], r[rows], phi[rows], p[rows], {wh: w[wh][rows] for wh in WHEELS})
    if cumulative:  # every term from the first row to each row
        cum = {k: _cumulative(v) for k, v in dw.items()}
        cum.update({k: v - v[0] for k, v in stored.items()})
        zero = np.zeros_like(t)
    else:  # the run's totals only (what the metrics ask of every run: no cumulative arrays)
        cum = dw
        cum.update({k: float(v[-1] - v[0]) for k, v in stored.items()})
        zero = 0.0

    def total(keys):
        return sum((cum[k] for k in keys if k in cum), zero)

    out = {"time_s": t}
    for m in motors:
        out[f"motor_{m}_drive_work_J"] = cum[f"motor_{m}_drive_work_J"]
        out[f"motor_{m}_regen_work_J"] = cum[f"motor_{m}_regen_work_J"]
        out[f"motor_{m}_work_J"] = cum[f"motor_{m}_drive_work_J"] + cum[f"motor_{m}_regen_work_J"]
    out["motor_drive_work_J"] = total(f"motor_{m}_drive_work_J" for m in motors)
    out["motor_regen_work_J"] = total(f"motor_{m}_regen_work_J" for m in motors)
    out["motor_work_J"] = out["motor_drive_work_J"] + out["motor_regen_work_J"]
    out["motor_abs_work_J"] = total(f"motor_{m}_abs_work_J" for m in motors)
    for prefix in ("brake_", "rolling_resistance_", "tyre_slip_longitudinal_", "tyre_slip_lateral_"):
        for wh in WHEELS:
            key = f"{prefix}{wh}_work_J" if prefix == "brake_" else f"{prefix}{wh}_J"
            out[key] = cum[key]
    out["brake_work_J"] = total(f"brake_{wh}_work_J" for wh in WHEELS)
    out["tyre_slip_longitudinal_work_J"] = total(f"tyre_slip_longitudinal_{wh}_J" for wh in WHEELS)
    out["tyre_slip_lateral_work_J"] = total(f"tyre_slip_lateral_{wh}_J" for wh in WHEELS)
    out["tyre_slip_work_J"] = out["tyre_slip_longitudinal_work_J"] + out["tyre_slip_lateral_work_J"]
    out["rolling_resistance_work_J"] = total(f"rolling_resistance_{wh}_J" for wh in WHEELS)
    out["roll_damping_work_J"] = cum["roll_damping_work_J"]
    for a in _AXLES:
        if f"differential_friction_{a}_J" in cum:
            out[f"differential_friction_{a}_J"] = cum[f"differential_friction_{a}_J"]
    out["differential_friction_work_J"] = total(f"differential_friction_{m}_J" for m in motors)
    out["roll_coupling_source_J"] = cum["roll_coupling_source_J"]
    for k in stored:
        out[k] = cum[k]
    out["energy_change_J"] = sum((cum[k] for k in stored), zero)
    out["work_J"] = (out["motor_work_J"] + out["brake_work_J"] + out["tyre_slip_work_J"]
                     + out["rolling_resistance_work_J"] + out["roll_damping_work_J"]
                     + out["differential_friction_work_J"] + out["roll_coupling_source_J"])
    out["residual_J"] = out["work_J"] - out["energy_change_J"]
    if cumulative:
        return out
    return {k: float(v) for k, v in out.items() if k != "time_s"}
