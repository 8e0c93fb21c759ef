"""The linearised roll model used for controller design (docs/linear-model.md E11-E18, E21,
E24, E31-E33; derivation and numeric checks in its sections 2-6).

Constant forward speed ``vx``, small angles, one linear tyre per wheel with camber thrust
and roll steer (E12, E13), and the lateral component of its straight-running longitudinal
force Fx_i through the wheel's steer (E15b)::

    Fy_i    = -Calpha_i alpha_i - Cphi_i phi
    alpha_i = beta + x_i r / vx - s_i delta - Cdelta_i phi        (s_i = 1 front, 0 rear)
    lateral force on the body: Fy_i + Fx_i (s_i delta + Cdelta_i phi)

The force system is linear in (r, p, beta, phi, delta); its coefficients C_X, D_X, E_X
(lateral force, yaw moment, roll moment per unit of X, docs/linear-model.md section 3) define
the equations of motion E14, E15; their steady state E16 gives the Z coefficients of E18
and E32, from which follow the side-slip gain E17, the yaw-rate gain E31 and the
zero-side-slip torque difference dT* of E24.

Signs follow the nonlinear model (:mod:`evdiff.models.vehicle`): body frame x forward,
y left, z up; ``phi > 0`` right side down; ``dFx = Fx3 - Fx4`` (rear-right minus
rear-left), ``dT = R dFx`` (E21). Wheel order 1 FL, 2 FR, 3 RR, 4 RL.

Typical use::

    from evdiff.models.linear import LinearModel, gain_schedule
    lin = LinearModel.from_vehicle(load_vehicle("fsae-ev"), 15.0)
    lin.beta_per_delta, lin.yaw_rate_per_delta, lin.dT_star_per_delta
    A, B, C, D = lin.state_space()
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from evdiff.errors import EvdiffInputError
from evdiff.models.vehicle import G  # m/s^2, the nonlinear model's

STATE_NAMES = ("side_slip_rad", "yaw_rate_radps", "roll_rad", "roll_rate_radps")
INPUT_NAMES = ("steer_rad", "force_difference_N")
OUTPUT_NAMES = ("side_slip_rad", "yaw_rate_radps", "roll_rad", "lateral_acceleration_mps2")

#: Coefficient names, in the order of docs/linear-model.md section 3 (row C, D, E; column r, p,
#: beta, phi, delta).
COEFFICIENT_NAMES = tuple(f"{row}_{col}" for row in "CDE" for col in ("r", "p", "beta", "phi", "delta"))

#: Default speed grid of :func:`gain_schedule` (m/s).
DEFAULT_SCHEDULE_SPEEDS = np.arange(3.0, 45.0 + 0.25, 0.5)


@dataclass(frozen=True)
class LinearModel:
    """Linear 4-state roll model (beta, r, phi, p) of a rear-driven car at speed ``vx``.

    All tyre values are **per tyre** and positive in the sense of E12/E13 (a symmetric car:
    the two tyres of an axle are equal). Build it with :meth:`from_vehicle` (values from a
    :class:`~evdiff.parameters.vehicle.Vehicle` and its Magic Formula tyre) or
    :meth:`from_parameters` (plain numbers, e.g. docs/linear-model.md section 6).

    Parameters
    ----------
    mass_kg, yaw_inertia_kgm2, roll_inertia_kgm2
        m, I_z, I_x.
    lf_m, lr_m
        CG to front / rear axle.
    track_front_m, track_rear_m
        d_f, d_r. Only d_r enters (the yaw moment (d_r/2) dFx); d_f is kept for the record.
    cornering_stiffness_front, cornering_stiffness_rear
        C_alpha per tyre (N/rad, > 0).
    camber_thrust_front, camber_thrust_rear
        C_phi per tyre (N per rad of roll); > 0 when roll reduces the cornering force.
    roll_steer_front, roll_steer_rear
        C_delta (rad of steer per rad of roll, E13).
    lever_arm_front_m, lever_arm_rear_m
        h_i: height of the CG above the point where the axle's lateral force enters the
        rolling body (-z_i of E3c).
    roll_stiffness_Nm_per_rad, roll_damping_Nms_per_rad
        Total k and c (E4).
    gravity_roll_stiffness_Nm_per_rad
        w m_s g h_s: the destabilising roll moment of the sprung weight per rad of roll
        (0 to omit it).
    wheel_radius_m
        R of E21 (dT = R dFx).
    speed_mps
        Forward speed v_x (> 0).
    roll_stiffness_front_fraction
        k_f / k: the share of the roll spring moment the front axle passes to its wheels.
    transfer_per_ay_front_kgm, transfer_per_ay_rear_kgm
        K_f, K_r: the axle's load-transfer moment per m/s^2 of ay that does not pass the
        springs (the sprung force at the roll centre and the unsprung mass's own, E10c):
        m_s (lr_s/l) e_f + m_uf h_f and m_s (lf_s/l) e_r + m_ur h_r (kg m).
    spin_inertia_front_kgm2, spin_inertia_rear_kgm2
        J of one wheel (with its share of rotor): its gyroscopic moment r J w with
        w = vx / R adds to its axle's lateral transfer (E10c).
    rolling_resistance_arm_m
        a of the rolling resistance torque a N: under lateral load transfer the outer
        wheels roll with more resistance, a yaw moment -(a/R) sum_axles dN d (E15a).
    longitudinal_force_front_N, longitudinal_force_rear_N
        Fx_i per tyre (N, wheel frame, > 0 forward) in straight running at constant speed:
        drive torque minus rolling resistance over R. Steered by s_i delta + Cdelta_i phi,
        its lateral component Fx_i (s_i delta + Cdelta_i phi) adds to the tyre's (E15b).
    coupling_sprung_moment_kgm, coupling_sprung_height_m, coupling_sprung_ahead_m
        The inertial roll coupling (docs/model.md E2c, docs/linear-model.md section 5):
        m_s h_s (0: uncoupled, the paper's equations), h_s, and x_s, the sprung mass
        centre's distance ahead of C. With it, ``roll_inertia_kgm2`` is about the sprung
        mass centre and the roll axis adds m_s h_s^2.
    The last eleven default to values that leave them out (from_parameters).
    """

    mass_kg: float
    yaw_inertia_kgm2: float
    roll_inertia_kgm2: float
    lf_m: float
    lr_m: float
    track_front_m: float
    track_rear_m: float
    cornering_stiffness_front: float
    cornering_stiffness_rear: float
    camber_thrust_front: float
    camber_thrust_rear: float
    roll_steer_front: float
    roll_steer_rear: float
    lever_arm_front_m: float
    lever_arm_rear_m: float
    roll_stiffness_Nm_per_rad: float
    roll_damping_Nms_per_rad: float
    gravity_roll_stiffness_Nm_per_rad: float
    wheel_radius_m: float
    speed_mps: float
    roll_stiffness_front_fraction: float = 0.5
    transfer_per_ay_front_kgm: float = 0.0
    transfer_per_ay_rear_kgm: float = 0.0
    spin_inertia_front_kgm2: float = 0.0
    spin_inertia_rear_kgm2: float = 0.0
    rolling_resistance_arm_m: float = 0.0
    coupling_sprung_moment_kgm: float = 0.0
    coupling_sprung_height_m: float = 0.0
    coupling_sprung_ahead_m: float = 0.0
    longitudinal_force_front_N: float = 0.0
    longitudinal_force_rear_N: float = 0.0

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not math.isfinite(value):
                raise EvdiffInputError(f"linear model: {f.name} must be a finite number, got {value!r}")
        if self.speed_mps <= 0:
            raise EvdiffInputError(
                f"linear model: speed must be > 0 m/s (the model divides by vx), got {self.speed_mps}")
        for name in ("mass_kg", "yaw_inertia_kgm2", "roll_inertia_kgm2", "lf_m", "lr_m", "track_rear_m"):
            if getattr(self, name) <= 0:
                raise EvdiffInputError(f"linear model: {name} must be > 0, got {getattr(self, name)}")

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_parameters(
        cls,
        *,
        mass_kg: float,
        yaw_inertia_kgm2: float,
        roll_inertia_kgm2: float,
        lf_m: float,
        lr_m: float,
        track_front_m: float,
        track_rear_m: float,
        cornering_stiffness_front: float,
        cornering_stiffness_rear: float,
        lever_arm_front_m: float,
        lever_arm_rear_m: float,
        roll_stiffness_Nm_per_rad: float,
        roll_damping_Nms_per_rad: float,
        wheel_radius_m: float,
        speed_mps: float,
        camber_thrust_front: float = 0.0,
        camber_thrust_rear: float = 0.0,
        roll_steer_front: float = 0.0,
        roll_steer_rear: float = 0.0,
        gravity_roll_stiffness_Nm_per_rad: float = 0.0,
        roll_stiffness_front_fraction: float = 0.5,
        transfer_per_ay_front_kgm: float = 0.0,
        transfer_per_ay_rear_kgm: float = 0.0,
        spin_inertia_front_kgm2: float = 0.0,
        spin_inertia_rear_kgm2: float = 0.0,
        rolling_resistance_arm_m: float = 0.0,
        coupling_sprung_moment_kgm: float = 0.0,
        coupling_sprung_height_m: float = 0.0,
        coupling_sprung_ahead_m: float = 0.0,
        longitudinal_force_front_N: float = 0.0,
        longitudinal_force_rear_N: float = 0.0,
    ) -> "LinearModel":
        """A model from plain numbers (SI, per-tyre tyre values; see the class docstring).
        Camber thrust, roll steer and the gravity term default to 0 (docs/linear-model.md section 6, case A)."""
        return cls(
            mass_kg=float(mass_kg), yaw_inertia_kgm2=float(yaw_inertia_kgm2),
            roll_inertia_kgm2=float(roll_inertia_kgm2), lf_m=float(lf_m), lr_m=float(lr_m),
            track_front_m=float(track_front_m), track_rear_m=float(track_rear_m),
            cornering_stiffness_front=float(cornering_stiffness_front),
            cornering_stiffness_rear=float(cornering_stiffness_rear),
            camber_thrust_front=float(camber_thrust_front), camber_thrust_rear=float(camber_thrust_rear),
            roll_steer_front=float(roll_steer_front), roll_steer_rear=float(roll_steer_rear),
            lever_arm_front_m=float(lever_arm_front_m), lever_arm_rear_m=float(lever_arm_rear_m),
            roll_stiffness_Nm_per_rad=float(roll_stiffness_Nm_per_rad),
            roll_damping_Nms_per_rad=float(roll_damping_Nms_per_rad),
            gravity_roll_stiffness_Nm_per_rad=float(gravity_roll_stiffness_Nm_per_rad),
            wheel_radius_m=float(wheel_radius_m), speed_mps=float(speed_mps),
            roll_stiffness_front_fraction=float(roll_stiffness_front_fraction),
            transfer_per_ay_front_kgm=float(transfer_per_ay_front_kgm),
            transfer_per_ay_rear_kgm=float(transfer_per_ay_rear_kgm),
            spin_inertia_front_kgm2=float(spin_inertia_front_kgm2),
            spin_inertia_rear_kgm2=float(spin_inertia_rear_kgm2),
            rolling_resistance_arm_m=float(rolling_resistance_arm_m),
            coupling_sprung_moment_kgm=float(coupling_sprung_moment_kgm),
            coupling_sprung_height_m=float(coupling_sprung_height_m),
            coupling_sprung_ahead_m=float(coupling_sprung_ahead_m),
            longitudinal_force_front_N=float(longitudinal_force_front_N),
            longitudinal_force_rear_N=float(longitudinal_force_rear_N),
        )

    @classmethod
    def from_vehicle(
        cls,
        vehicle,
        speed_mps: float,
        *,
        cornering_stiffness_front: float | None = None,
        cornering_stiffness_rear: float | None = None,
        camber_thrust: bool = True,
        roll_steer: bool = True,
        gravity_roll: bool | None = None,
        roll_coupling: bool = True,
        rolling_resistance_yaw: bool = True,
        longitudinal_force_lateral: bool = True,
        inertial_coupling: bool | None = None,
        tyre=None,
    ) -> "LinearModel":
        """The linear model of ``vehicle`` at ``speed_mps``, linearised about straight
        running at static load.

        Parameters
        ----------
        vehicle
            A :class:`~evdiff.parameters.vehicle.Vehicle`.
        speed_mps
            Forward speed (> 0).
        cornering_stiffness_front, cornering_stiffness_rear
            Per-tyre cornering stiffness (N/rad, > 0) to use instead of the tyre's
            ``-Kyα`` at the static wheel load.
        camber_thrust
            Include camber thrust: ``Cphi_i = -Kyγ0(Fz_i) * camber_per_roll`` of the axle
            (the nonlinear model sets the ISO inclination ``gamma = camber_per_roll * phi``
            and ``dFy/dgamma = Kyγ0`` at zero slip). False sets Cphi = 0.
        roll_steer
            Include roll steer ``Cdelta = roll_steer_*_rad_per_rad``. False sets it to 0.
        gravity_roll
            Include the sprung weight's roll moment ``m_s g h_s phi`` in E_phi; None
            follows ``vehicle.suspension.gravity_roll_moment``.
        roll_coupling
            False removes every path by which roll acts back on the tyres: camber thrust
            and roll steer are set to 0 whatever ``camber_thrust``/``roll_steer`` say, so
            C_phi = D_phi = 0 and E_phi = -k (+ the gravity term if enabled). The roll
            equation is kept but driven one way (tyre forces -> roll), so beta and r are
            exactly those of the single-track (bicycle) model (docs/linear-model.md section 4);
            phi remains the roll the lateral forces produce.
        rolling_resistance_yaw
            Include the yaw moment of rolling resistance under lateral load transfer (E15a,
            docs/linear-model.md section 3). It is a path by which roll acts on yaw, so
            ``roll_coupling`` False turns it off too; False gives the paper's force system.
        longitudinal_force_lateral
            Include the lateral component Fx_i (s_i delta + Cdelta_i phi) of each tyre's
            straight-running longitudinal force (E15b, docs/linear-model.md section 2): on
            the steered fronts, the rolling-resistance drag (or, if they are driven, their
            share of the drive) turned by the steer. ``roll_coupling`` False turns it off too
            (the classic single-track model); False gives the paper's force system.
        inertial_coupling
            The inertial coupling of the rolling sprung mass to the lateral and yaw equations
            (docs/model.md E2c); None follows ``vehicle.chassis.roll_coupling``. It changes the
            dynamics (A, B) only, not the steady state; ``roll_coupling`` False turns it off
            too (the single-track model).
        tyre
            A tyre model with the :class:`~evdiff.tyre.MagicFormula` API
            (``cornering_stiffness(fz, gamma=0.0)``, ``camber_stiffness(fz)``) to use
            instead of ``vehicle.magic_formula()``. It is only consulted for the values
            not overridden.
        """
        # evdiff.models.vehicle holds the geometry helpers the nonlinear model uses; it is
        # imported here because it also pulls in the compiled tyre kernels.
        from evdiff.models.vehicle import (
            axle_transfer_per_ay, roll_lever_arms, sprung_height_above_roll_axis, static_loads,
            trim_torque_per_wheel,
        )

        c, s = vehicle.chassis, vehicle.suspension
        loads = static_loads(vehicle)  # wheels 1..4; symmetric: FL = FR, RR = RL
        fz_front, fz_rear = float(loads[0]), float(loads[2])

        use_camber = camber_thrust and roll_coupling
        use_roll_steer = roll_steer and roll_coupling
        need_tyre = cornering_stiffness_front is None or cornering_stiffness_rear is None or use_camber
        if need_tyre and tyre is None:
            tyre = vehicle.magic_formula()
        # the vehicle's inflation pressure, as the nonlinear model uses (None: the file's)
        at_pressure = {} if vehicle.tyre.pressure_Pa is None else {"pressure": vehicle.tyre.pressure_Pa}

        def cornering(override, fz, axle):
            if override is not None:
                if not (override > 0 and math.isfinite(override)):
                    raise EvdiffInputError(
                        f"cornering_stiffness_{axle} must be a positive number (N/rad per tyre), got {override!r}")
                return float(override)
            # E12: Calpha = -Kyα (ISO Kyα is negative), at the static load
            return -float(tyre.cornering_stiffness(fz, gamma=0.0, **at_pressure))

        cf = cornering(cornering_stiffness_front, fz_front, "front")
        cr = cornering(cornering_stiffness_rear, fz_rear, "rear")
        if use_camber:
            phif = -float(tyre.camber_stiffness(fz_front, **at_pressure)) * s.camber_per_roll_front_rad_per_rad
            phir = -float(tyre.camber_stiffness(fz_rear, **at_pressure)) * s.camber_per_roll_rear_rad_per_rad
        else:
            phif = phir = 0.0
        dlf = s.roll_steer_front_rad_per_rad if use_roll_steer else 0.0
        dlr = s.roll_steer_rear_rad_per_rad if use_roll_steer else 0.0
        grav = s.gravity_roll_moment if gravity_roll is None else gravity_roll
        grav_k = c.sprung_mass_kg * G * sprung_height_above_roll_axis(vehicle) if grav else 0.0
        h_f, h_r = roll_lever_arms(vehicle)
        k_f, k_r = axle_transfer_per_ay(vehicle)
        inertial = (c.roll_coupling == "inertial" if inertial_coupling is None else inertial_coupling) and roll_coupling
        h_s = sprung_height_above_roll_axis(vehicle)
        lr_s = (c.mass_kg * c.lr_m - c.unsprung_mass_front_kg * c.wheelbase_m) / c.sprung_mass_kg
        # E15b: each tyre's Fx in straight running, from its spin balance (E19, dw/dt = 0):
        # (drive torque of the trim - a N) / R, the trim sharing a m g over the driven wheels
        # (docs/model.md section 3.11); per axle, the mean of its two wheels
        fx_wheel = [0.0, 0.0, 0.0, 0.0]
        if longitudinal_force_lateral and roll_coupling:
            driven, t_trim = vehicle.powertrain.driven_wheels(), trim_torque_per_wheel(vehicle)
            arm, rw = vehicle.wheels.rolling_resistance_arm_m, vehicle.wheels.radius_m
            fx_wheel = [((t_trim if w in driven else 0.0) - arm * float(n)) / rw
                        for w, n in zip(("fl", "fr", "rr", "rl"), loads)]
        return cls.from_parameters(
            mass_kg=c.mass_kg, yaw_inertia_kgm2=c.yaw_inertia_kgm2, roll_inertia_kgm2=c.roll_inertia_kgm2,
            lf_m=c.lf_m, lr_m=c.lr_m, track_front_m=c.track_front_m, track_rear_m=c.track_rear_m,
            cornering_stiffness_front=cf, cornering_stiffness_rear=cr,
            camber_thrust_front=phif, camber_thrust_rear=phir,
            roll_steer_front=dlf, roll_steer_rear=dlr,
            lever_arm_front_m=h_f, lever_arm_rear_m=h_r,
            roll_stiffness_Nm_per_rad=s.roll_stiffness_Nm_per_rad,
            roll_damping_Nms_per_rad=s.roll_damping_Nms_per_rad,
            gravity_roll_stiffness_Nm_per_rad=grav_k,
            wheel_radius_m=vehicle.wheels.radius_m, speed_mps=speed_mps,
            roll_stiffness_front_fraction=s.roll_stiffness_front_fraction,
            transfer_per_ay_front_kgm=k_f, transfer_per_ay_rear_kgm=k_r,
            spin_inertia_front_kgm2=vehicle.wheels.spin_inertia_front_kgm2,
            spin_inertia_rear_kgm2=vehicle.wheels.spin_inertia_rear_kgm2,
            rolling_resistance_arm_m=(vehicle.wheels.rolling_resistance_arm_m
                                      if rolling_resistance_yaw and roll_coupling else 0.0),
            coupling_sprung_moment_kgm=c.sprung_mass_kg * h_s if inertial else 0.0,
            coupling_sprung_height_m=h_s if inertial else 0.0,
            coupling_sprung_ahead_m=lr_s - c.lr_m if inertial else 0.0,
            longitudinal_force_front_N=0.5 * (fx_wheel[0] + fx_wheel[1]),
            longitudinal_force_rear_N=0.5 * (fx_wheel[2] + fx_wheel[3]),
        )

    def with_speed(self, speed_mps: float) -> "LinearModel":
        """The same car at another forward speed (tyre values are speed-independent)."""
        return dataclasses.replace(self, speed_mps=float(speed_mps))

    # ------------------------------------------------------------------ coefficients
    @property
    def wheelbase_m(self) -> float:
        return self.lf_m + self.lr_m

    @cached_property
    def coefficients(self) -> dict[str, float]:
        """C_X, D_X, E_X for X in (r, p, beta, phi, delta): docs/linear-model.md section 3,
        general per-wheel sums over wheels FL, FR, RR, RL (zeta_i = 0, so C_p = D_p = 0)."""
        vx = self.speed_mps
        x = (self.lf_m, self.lf_m, -self.lr_m, -self.lr_m)
        steered = (1.0, 1.0, 0.0, 0.0)
        ca = (self.cornering_stiffness_front,) * 2 + (self.cornering_stiffness_rear,) * 2
        cphi = (self.camber_thrust_front,) * 2 + (self.camber_thrust_rear,) * 2
        cdel = (self.roll_steer_front,) * 2 + (self.roll_steer_rear,) * 2
        h = (self.lever_arm_front_m,) * 2 + (self.lever_arm_rear_m,) * 2
        fx = (self.longitudinal_force_front_N,) * 2 + (self.longitudinal_force_rear_N,) * 2
        zeta = (0.0,) * 4  # roll-rate slip lever (baseline: none)
        # dFy_i/dphi = Calpha_i Cdelta_i - Cphi_i (E12 with E13), plus Fx_i Cdelta_i: the
        # straight-running Fx turned by the roll steer (E15b)
        g = tuple(ca[i] * cdel[i] - cphi[i] + fx[i] * cdel[i] for i in range(4))
        # dFy_i/ddelta = s_i (Calpha_i + Fx_i): the tyre's force (E12) and the steered Fx (E15b)
        gd = tuple(steered[i] * (ca[i] + fx[i]) for i in range(4))
        k_eff = self.roll_stiffness_Nm_per_rad - self.gravity_roll_stiffness_Nm_per_rad
        w = range(4)
        # E15a: rolling resistance under lateral load transfer. The transfer moment of both
        # axles, T = k phi + c p + K ay + 2 (J_f + J_r) (vx/R) r with ay = sum Fy / m (E10c),
        # loads the outer wheels, whose extra resistance a dN / R gives the yaw moment -(a/R) T
        rr = self.rolling_resistance_arm_m / self.wheel_radius_m
        k_ay = (self.transfer_per_ay_front_kgm + self.transfer_per_ay_rear_kgm) / self.mass_kg
        gyro = 2.0 * (self.spin_inertia_front_kgm2 + self.spin_inertia_rear_kgm2) * vx / self.wheel_radius_m
        c_r = -sum(ca[i] * x[i] for i in w) / vx
        c_beta, c_phi = -sum(ca), sum(g)
        c_delta = sum(gd)
        out = {
            "C_r": -sum(ca[i] * x[i] for i in w) / vx,
            "C_p": -sum(ca[i] * zeta[i] for i in w) / vx,
            "C_beta": -sum(ca),
            "C_phi": sum(g),
            "C_delta": c_delta,
            "D_r": -sum(ca[i] * x[i] ** 2 for i in w) / vx,
            "D_p": -sum(ca[i] * x[i] * zeta[i] for i in w) / vx,
            "D_beta": -sum(ca[i] * x[i] for i in w),
            "D_phi": sum(x[i] * g[i] for i in w),
            "D_delta": sum(gd[i] * x[i] for i in w),
            "E_r": -sum(h[i] * ca[i] * x[i] for i in w) / vx,
            "E_p": -self.roll_damping_Nms_per_rad - sum(h[i] * ca[i] * zeta[i] for i in w) / vx,
            "E_beta": -sum(h[i] * ca[i] for i in w),
            "E_phi": sum(h[i] * g[i] for i in w) - k_eff,
            "E_delta": sum(h[i] * gd[i] for i in w),
        }
        out["D_r"] -= rr * (k_ay * c_r + gyro)
        out["D_p"] -= rr * (self.roll_damping_Nms_per_rad + k_ay * out["C_p"])
        out["D_beta"] -= rr * k_ay * c_beta
        out["D_phi"] -= rr * (self.roll_stiffness_Nm_per_rad + k_ay * c_phi)
        out["D_delta"] -= rr * k_ay * c_delta
        return out

    @cached_property
    def Z(self) -> tuple[float, float, float, float, float, float, float]:
        """(Z0, ..., Z6): Z0-Z2 of E18, Z3-Z4 of E32, Z5-Z6 of docs/linear-model.md section 4."""
        k = self.coefficients
        Cr, Cb, Cphi, Cd = k["C_r"], k["C_beta"], k["C_phi"], k["C_delta"]
        Dr, Db, Dphi, Dd = k["D_r"], k["D_beta"], k["D_phi"], k["D_delta"]
        Er, Eb, Ephi, Ed = k["E_r"], k["E_beta"], k["E_phi"], k["E_delta"]
        mv = self.mass_kg * self.speed_mps
        half_dr = 0.5 * self.track_rear_m
        # E18
        z0 = Eb * (Dphi * Cr - Dr * Cphi - mv * Dphi) + Ephi * (Dr * Cb - Db * Cr + mv * Db) + Er * (Db * Cphi - Dphi * Cb)
        z1 = Er * (Dphi * Cd - Dd * Cphi) + Ephi * (Dd * Cr - Dr * Cd - mv * Dd) + Ed * (Dr * Cphi - Dphi * Cr + mv * Dphi)
        z2 = half_dr * (Ephi * Cr - Er * Cphi - mv * Ephi)
        # E32
        z3 = Eb * (Dd * Cphi - Dphi * Cd) + Ephi * (Db * Cd - Dd * Cb) + Ed * (Dphi * Cb - Db * Cphi)
        z4 = half_dr * (Eb * Cphi - Ephi * Cb)
        # docs/linear-model.md section 4 (roll, not in the paper)
        z5 = Cd * (Dr * Eb - Db * Er) - Dd * ((Cr - mv) * Eb - Cb * Er) + Ed * ((Cr - mv) * Db - Cb * Dr)
        z6 = half_dr * (Er * Cb - Eb * Cr + mv * Eb)
        return (z0, z1, z2, z3, z4, z5, z6)

    # ------------------------------------------------------------------ steady-state gains
    @property
    def beta_per_delta(self) -> float:
        """Steady side slip per rad of steer, Z1/Z0 (E17)."""
        return self.Z[1] / self.Z[0]

    @property
    def beta_per_dFx(self) -> float:
        """Steady side slip per N of force difference (right - left), Z2/Z0 (E17)."""
        return self.Z[2] / self.Z[0]

    @property
    def yaw_rate_per_delta(self) -> float:
        """Steady yaw rate per rad of steer (1/s), Z3/Z0 (E31)."""
        return self.Z[3] / self.Z[0]

    @property
    def yaw_rate_per_dFx(self) -> float:
        """Steady yaw rate per N of force difference (rad/s/N), Z4/Z0 (E31)."""
        return self.Z[4] / self.Z[0]

    @property
    def roll_per_delta(self) -> float:
        """Steady roll per rad of steer, Z5/Z0 (docs/linear-model.md section 4)."""
        return self.Z[5] / self.Z[0]

    @property
    def roll_per_dFx(self) -> float:
        """Steady roll per N of force difference (rad/N), Z6/Z0 (docs/linear-model.md section 4)."""
        return self.Z[6] / self.Z[0]

    @property
    def dT_star_per_delta(self) -> float:
        """Torque difference for zero steady side slip per rad of steer (N m/rad),
        dT* = -Z1 R / Z2 (E24, with dT = R dFx of E21)."""
        return -self.Z[1] * self.wheel_radius_m / self.Z[2]

    @property
    def side_slip_gain(self) -> float:
        """The paper's scheduled side-slip gain Z0 R / Z2 (N m per rad of beta), without the
        1/ts (E25-E30): the inverse of the static plant gain d(beta)/d(dT). Negative for
        a normal car (Z0 < 0 < Z2): more right-wheel torque lowers beta."""
        return self.Z[0] * self.wheel_radius_m / self.Z[2]

    @property
    def neutral_yaw_rate_per_delta(self) -> float:
        """Neutral-steer yaw rate per rad of steer, vx / l (1/s): the reference r* of E34-E36."""
        return self.speed_mps / self.wheelbase_m

    @property
    def understeer_gradient(self) -> float:
        """K_us in rad per (m/s^2), from the steady state: delta/ay - l/vx^2 with
        ay = vx r, i.e. 1/(vx r_per_delta) - l/vx^2. > 0 understeer."""
        vx = self.speed_mps
        return 1.0 / (vx * self.yaw_rate_per_delta) - self.wheelbase_m / vx**2

    def load_transfer(self, r: float, phi: float, ay: float) -> tuple[float, float]:
        """(dN_f, dN_r): the lateral load transfer of each axle (N, the right wheel gains it,
        E10c) at yaw rate ``r``, roll ``phi`` and lateral acceleration ``ay``, without roll
        rate (steady state: the dampers pass nothing)."""
        vx, rw = self.speed_mps, self.wheel_radius_m
        k_f = self.roll_stiffness_Nm_per_rad * self.roll_stiffness_front_fraction
        k_r = self.roll_stiffness_Nm_per_rad - k_f
        gyro_f = 2.0 * self.spin_inertia_front_kgm2 * vx / rw * r
        gyro_r = 2.0 * self.spin_inertia_rear_kgm2 * vx / rw * r
        t_f = k_f * phi + self.transfer_per_ay_front_kgm * ay + gyro_f
        t_r = k_r * phi + self.transfer_per_ay_rear_kgm * ay + gyro_r
        return t_f / self.track_front_m, t_r / self.track_rear_m

    @property
    def load_transfer_per_delta(self) -> tuple[float, float]:
        """Steady lateral load transfer (dN_f, dN_r) per rad of steer (N/rad), with
        ay = vx r (steady state)."""
        r, phi = self.yaw_rate_per_delta, self.roll_per_delta
        return self.load_transfer(r, phi, self.speed_mps * r)

    def steady_state(self, delta: float, dFx: float = 0.0) -> dict[str, float]:
        """The steady side slip, yaw rate and roll for constant steer ``delta`` (rad) and
        force difference ``dFx`` (N, right - left), solving the 3x3 system E16 with numpy
        (docs/linear-model.md section 4; the Z formulas give the same to rounding). Keyed by
        the state names of :data:`STATE_NAMES`: ``side_slip_rad``, ``yaw_rate_radps``,
        ``roll_rad`` (in steady state the roll rate is 0)."""
        k = self.coefficients
        mv = self.mass_kg * self.speed_mps
        a = np.array([
            [k["C_r"] - mv, k["C_beta"], k["C_phi"]],
            [k["D_r"], k["D_beta"], k["D_phi"]],
            [k["E_r"], k["E_beta"], k["E_phi"]],
        ])
        b = -np.array([
            k["C_delta"] * delta,
            k["D_delta"] * delta + 0.5 * self.track_rear_m * dFx,
            k["E_delta"] * delta,
        ])
        r, beta, phi = np.linalg.solve(a, b)
        return {"side_slip_rad": float(beta), "yaw_rate_radps": float(r), "roll_rad": float(phi)}

    # ------------------------------------------------------------------ dynamics
    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) of docs/linear-model.md section 5 (E14, E15 with p = dphi/dt).

        x = [beta, r, phi, p], u = [delta, dFx], y = [beta, r, phi, ay] with
        ay = (C_beta beta + C_r r + C_phi phi + C_p p + C_delta delta) / m (m/s^2).
        """
        k = self.coefficients
        m, vx = self.mass_kg, self.speed_mps
        mv = m * vx
        iz, ix = self.yaw_inertia_kgm2, self.roll_inertia_kgm2
        sh = self.coupling_sprung_moment_kgm
        if sh == 0.0:  # uncoupled (the paper's E14, E15)
            a = np.array([
                [k["C_beta"] / mv, (k["C_r"] - mv) / mv, k["C_phi"] / mv, k["C_p"] / mv],
                [k["D_beta"] / iz, k["D_r"] / iz, k["D_phi"] / iz, k["D_p"] / iz],
                [0.0, 0.0, 0.0, 1.0],
                [k["E_beta"] / ix, k["E_r"] / ix, k["E_phi"] / ix, k["E_p"] / ix],
            ])
            b = np.array([
                [k["C_delta"] / mv, 0.0],
                [k["D_delta"] / iz, 0.5 * self.track_rear_m / iz],
                [0.0, 0.0],
                [k["E_delta"] / ix, 0.0],
            ])
        else:  # E2c linearised about straight running: M dx/dt = F x + G u
            xs = self.coupling_sprung_ahead_m
            mass = np.array([
                [mv, 0.0, 0.0, -sh],
                [0.0, iz, 0.0, -xs * sh],
                [0.0, 0.0, 1.0, 0.0],
                [-sh * vx, -xs * sh, 0.0, ix + sh * self.coupling_sprung_height_m],
            ])
            # the roll row: no tyre force has a lever about the roll axis; the sprung mass's
            # inertia (m_s h_s (dvy/dt + r vx), moved across) does it
            k_eff = self.roll_stiffness_Nm_per_rad - self.gravity_roll_stiffness_Nm_per_rad
            f = np.array([
                [k["C_beta"], k["C_r"] - mv, k["C_phi"], k["C_p"]],
                [k["D_beta"], k["D_r"], k["D_phi"], k["D_p"]],
                [0.0, 0.0, 0.0, 1.0],
                [0.0, sh * vx, -k_eff, -self.roll_damping_Nms_per_rad],
            ])
            g = np.array([
                [k["C_delta"], 0.0],
                [k["D_delta"], 0.5 * self.track_rear_m],
                [0.0, 0.0],
                [0.0, 0.0],
            ])
            a, b = np.linalg.solve(mass, f), np.linalg.solve(mass, g)
        c = np.zeros((4, 4))
        c[:3, :3] = np.eye(3)
        c[3] = [k["C_beta"] / m, k["C_r"] / m, k["C_phi"] / m, k["C_p"] / m]
        d = np.zeros((4, 2))
        d[3, 0] = k["C_delta"] / m
        return a, b, c, d

    def to_control(self):
        """The model as a python-control ``StateSpace`` (``control.ss``), with named signals.

        states  ``side_slip_rad``, ``yaw_rate_radps``, ``roll_rad``, ``roll_rate_radps``
        (x = [beta, r, phi, p] of :meth:`state_space`);
        inputs  ``steer_rad`` (delta) and ``torque_difference_Nm`` (dT = T_R - T_L at the
        wheels, rear track): the dFx column of B divided by R, since dT = R dFx (E21);
        outputs ``side_slip_rad``, ``yaw_rate_radps``, ``roll_rad`` and
        ``lateral_acceleration_mps2`` (ay, the C and D of :meth:`state_space`).

        Its DC gain is the steady state (E17, E31): beta_per_delta, beta_per_dFx / R, ...;
        its poles are :attr:`eigenvalues`. python-control is imported here, so the
        simulator does not pay for it.
        """
        import control

        a, b, c, d = self.state_space()
        b = b.copy()
        b[:, 1] /= self.wheel_radius_m  # per N m of dT instead of per N of dFx
        d = d.copy()
        d[:, 1] /= self.wheel_radius_m
        return control.ss(a, b, c, d, states=list(STATE_NAMES), inputs=["steer_rad", "torque_difference_Nm"],
                          outputs=list(OUTPUT_NAMES), name=f"linear_model_{self.speed_mps:g}_mps".replace(".", "p"))

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A (complex, 1/s)."""
        return np.linalg.eigvals(self.state_space()[0]).astype(complex)

    def summary(self) -> dict[str, float]:
        """Every scalar result, by name (one row of :func:`speed_sweep`)."""
        row = {
            "speed_mps": self.speed_mps,
            "beta_per_delta": self.beta_per_delta,
            "yaw_rate_per_delta": self.yaw_rate_per_delta,
            "roll_per_delta": self.roll_per_delta,
            "beta_per_dFx": self.beta_per_dFx,
            "yaw_rate_per_dFx": self.yaw_rate_per_dFx,
            "roll_per_dFx": self.roll_per_dFx,
            "dT_star_per_delta": self.dT_star_per_delta,
            "side_slip_gain": self.side_slip_gain,
            "neutral_yaw_rate_per_delta": self.neutral_yaw_rate_per_delta,
            "understeer_gradient": self.understeer_gradient,
            "max_real_eigenvalue": float(np.max(self.eigenvalues.real)),
        }
        row.update({f"Z{i}": z for i, z in enumerate(self.Z)})
        return row


def speed_sweep(vehicle, speeds, **options):
    """A pandas DataFrame, one row per speed of :meth:`LinearModel.summary` for ``vehicle``;
    ``options`` go to :meth:`LinearModel.from_vehicle`."""
    import pandas as pd  # here, not at the top: the simulator needs this module, not pandas (~0.5 s to import)

    speeds = [float(v) for v in np.atleast_1d(np.asarray(speeds, dtype=float))]
    if not speeds:
        raise EvdiffInputError("speed sweep: no speeds given")
    base = LinearModel.from_vehicle(vehicle, speeds[0], **options)
    return pd.DataFrame([base.with_speed(v).summary() for v in speeds])


def gain_schedule(vehicle, speeds=None, **options) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Speed schedule of the side-slip controller: (speeds, Z0 R/Z2, dT*/delta) as float64
    arrays (m/s, N m per rad of beta, N m per rad of steer; E24, E25-E30). Default grid:
    3 to 45 m/s every 0.5 m/s. ``options`` go to :meth:`LinearModel.from_vehicle`."""
    v = DEFAULT_SCHEDULE_SPEEDS.copy() if speeds is None else np.asarray(speeds, dtype=np.float64).ravel()
    if v.size == 0:
        raise EvdiffInputError("gain schedule: no speeds given")
    base = LinearModel.from_vehicle(vehicle, float(v[0]), **options)
    models = [base.with_speed(float(s)) for s in v]
    gain = np.array([lm.side_slip_gain for lm in models], dtype=np.float64)
    ff = np.array([lm.dT_star_per_delta for lm in models], dtype=np.float64)
    return v.astype(np.float64), gain, ff
