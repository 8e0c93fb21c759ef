"""Magic Formula 6.1/6.2 steady-state tyre forces: scalar numba kernels.

Steady state only: the forces follow the slips of the call without lag. The vehicle model
calls these kernels with the kinematic slips of each instant (docs/model.md section 3.3), so
its lateral force has none of the sigma / |vx| lag of a relaxation length (about 24 ms at
15 m/s for a 0.36 m one); the relaxation coefficients (PTX*, PTY*) of a .tir are not used,
and the shipped FSAE file has none (docs/tyre.md section 7).

Everything here is plain scalar code over :mod:`math`, compiled by :func:`evdiff._jit.njit`
(and run as ordinary Python under ``NUMBA_DISABLE_JIT=1``, with the same results). The
coefficients come in one packed float64 array ``p`` (:func:`evdiff.tyre.coefficients.pack`);
``p[I_NAME]`` with the module-level ``I_`` constants compiles to a load at a fixed offset.

Equations are those of ``docs/tyre.md`` (Pacejka 2012 eqs. 4.E.., Besselink et al. 2010 eqs.
A..); each line carries its number. Conventions:

* ISO-W axes, SI units: forces in N, moments in N m, angles in rad, pressure in Pa.
* TNO style: ``alpha* = alpha``, ``gamma* = gamma`` (4.E3/4.E4 not used), turn slip off
  (every zeta = 1), ``A_mu = 1`` so ``LMUX' = LMUX*`` (4.E8).
* Every small epsilon (1e-6, as MFeval) is added with the sign of the quantity it protects,
  sign(0) taken as +1, only to keep 0/0 finite.
* Curvature factors E are clipped to <= 1.
* ``side = -1`` mirrors a tyre measured on the other side of the car (docs/tyre.md section 10):
  the equations are evaluated at ``(-alpha, -gamma)`` and Fy, Mz are negated; Fx is not.
* ``fz <= 0`` gives zero force (the tyre is off the ground).
* ``mu`` (trailing argument of :func:`mf_fx_fy`, :func:`mf_fx_fy_mz`, default 1.0) is the
  road-friction factor at the contact: it multiplies LMUX* and LMUY* after the slip-speed
  decay of 4.E7, so it can differ from wheel to wheel and change along the path, while
  the coefficients ``p`` stay those of the tyre.

Low speed (``|vx| < VXLOW``): as MF-Tyre/MFeval, the horizontal and vertical shifts (SHx,
SVx, SHy, SVy, SVyk) and the aligning-moment terms t and Mzr are multiplied by
``0.5 (1 - cos(pi |vx| / VXLOW))``, which goes smoothly from 1 at VXLOW to 0 at standstill,
so a free-rolling wheel at rest makes no force. Unlike MFeval's steady-state mode the
kernels do *not* scale kappa and alpha themselves: the caller owns the slip definition
(the vehicle model uses kinematic slip with its denominator floored at 0.5 m/s, see
docs/tyre.md section 7). With MFeval's reduction
applied to the inputs by the caller, the MFeval low-speed reference row is reproduced.

Reverse driving: MFeval flips the sign of Fx0 for ``vx < 0``. With the slip definition of
docs/tyre.md section 10, ``kappa = (Re Omega - Vcx)/|Vcx|``, the sign of Fx already follows
kappa in reverse, so the kernels do not flip (a flip would push a car at rest, vx = -1e-6 and
driven wheels, backwards). The pneumatic trail keeps its ``cos alpha'`` = Vcx/Vc factor and
the residual torque its ``sgn(Vcx)``, as in MFeval.
"""

from __future__ import annotations

import math

from evdiff._jit import njit
from evdiff.tyre.coefficients import (
    I_BREFF,
    I_DREFF,
    I_FNOMIN,
    I_FREFF,
    I_INFLPRES,
    I_LCX,
    I_LCY,
    I_LEX,
    I_LEY,
    I_LFZO,
    I_LHX,
    I_LHY,
    I_LKX,
    I_LKY,
    I_LKYC,
    I_LKZC,
    I_LMUV,
    I_LMUX,
    I_LMUY,
    I_LONGVL,
    I_LRES,
    I_LS,
    I_LTR,
    I_LVX,
    I_LVY,
    I_LVYKA,
    I_LXAL,
    I_LYKA,
    I_NOMPRES,
    I_PCX1,
    I_PCY1,
    I_PDX1,
    I_PDX2,
    I_PDX3,
    I_PDY1,
    I_PDY2,
    I_PDY3,
    I_PEX1,
    I_PEX2,
    I_PEX3,
    I_PEX4,
    I_PEY1,
    I_PEY2,
    I_PEY3,
    I_PEY4,
    I_PEY5,
    I_PFZ1,
    I_PHX1,
    I_PHX2,
    I_PHY1,
    I_PHY2,
    I_PKX1,
    I_PKX2,
    I_PKX3,
    I_PKY1,
    I_PKY2,
    I_PKY3,
    I_PKY4,
    I_PKY5,
    I_PKY6,
    I_PKY7,
    I_PPX1,
    I_PPX2,
    I_PPX3,
    I_PPX4,
    I_PPY1,
    I_PPY2,
    I_PPY3,
    I_PPY4,
    I_PPY5,
    I_PPZ1,
    I_PPZ2,
    I_PVX1,
    I_PVX2,
    I_PVY1,
    I_PVY2,
    I_PVY3,
    I_PVY4,
    I_Q_RE0,
    I_Q_V1,
    I_QBZ1,
    I_QBZ2,
    I_QBZ3,
    I_QBZ4,
    I_QBZ5,
    I_QBZ9,
    I_QBZ10,
    I_QCZ1,
    I_QDZ1,
    I_QDZ2,
    I_QDZ3,
    I_QDZ4,
    I_QDZ6,
    I_QDZ7,
    I_QDZ8,
    I_QDZ9,
    I_QDZ10,
    I_QDZ11,
    I_QEZ1,
    I_QEZ2,
    I_QEZ3,
    I_QEZ4,
    I_QEZ5,
    I_QHZ1,
    I_QHZ2,
    I_QHZ3,
    I_QHZ4,
    I_RBX1,
    I_RBX2,
    I_RBX3,
    I_RBY1,
    I_RBY2,
    I_RBY3,
    I_RBY4,
    I_RCX1,
    I_RCY1,
    I_REX1,
    I_REX2,
    I_REY1,
    I_REY2,
    I_RHX1,
    I_RHY1,
    I_RHY2,
    I_RVY1,
    I_RVY2,
    I_RVY3,
    I_RVY4,
    I_RVY5,
    I_RVY6,
    I_SSZ1,
    I_SSZ2,
    I_SSZ3,
    I_SSZ4,
    I_UNLOADED_RADIUS,
    I_VERTICAL_STIFFNESS,
    I_VXLOW,
)

__all__ = [
    "mf_fx_fy",
    "mf_fx_fy_mz",
    "mf_slip_stiffness",
    "mf_cornering_stiffness",
    "mf_camber_stiffness",
    "mf_peak_friction",
    "mf_effective_radius",
]

# Singularity guards (MFeval's epsilon, 4.E6a); added with the sign of what they protect.
EPS_X = 1e-6  # Bx denominator
EPS_Y = 1e-6  # By denominator
EPS_K = 1e-6  # Kya in SHy, SHf and the equivalent slip angles
EPS_V = 1e-6  # Vc in cos(alpha')

_TWO_OVER_PI = 2.0 / math.pi


# --- small helpers --------------------------------------------------------------------


@njit(inline="always")
def _sgn_eps(x):
    """Sign for epsilon guards: +1 for x >= 0 (sign(0) = +1, docs/tyre.md section 1)."""
    return 1.0 if x >= 0.0 else -1.0


@njit(inline="always")
def _sgn(x):
    """Plain sign with sign(0) = 0 (used where MFeval uses MATLAB's sign)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@njit(inline="always")
def _curved(bx, e):
    """The Magic Formula's inner argument ``B x - E (B x - atan(B x))`` (section 0).

    With E = 0 the atan is skipped: ``bx - 0*(...)`` is exactly ``bx``.
    """
    if e == 0.0:
        return bx
    return bx - e * (bx - math.atan(bx))


@njit(inline="always")
def _low_speed_factor(p, vx):
    """``0.5 (1 - cos(pi |vx| / VXLOW))`` below VXLOW, else 1 (docs/tyre.md section 7)."""
    vxlow = p[I_VXLOW]
    avx = abs(vx)
    if avx < vxlow:  # implies vxlow > 0
        return 0.5 * (1.0 - math.cos(math.pi * avx / vxlow))
    return 1.0


@njit(inline="always")
def _friction_scaling(p, kappa, alpha, vx):
    """``LMUX*``, ``LMUY*`` of 4.E7 (``LMUX' = LMUX*`` as A_mu = 1, 4.E8)."""
    lmux = p[I_LMUX]
    lmuy = p[I_LMUY]
    lmuv = p[I_LMUV]
    if lmuv != 0.0:
        # Slip speed Vs = |Vs| with Vsx = -kappa |Vcx|, Vsy = tan(alpha) |Vcx| (4.E5, 2.12).
        avx = abs(vx)
        vsx = kappa * avx
        vsy = math.tan(alpha) * avx
        vs = math.sqrt(vsx * vsx + vsy * vsy)
        decay = 1.0 + lmuv * vs / p[I_LONGVL]
        lmux = lmux / decay
        lmuy = lmuy / decay
    return lmux, lmuy


# --- pure slip --------------------------------------------------------------------------


@njit(inline="always")
def _kxk(p, fz, dfz, dpi):
    """Longitudinal slip stiffness Kxk (4.E15)."""
    k = fz * (p[I_PKX1] + p[I_PKX2] * dfz) * (1.0 + p[I_PPX1] * dpi + p[I_PPX2] * dpi * dpi)
    k *= p[I_LKX]
    pkx3 = p[I_PKX3]
    if pkx3 != 0.0:  # exp(0) = 1 exactly
        k *= math.exp(pkx3 * dfz)
    return k


@njit(inline="always")
def _mux(p, dfz, dpi, gamma, lmux):
    """Peak longitudinal friction mu_x (4.E13)."""
    return (
        (p[I_PDX1] + p[I_PDX2] * dfz)
        * (1.0 + p[I_PPX3] * dpi + p[I_PPX4] * dpi * dpi)
        * (1.0 - p[I_PDX3] * gamma * gamma)
        * lmux
    )


@njit(inline="always")
def _fx0(p, fz, dfz, dpi, kappa, gamma, lmux, red):
    """Pure longitudinal force Fx0 (4.E9-4.E18); returns (Fx0, Kxk)."""
    cx = p[I_PCX1] * p[I_LCX]  # 4.E11
    dx = _mux(p, dfz, dpi, gamma, lmux) * fz  # 4.E12
    kxk = _kxk(p, fz, dfz, dpi)  # 4.E15
    cd = cx * dx
    bx = kxk / (cd + EPS_X * _sgn_eps(cd))  # 4.E16
    shx = (p[I_PHX1] + p[I_PHX2] * dfz) * p[I_LHX] * red  # 4.E17
    svx = fz * (p[I_PVX1] + p[I_PVX2] * dfz) * p[I_LVX] * lmux * red  # 4.E18 (LMUX' = LMUX*)
    kx = kappa + shx  # 4.E10
    ex = (p[I_PEX1] + p[I_PEX2] * dfz + p[I_PEX3] * dfz * dfz) * p[I_LEX]  # 4.E14
    pex4 = p[I_PEX4]
    if pex4 != 0.0:
        ex *= 1.0 - pex4 * _sgn(kx)
    if ex > 1.0:
        ex = 1.0
    fx0 = dx * math.sin(cx * math.atan(_curved(bx * kx, ex))) + svx  # 4.E9
    return fx0, kxk


@njit(inline="always")
def _kya(p, fz, fz0p, dpi, gamma):
    """Cornering stiffness Kya (4.E25); ISO sign (negative for PKY1 < 0)."""
    den = (p[I_PKY2] + p[I_PKY5] * gamma * gamma) * (1.0 + p[I_PPY2] * dpi)
    num = fz / fz0p
    pky4 = p[I_PKY4]
    if den != 0.0 and pky4 == 2.0:
        # the usual PKY4 = 2: sin(2 atan(y)) = 2 y / (1 + y^2), two transcendentals saved
        y = num / den
        shape = 2.0 * y / (1.0 + y * y)
    else:
        if den != 0.0:
            load = math.atan(num / den)
        else:  # atan(+-inf); fz >= 0 here
            load = 0.5 * math.pi if num > 0.0 else 0.0
        shape = math.sin(pky4 * load)
    return (
        p[I_PKY1]
        * fz0p
        * (1.0 + p[I_PPY1] * dpi)
        * (1.0 - p[I_PKY3] * abs(gamma))
        * shape
        * p[I_LKY]
    )


@njit(inline="always")
def _kyg0(p, fz, dfz, dpi):
    """Camber stiffness Kyg0 (4.E30)."""
    return fz * (p[I_PKY6] + p[I_PKY7] * dfz) * (1.0 + p[I_PPY5] * dpi) * p[I_LKYC]


@njit(inline="always")
def _muy(p, dfz, dpi, gamma, lmuy):
    """Peak lateral friction mu_y (4.E23)."""
    return (
        (p[I_PDY1] + p[I_PDY2] * dfz)
        * (1.0 + p[I_PPY3] * dpi + p[I_PPY4] * dpi * dpi)
        * (1.0 - p[I_PDY3] * gamma * gamma)
        * lmuy
    )


@njit(inline="always")
def _fy0(p, fz, fz0p, dfz, dpi, alpha, gamma, lmuy, red):
    """Pure lateral force Fy0 (4.E19-4.E30).

    Returns (Fy0, muy, Kya, SHy, SVy, By, Cy); the last five feed the aligning moment.
    """
    kya = _kya(p, fz, fz0p, dpi, gamma)  # 4.E25
    svy = fz * (p[I_PVY1] + p[I_PVY2] * dfz) * p[I_LVY] * lmuy  # 4.E29, first term
    shy = (p[I_PHY1] + p[I_PHY2] * dfz) * p[I_LHY]  # 4.E27, first term
    if gamma != 0.0:
        # Camber thrust, mostly as a horizontal shift in MF 6.1 (4.E27, 4.E28, 4.E30).
        kyg0 = _kyg0(p, fz, dfz, dpi)
        svyg = fz * (p[I_PVY3] + p[I_PVY4] * dfz) * gamma * p[I_LKYC] * lmuy  # 4.E28
        shy += (kyg0 * gamma - svyg) / (kya + EPS_K * _sgn_eps(kya))
        svy += svyg
    shy *= red
    svy *= red
    ay = alpha + shy  # 4.E20
    cy = p[I_PCY1] * p[I_LCY]  # 4.E21
    muy = _muy(p, dfz, dpi, gamma, lmuy)  # 4.E23
    dy = muy * fz  # 4.E22
    ey = (p[I_PEY1] + p[I_PEY2] * dfz) * p[I_LEY]  # 4.E24
    if ey != 0.0:
        ey *= 1.0 + p[I_PEY5] * gamma * gamma - (p[I_PEY3] + p[I_PEY4] * gamma) * _sgn_eps(ay)
        if ey > 1.0:
            ey = 1.0
    cd = cy * dy
    by = kya / (cd + EPS_Y * _sgn_eps(cd))  # 4.E26
    fy0 = dy * math.sin(cy * math.atan(_curved(by * ay, ey))) + svy  # 4.E19
    return fy0, muy, kya, shy, svy, by, cy


# --- combined slip (cosine weighting functions) ----------------------------------------


@njit(inline="always")
def _cos_c_atan(c, y):
    """cos(C atan(y)), the weighting curve of combined slip; for the common C = 1 it is
    1/sqrt(1 + y^2), the same number without two transcendentals."""
    if c == 1.0:
        return 1.0 / math.sqrt(1.0 + y * y)
    return math.cos(c * math.atan(y))


@njit(inline="always")
def _gxa(p, dfz, kappa, alpha, gamma):
    """Weighting of Fx by side slip, Gxa (4.E51-4.E57)."""
    cxa = p[I_RCX1]  # 4.E55
    exa = p[I_REX1] + p[I_REX2] * dfz  # 4.E56
    if exa > 1.0:
        exa = 1.0
    shxa = p[I_RHX1]  # 4.E57
    rk = p[I_RBX2] * kappa
    # cos(atan(x)) = 1/sqrt(1 + x^2), the same number without two transcendentals.
    bxa = (p[I_RBX1] + p[I_RBX3] * gamma * gamma) / math.sqrt(1.0 + rk * rk) * p[I_LXAL]  # 4.E54
    a_s = alpha + shxa  # 4.E53
    if a_s == shxa:  # no side slip: Gxa = Gxa0/Gxa0 = 1 (pure slip recovered exactly)
        return 1.0
    g = _cos_c_atan(cxa, _curved(bxa * a_s, exa))  # 4.E51 numerator
    if shxa != 0.0:
        g /= _cos_c_atan(cxa, _curved(bxa * shxa, exa))  # 4.E52
    return g


@njit(inline="always")
def _gyk(p, dfz, kappa, alpha, gamma):
    """Weighting of Fy by longitudinal slip, Gyk (4.E59-4.E65)."""
    cyk = p[I_RCY1]  # 4.E63
    eyk = p[I_REY1] + p[I_REY2] * dfz  # 4.E64
    if eyk > 1.0:
        eyk = 1.0
    shyk = p[I_RHY1] + p[I_RHY2] * dfz  # 4.E65
    ks = kappa + shyk  # 4.E61
    if ks == shyk:  # no longitudinal slip: Gyk = 1 exactly
        return 1.0
    ra = p[I_RBY2] * (alpha - p[I_RBY3])
    byk = (p[I_RBY1] + p[I_RBY4] * gamma * gamma) / math.sqrt(1.0 + ra * ra) * p[I_LYKA]  # 4.E62
    g = _cos_c_atan(cyk, _curved(byk * ks, eyk))  # 4.E59 numerator
    if shyk != 0.0:
        g /= _cos_c_atan(cyk, _curved(byk * shyk, eyk))  # 4.E60
    return g


@njit(inline="always")
def _svyk(p, fz, dfz, muy, kappa, alpha, gamma):
    """kappa-induced side force SVyk (4.E66, 4.E67), before the low-speed factor."""
    c = p[I_RVY1] + p[I_RVY2] * dfz + p[I_RVY3] * gamma
    if c == 0.0:  # DVyk = 0 exactly
        return 0.0
    ra = p[I_RVY4] * alpha
    dvyk = muy * fz * c / math.sqrt(1.0 + ra * ra)  # 4.E67, cos(atan(x)) = 1/sqrt(1+x^2)
    return dvyk * math.sin(p[I_RVY5] * math.atan(p[I_RVY6] * kappa)) * p[I_LVYKA]  # 4.E66


# --- public kernels -----------------------------------------------------------------------


@njit(inline="always")
def _normalised(p, fz, pressure):
    """Scaled nominal load Fz0' (4.E1), normalised load change dfz (4.E2a) and pressure
    change dpi (4.E2b)."""
    fz0p = p[I_LFZO] * p[I_FNOMIN]
    nompres = p[I_NOMPRES]
    return fz0p, (fz - fz0p) / fz0p, (pressure - nompres) / nompres


@njit(inline="always")
def _combined_forces(p, fz, kappa, alpha, gamma, vx, pressure, mu):
    """Combined-slip Fx and Fy (4.E50, 4.E58) as measured (no mirroring), with the
    intermediate quantities the aligning moment needs. The one place the forces are
    computed: :func:`mf_fx_fy` returns the forces, :func:`mf_fx_fy_mz` adds Mz."""
    fz0p, dfz, dpi = _normalised(p, fz, pressure)  # 4.E1, 4.E2
    lmux, lmuy = _friction_scaling(p, kappa, alpha, vx)  # 4.E7, 4.E8
    # The road at this contact scales the grip exactly where LMUX*, LMUY* act (every use
    # below reads these two), so a road of factor mu is the tyre with LMUX, LMUY times mu.
    # Multiplying by 1.0 is exact: mu = 1 gives the numbers of the tyre alone, bit for bit.
    lmux = lmux * mu
    lmuy = lmuy * mu
    red = _low_speed_factor(p, vx)

    fx0, kxk = _fx0(p, fz, dfz, dpi, kappa, gamma, lmux, red)
    fy0, muy, kya, shy, svy, by, cy = _fy0(p, fz, fz0p, dfz, dpi, alpha, gamma, lmuy, red)

    gyk = _gyk(p, dfz, kappa, alpha, gamma)
    fx = _gxa(p, dfz, kappa, alpha, gamma) * fx0  # 4.E50
    fy = gyk * fy0  # 4.E58
    if kappa != 0.0:  # sin(RVY5 atan(0)) = 0: SVyk vanishes without longitudinal slip
        fy += _svyk(p, fz, dfz, muy, kappa, alpha, gamma) * red
    return fx, fy, fy0, gyk, fz0p, dfz, dpi, lmuy, red, kxk, kya, shy, svy, by, cy


@njit(inline="always")
def mf_fx_fy(p, fz, kappa, alpha, gamma, vx, pressure, side, mu=1.0):
    """Combined-slip Fx and Fy (no aligning moment): the vehicle model's hot-loop call.

    Parameters
    ----------
    p : numpy.ndarray
        Packed coefficients (:func:`evdiff.tyre.coefficients.pack`).
    fz : float
        Vertical load, N (<= 0: no contact, returns (0, 0)).
    kappa : float
        Longitudinal slip, -.
    alpha : float
        Slip angle, rad (ISO: positive alpha gives negative Fy).
    gamma : float
        Inclination angle, rad.
    vx : float
        Forward speed of the contact centre, m/s (low-speed factor, LMUV).
    pressure : float
        Inflation pressure, Pa (pass ``p[I_INFLPRES]`` for the file's value).
    side : float
        +1 evaluate as measured; -1 mirror (inputs -alpha, -gamma; Fy negated).
    mu : float, default 1.0
        Road-friction factor at this tyre's contact, > 0: multiplies LMUX* and LMUY*
        (docs/tyre.md section 1). 1.0 is the road the tyre's scaling describes.

    Returns
    -------
    (float, float)
        Fx, Fy in N, ISO-W axes.
    """
    if not fz > 0.0:
        return 0.0, 0.0
    if side < 0.0:
        alpha = -alpha
        gamma = -gamma
    fx, fy, _, _, _, _, _, _, _, _, _, _, _, _, _ = _combined_forces(p, fz, kappa, alpha, gamma, vx, pressure, mu)
    if side < 0.0:
        fy = -fy
    return fx, fy


@njit
def mf_fx_fy_mz(p, fz, kappa, alpha, gamma, vx, pressure, side, mu=1.0):
    """Combined-slip Fx, Fy and aligning moment Mz (docs/tyre.md sections 2-5).

    Same arguments as :func:`mf_fx_fy` (``mu`` also scales the LMUY* of the trail and the
    residual torque, as LMUY does). Mz follows the TNO-matching form of docs/tyre.md
    section 5: Bt from paper A58, Dt from A60, equivalent slip angles in the atan/tan form
    (A54/A55), s with FNOMIN (A56), Fy' = Gyk Fy0(gamma = 0), t multiplied by LFZO.

    Returns
    -------
    (float, float, float)
        Fx (N), Fy (N), Mz (N m), ISO-W axes; mirroring (side = -1) negates Fy and Mz.
    """
    if not fz > 0.0:
        return 0.0, 0.0, 0.0
    if side < 0.0:
        alpha = -alpha
        gamma = -gamma
    fx, fy, fy0, gyk, fz0p, dfz, dpi, lmuy, red, kxk, kya, shy, svy, by, cy = _combined_forces(
        p, fz, kappa, alpha, gamma, vx, pressure, mu)

    # --- aligning moment ---
    r0 = p[I_UNLOADED_RADIUS]
    g2 = gamma * gamma
    sht = p[I_QHZ1] + p[I_QHZ2] * dfz + (p[I_QHZ3] + p[I_QHZ4] * dfz) * gamma  # 4.E35
    kya_p = kya + EPS_K * _sgn_eps(kya)  # 4.E39
    shf = shy + svy / kya_p  # 4.E38
    ar = alpha + shf  # 4.E37
    at = alpha + sht  # 4.E34
    bt = (
        (p[I_QBZ1] + p[I_QBZ2] * dfz + p[I_QBZ3] * dfz * dfz)
        * (1.0 + p[I_QBZ4] * gamma + p[I_QBZ5] * abs(gamma))
        * p[I_LKY]
        / lmuy
    )  # paper A58
    ct = p[I_QCZ1]  # 4.E41
    dt = (
        (p[I_QDZ1] + p[I_QDZ2] * dfz)
        * (1.0 - p[I_PPZ1] * dpi)
        * (1.0 + p[I_QDZ3] * gamma + p[I_QDZ4] * g2)
        * fz
        * (r0 / fz0p)
        * p[I_LTR]
    )  # paper A60
    et = p[I_QEZ1] + p[I_QEZ2] * dfz + p[I_QEZ3] * dfz * dfz  # 4.E44
    if et != 0.0:
        et *= 1.0 + (p[I_QEZ4] + p[I_QEZ5] * gamma) * _TWO_OVER_PI * math.atan(bt * ct * at)
        if et > 1.0:
            et = 1.0
    br = p[I_QBZ9] * p[I_LKY] / lmuy + p[I_QBZ10] * by * cy  # 4.E45 (Cr = 1, 4.E46)
    dr = (
        fz
        * r0
        * (
            (p[I_QDZ6] + p[I_QDZ7] * dfz) * p[I_LRES]
            + (
                (p[I_QDZ8] + p[I_QDZ9] * dfz) * (1.0 + p[I_PPZ2] * dpi)
                + (p[I_QDZ10] + p[I_QDZ11] * dfz) * abs(gamma)
            )
            * gamma
            * p[I_LKZC]
        )
        * lmuy
        * _sgn(vx)
        * math.cos(alpha)
    )  # 4.E47

    # cos(alpha') = Vcx / (Vc + eps) with Vcy = tan(alpha) |Vcx| (4.E6, 4.E6a).
    vcy = math.tan(alpha) * abs(vx)
    vc = math.sqrt(vx * vx + vcy * vcy)
    cos_ap = vx / (vc + EPS_V)

    # Equivalent slip angles, atan/tan form (paper A54, A55).
    rk = kxk / kya_p * kappa
    rk2 = rk * rk
    tat = math.tan(at)
    tar = math.tan(ar)
    at_eq = math.atan(math.sqrt(tat * tat + rk2)) * _sgn(at)
    ar_eq = math.atan(math.sqrt(tar * tar + rk2)) * _sgn(ar)

    t = dt * math.cos(ct * math.atan(_curved(bt * at_eq, et))) * cos_ap  # 4.E73
    t *= p[I_LFZO] * red  # LFZO as TNO/MFeval; low-speed factor
    bra = br * ar_eq
    mzr = dr / math.sqrt(1.0 + bra * bra) * red  # 4.E75, cos(atan(x)) with Cr = 1
    s = (
        r0
        * (p[I_SSZ1] + p[I_SSZ2] * fy / p[I_FNOMIN] + (p[I_SSZ3] + p[I_SSZ4] * dfz) * gamma)
        * p[I_LS]
    )  # paper A56

    # Fy' = Gyk Fy0 with Fy0 re-evaluated at gamma = 0; Gyk keeps the actual gamma (4.E74).
    if gamma == 0.0:
        fy0_g0 = fy0
    else:
        fy0_g0, _, _, _, _, _, _ = _fy0(p, fz, fz0p, dfz, dpi, alpha, 0.0, lmuy, red)
    mz = -t * (gyk * fy0_g0) + mzr + s * fx  # 4.E71, 4.E72

    if side < 0.0:
        fy = -fy
        mz = -mz
    return fx, fy, mz


@njit
def mf_slip_stiffness(p, fz, pressure):
    """Longitudinal slip stiffness Kxk = dFx0/dkappa at kappa = -SHx (4.E15), N per unit slip."""
    if not fz > 0.0:
        return 0.0
    _, dfz, dpi = _normalised(p, fz, pressure)
    return _kxk(p, fz, dfz, dpi)


@njit
def mf_cornering_stiffness(p, fz, gamma, pressure):
    """Cornering stiffness Kya = dFy0/dalpha at alpha_y = 0 (4.E25), N/rad, ISO sign (< 0)."""
    if not fz > 0.0:
        return 0.0
    fz0p, _, dpi = _normalised(p, fz, pressure)
    return _kya(p, fz, fz0p, dpi, gamma)


@njit
def mf_camber_stiffness(p, fz, pressure):
    """Camber stiffness Kyg0 = dFy0/dgamma at alpha = gamma = 0 (4.E30), N/rad."""
    if not fz > 0.0:
        return 0.0
    _, dfz, dpi = _normalised(p, fz, pressure)
    return _kyg0(p, fz, dfz, dpi)


@njit
def mf_peak_friction(p, fz, gamma, pressure, vx):
    """Peak friction coefficients (mu_x, mu_y) (4.E13, 4.E23), positive.

    ``vx`` is the slip speed Vs (m/s) at which the LMUV friction decay of 4.E7 is taken
    (a peak has no slip of its own); it has no effect when LMUV = 0, as in standard 6.1
    files. Returns (0, 0) for fz <= 0, as MFeval.
    """
    if not fz > 0.0:
        return 0.0, 0.0
    _, dfz, dpi = _normalised(p, fz, pressure)
    decay = 1.0 + p[I_LMUV] * abs(vx) / p[I_LONGVL]
    mux = _mux(p, dfz, dpi, gamma, p[I_LMUX] / decay)
    muy = _muy(p, dfz, dpi, gamma, p[I_LMUY] / decay)
    return mux, muy


@njit
def mf_effective_radius(p, fz, omega):
    """Effective rolling radius Re, m (docs/tyre.md section 6, MF 6.1/6.2).

    ``Re = R_omega - (FNOMIN/Cz) (DREFF atan(BREFF Fz/FNOMIN) + FREFF Fz/FNOMIN)`` with
    ``R_omega = R0 (Q_RE0 + Q_V1 (omega R0/V0)^2)`` and ``Cz = VERTICAL_STIFFNESS
    (1 + PFZ1 dpi)`` at the file's inflation pressure INFLPRES. Negative loads count as 0;
    if the file gives no vertical stiffness the load term is left out (Re = R_omega).
    """
    r0 = p[I_UNLOADED_RADIUS]
    fnom = p[I_FNOMIN]
    w = omega * r0 / p[I_LONGVL]
    r_omega = r0 * (p[I_Q_RE0] + p[I_Q_V1] * w * w)
    dpi = (p[I_INFLPRES] - p[I_NOMPRES]) / p[I_NOMPRES]
    cz = p[I_VERTICAL_STIFFNESS] * (1.0 + p[I_PFZ1] * dpi)
    if not cz > 0.0:
        return r_omega
    f = fz / fnom if fz > 0.0 else 0.0
    return r_omega - (fnom / cz) * (p[I_DREFF] * math.atan(p[I_BREFF] * f) + p[I_FREFF] * f)
