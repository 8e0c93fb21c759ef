"""The :class:`MagicFormula` tyre: a ``.tir`` file, optional overrides, and vectorised
access to the scalar kernels of :mod:`evdiff.tyre.mf61`.

The physics is written once, in the scalar kernels. The array methods here broadcast
their inputs, flatten them and run an ``njit`` loop that calls those same kernels, so an
array call and a loop of scalar calls give identical numbers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from evdiff._jit import njit
from evdiff.errors import EvdiffInputError
from evdiff.tyre.coefficients import (
    I_FNOMIN,
    I_INFLPRES,
    I_LONGVL,
    I_UNLOADED_RADIUS,
    NAMES,
    pack,
    unpack,
)
from evdiff.tyre.mf61 import (
    mf_camber_stiffness,
    mf_cornering_stiffness,
    mf_effective_radius,
    mf_fx_fy_mz,
    mf_peak_friction,
    mf_slip_stiffness,
)
from evdiff.tyre.tir import read_tir

__all__ = ["MagicFormula", "SCALING_FACTORS", "DIVISOR_FACTORS"]

_NAME_SET = frozenset(NAMES)

SCALING_FACTORS: tuple[str, ...] = NAMES[: NAMES.index("FNOMIN")]
"""The MF 6.1 scaling factors the evaluator reads (docs/tyre.md section 1): the L-names that
head :data:`~evdiff.tyre.coefficients.NAMES` (``LONGVL``, a speed, is not one)."""

DIVISOR_FACTORS = ("LFZO", "LMUX", "LMUY")
"""Scaling factors the kernels divide by, so they must be > 0: LFZO through the scaled
nominal load Fz0' = LFZO FNOMIN (4.E2a), LMUX and LMUY through the peak forces D = mu Fz
in the stiffness factors B = K / (C D) (4.E16, 4.E26). Every other factor may be 0."""


# --- vectorised loops over the scalar kernels --------------------------------------------


@njit
def _loop_fx_fy_mz(p, fz, kappa, alpha, gamma, vx, pressure, side, mu, fx, fy, mz):
    for i in range(fz.size):
        fx[i], fy[i], mz[i] = mf_fx_fy_mz(
            p, fz[i], kappa[i], alpha[i], gamma[i], vx[i], pressure[i], side[i], mu[i]
        )


@njit
def _loop_slip_stiffness(p, fz, pressure, out):
    for i in range(fz.size):
        out[i] = mf_slip_stiffness(p, fz[i], pressure[i])


@njit
def _loop_cornering_stiffness(p, fz, gamma, pressure, out):
    for i in range(fz.size):
        out[i] = mf_cornering_stiffness(p, fz[i], gamma[i], pressure[i])


@njit
def _loop_camber_stiffness(p, fz, pressure, out):
    for i in range(fz.size):
        out[i] = mf_camber_stiffness(p, fz[i], pressure[i])


@njit
def _loop_peak_friction(p, fz, gamma, pressure, vs, mux, muy):
    for i in range(fz.size):
        mux[i], muy[i] = mf_peak_friction(p, fz[i], gamma[i], pressure[i], vs[i])


@njit
def _loop_effective_radius(p, fz, omega, out):
    for i in range(fz.size):
        out[i] = mf_effective_radius(p, fz[i], omega[i])


def _flat(*args):
    """Broadcast ``args`` as float64; return (shape, is_scalar, flat contiguous arrays)."""
    arrays = [np.asarray(a, dtype=np.float64) for a in args]
    scalar = all(a.ndim == 0 for a in arrays)
    b = np.broadcast_arrays(*arrays)
    shape = b[0].shape
    return shape, scalar, [np.ascontiguousarray(x).ravel() for x in b]


def _shape_out(value: np.ndarray, shape, scalar):
    return float(value[0]) if scalar else value.reshape(shape)


class MagicFormula:
    """A Magic Formula 6.1/6.2 tyre (docs/tyre.md sections 1-6).

    Build one with :meth:`from_tir`. All inputs are SI, ISO-W axes, angles in radians.

    Parameters
    ----------
    coefficients : mapping of str to float
        Values for the names of :data:`evdiff.tyre.coefficients.NAMES` (missing ones take
        the MF defaults; FNOMIN, UNLOADED_RADIUS, NOMPRES and INFLPRES are required).
    source : path, optional
        The ``.tir`` file the coefficients came from.
    tyre_side : {'left', 'right'}
        Side of the car the tyre was measured on (TYRESIDE).

    Attributes
    ----------
    params : numpy.ndarray
        The packed coefficients the kernels read (what the vehicle model passes to
        :func:`evdiff.tyre.mf61.mf_fx_fy`). Treat it as read-only; use
        :meth:`with_scaling` for a changed tyre.
    """

    def __init__(self, coefficients, source=None, tyre_side: str = "left"):
        values = {str(k).upper(): float(v) for k, v in dict(coefficients).items()}
        unknown = sorted(set(values) - _NAME_SET)
        if unknown:
            raise EvdiffInputError(_unknown_message(unknown, source))
        _validate(values, source)
        try:
            self._params = pack(values)
        except KeyError as exc:
            raise EvdiffInputError(f"{source or 'tyre'}: {exc.args[0]}") from None
        side = str(tyre_side).strip().lower()
        if side not in ("left", "right"):
            raise EvdiffInputError(f"tyre_side must be 'left' or 'right', not {tyre_side!r}")
        self._source = Path(source) if source is not None else None
        self._side = side

    # --- construction ---

    @classmethod
    def from_tir(cls, path, **overrides) -> MagicFormula:
        """Read the ``.tir`` file at ``path``.

        Parameters
        ----------
        path : str or pathlib.Path
            The file: absolute, or relative to the working directory. Finding a tyre by
            name is the caller's business; this layer reads the file it is handed.
        **overrides : float
            Replace any coefficient or scaling factor, e.g. ``LMUX=0.6, LMUY=0.6`` for a
            road with 60 % of the test-rig grip (case-insensitive names).

        Raises
        ------
        TirError
            If the file does not exist, cannot be read or is invalid (naming the file).
        EvdiffInputError
            If an override names no coefficient or has a non-physical value.
        """
        tir = read_tir(path)
        values = tir.coefficients()
        _apply_overrides(values, overrides, tir.path)
        return cls(values, source=tir.path, tyre_side=tir.tyre_side)

    def with_scaling(self, **overrides) -> MagicFormula:
        """A copy of this tyre with some coefficients or scaling factors replaced."""
        values = unpack(self._params)
        _apply_overrides(values, overrides, self._source)
        return MagicFormula(values, source=self._source, tyre_side=self._side)

    # --- properties ---

    @property
    def params(self) -> np.ndarray:
        """Packed float64 coefficient array for the kernels."""
        return self._params

    @property
    def source(self) -> Path | None:
        """Path of the ``.tir`` file, if the tyre came from one."""
        return self._source

    @property
    def tyre_side(self) -> str:
        """``'left'`` or ``'right'``: where the tyre was measured (TYRESIDE)."""
        return self._side

    @property
    def nominal_load(self) -> float:
        """FNOMIN, N."""
        return float(self._params[I_FNOMIN])

    @property
    def unloaded_radius(self) -> float:
        """UNLOADED_RADIUS (R0), m."""
        return float(self._params[I_UNLOADED_RADIUS])

    @property
    def inflation_pressure(self) -> float:
        """INFLPRES, Pa (the default pressure of every evaluation)."""
        return float(self._params[I_INFLPRES])

    def coefficient(self, name: str) -> float:
        """Current value of one coefficient (case-insensitive name)."""
        key = name.upper()
        if key not in _NAME_SET:
            raise EvdiffInputError(_unknown_message([key], self._source))
        return float(self._params[NAMES.index(key)])

    def __repr__(self) -> str:
        src = self._source.name if self._source is not None else "<coefficients>"
        return f"MagicFormula({src!r}, FNOMIN={self.nominal_load:g} N, side={self._side!r})"

    # --- evaluation ---

    def _pressure(self, pressure):
        return self.inflation_pressure if pressure is None else pressure

    def steady_state(self, fz, kappa, alpha, gamma=0.0, vx=15.0, pressure=None, side=+1, mu=1.0):
        """Steady-state combined-slip forces and aligning moment.

        Parameters
        ----------
        fz : float or array_like
            Vertical load, N.
        kappa : float or array_like
            Longitudinal slip, -.
        alpha : float or array_like
            Slip angle, rad (ISO: positive alpha gives negative Fy).
        gamma : float or array_like, default 0
            Inclination angle, rad.
        vx : float or array_like, default 15
            Forward speed, m/s.
        pressure : float or array_like, optional
            Inflation pressure, Pa; default INFLPRES of the file.
        side : {+1, -1} or array_like, default +1
            +1 as measured, -1 mirrored (tyre mounted on the other side).
        mu : float or array_like, default 1
            Road-friction factor at the contact (finite, > 0): multiplies LMUX* and
            LMUY* (docs/tyre.md section 1); 1 is the road this tyre's scaling describes.

        Returns
        -------
        (fx, fy, mz)
            N, N, N m: floats for scalar inputs, else arrays of the broadcast shape.

        Raises
        ------
        EvdiffInputError
            If ``mu`` is not finite and > 0.
        """
        shape, scalar, (fz_, k_, a_, g_, v_, p_, s_, mu_) = _flat(
            fz, kappa, alpha, gamma, vx, self._pressure(pressure), side, mu
        )
        # mu = 0 would divide by zero in the trail (Bt = LKY / LMUY*); a NaN would pass silently
        bad = ~(np.isfinite(mu_) & (mu_ > 0.0))
        if bad.any():
            raise EvdiffInputError(f"mu (road-friction factor) must be finite and > 0, got {float(mu_[bad][0])!r}")
        fx = np.empty(fz_.size)
        fy = np.empty(fz_.size)
        mz = np.empty(fz_.size)
        _loop_fx_fy_mz(self._params, fz_, k_, a_, g_, v_, p_, s_, mu_, fx, fy, mz)
        return (
            _shape_out(fx, shape, scalar),
            _shape_out(fy, shape, scalar),
            _shape_out(mz, shape, scalar),
        )

    def slip_stiffness(self, fz, pressure=None):
        """Longitudinal slip stiffness Kxk, N per unit slip (4.E15)."""
        shape, scalar, (fz_, p_) = _flat(fz, self._pressure(pressure))
        out = np.empty(fz_.size)
        _loop_slip_stiffness(self._params, fz_, p_, out)
        return _shape_out(out, shape, scalar)

    def cornering_stiffness(self, fz, gamma=0.0, pressure=None):
        """Cornering stiffness Kya, N/rad, ISO sign (negative) (4.E25)."""
        shape, scalar, (fz_, g_, p_) = _flat(fz, gamma, self._pressure(pressure))
        out = np.empty(fz_.size)
        _loop_cornering_stiffness(self._params, fz_, g_, p_, out)
        return _shape_out(out, shape, scalar)

    def camber_stiffness(self, fz, pressure=None):
        """Camber stiffness Kyg0, N/rad (4.E30)."""
        shape, scalar, (fz_, p_) = _flat(fz, self._pressure(pressure))
        out = np.empty(fz_.size)
        _loop_camber_stiffness(self._params, fz_, p_, out)
        return _shape_out(out, shape, scalar)

    def peak_friction(self, fz, gamma=0.0, pressure=None, slip_speed=0.0):
        """Peak friction coefficients (mu_x, mu_y) (4.E13, 4.E23).

        ``slip_speed`` (m/s) only matters for files with LMUV != 0 (4.E7).
        """
        shape, scalar, (fz_, g_, p_, v_) = _flat(fz, gamma, self._pressure(pressure), slip_speed)
        mux = np.empty(fz_.size)
        muy = np.empty(fz_.size)
        _loop_peak_friction(self._params, fz_, g_, p_, v_, mux, muy)
        return _shape_out(mux, shape, scalar), _shape_out(muy, shape, scalar)

    def effective_radius(self, fz, omega=0.0):
        """Effective rolling radius Re, m (docs/tyre.md section 6)."""
        shape, scalar, (fz_, w_) = _flat(fz, omega)
        out = np.empty(fz_.size)
        _loop_effective_radius(self._params, fz_, w_, out)
        return _shape_out(out, shape, scalar)

    # --- plot ---

    def plot(self, path, loads=None):
        """Draw pure-slip Fx(kappa) and Fy(alpha) curves at several loads into a PNG.

        Parameters
        ----------
        path : str or pathlib.Path
            Output PNG file.
        loads : sequence of float, optional
            Vertical loads, N; default 0.5, 1.0 and 1.5 x FNOMIN.

        Returns
        -------
        pathlib.Path
            The file written.
        """
        # Figure + Agg canvas directly: no pyplot, so no global backend state is touched.
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        if loads is None:
            loads = [f * self.nominal_load for f in (0.5, 1.0, 1.5)]
        vx = max(float(self._params[I_LONGVL]), 15.0)
        kappa = np.linspace(-0.5, 0.5, 401)
        alpha_deg = np.linspace(-15.0, 15.0, 401)
        alpha = np.radians(alpha_deg)

        fig = Figure(figsize=(10.0, 4.2), layout="constrained")
        FigureCanvasAgg(fig)
        ax_x, ax_y = fig.subplots(1, 2)
        for fz in loads:
            fx, _, _ = self.steady_state(fz, kappa, 0.0, vx=vx)
            _, fy, _ = self.steady_state(fz, 0.0, alpha, vx=vx)
            label = f"Fz = {fz:.0f} N"
            ax_x.plot(kappa, fx, label=label)
            ax_y.plot(alpha_deg, fy, label=label)
        ax_x.set_xlabel("longitudinal slip κ (-)")
        ax_x.set_ylabel("Fx (N)")
        ax_x.set_title("Pure longitudinal slip (α = 0)")
        ax_y.set_xlabel("slip angle α (deg)")
        ax_y.set_ylabel("Fy (N)")
        ax_y.set_title("Pure lateral slip (κ = 0), ISO signs")
        for ax in (ax_x, ax_y):
            ax.grid(True, alpha=0.3)
            ax.axhline(0.0, color="k", lw=0.5)
            ax.axvline(0.0, color="k", lw=0.5)
            ax.legend()
        name = self._source.name if self._source is not None else "Magic Formula tyre"
        fig.suptitle(f"{name} (γ = 0, Vx = {vx:g} m/s, p = {self.inflation_pressure / 1e3:g} kPa)")
        out = Path(path)
        fig.savefig(out, dpi=110)
        return out


# --- validation ------------------------------------------------------------------------------


def _unknown_message(names, source) -> str:
    where = f"{source}: " if source is not None else ""
    listed = ", ".join(names)
    return (
        f"{where}unknown tyre coefficient(s) {listed}; the evaluator uses the scaling factors "
        f"LFZO, LMUX, LMUY, LKX, LKY, ... and the MF 6.1 coefficients of "
        f"evdiff.tyre.coefficients.NAMES"
    )


def _apply_overrides(values: dict, overrides: dict, source) -> None:
    unknown = sorted(k.upper() for k in overrides if k.upper() not in _NAME_SET)
    if unknown:
        raise EvdiffInputError(_unknown_message(unknown, source))
    for key, value in overrides.items():
        try:
            values[key.upper()] = float(value)
        except (TypeError, ValueError):
            raise EvdiffInputError(
                f"{source or 'tyre'}: {key.upper()} = {value!r} is not a number"
            ) from None


def _validate(values: dict, source) -> None:
    """Refuse values that would make the kernels divide by zero or lose meaning."""
    where = f"{source}: " if source is not None else ""
    for name in ("FNOMIN", "UNLOADED_RADIUS", "NOMPRES", "LONGVL", *DIVISOR_FACTORS):
        if name in values and not values[name] > 0.0:
            raise EvdiffInputError(f"{where}{name} = {values[name]:g} must be > 0")
    for name in ("VXLOW", "LMUV"):
        if name in values and not values[name] >= 0.0:
            raise EvdiffInputError(f"{where}{name} = {values[name]:g} must be >= 0")
    for name, value in values.items():
        if not np.isfinite(value):
            raise EvdiffInputError(f"{where}{name} = {value!r} is not a finite number")
