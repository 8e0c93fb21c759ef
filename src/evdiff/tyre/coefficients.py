"""The Magic Formula coefficients the evaluator uses, and how they are packed for numba.

The kernels in :mod:`evdiff.tyre.mf61` take every coefficient from one flat float64 array
``p``: no dicts or objects cross into compiled code. :data:`NAMES` fixes the order,
``I_<NAME>`` gives the position of each name (``p[I_PKY1]``), :data:`DEFAULTS` holds the
values MF-Tyre assumes when a ``.tir`` file leaves a coefficient out (docs/tyre.md section 9:
every scaling factor 1, ``PKY4 = 2``, everything else 0) and :func:`pack` builds the array.

Only what the force/moment equations read is here; the reader keeps every other key of the
file (``WIDTH``, ``QSX*``, relaxation data ...) in :class:`evdiff.tyre.tir.TirFile`. The
left/right mirroring switch is an argument of the kernels, not a coefficient.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

NAMES: tuple[str, ...] = (
    # Scaling factors (docs/tyre.md section 1). LMUV (slip-speed friction decay, 4.E7) is neutral
    # at 0; every other L-factor is neutral at 1.
    "LFZO", "LCX", "LMUX", "LEX", "LKX", "LHX", "LVX", "LCY", "LMUY", "LEY", "LKY", "LHY",
    "LVY", "LTR", "LRES", "LXAL", "LYKA", "LVYKA", "LS", "LKYC", "LKZC", "LMUV",
    # Model, dimension, operating-condition and vertical data (docs/tyre.md sections 1, 6, 9).
    "FNOMIN", "UNLOADED_RADIUS", "NOMPRES", "INFLPRES", "LONGVL", "VXLOW",
    "VERTICAL_STIFFNESS", "PFZ1", "BREFF", "DREFF", "FREFF", "Q_RE0", "Q_V1",
    # Longitudinal force, pure (4.E9-4.E18) and combined (4.E50-4.E57).
    "PCX1", "PDX1", "PDX2", "PDX3", "PEX1", "PEX2", "PEX3", "PEX4", "PKX1", "PKX2", "PKX3",
    "PHX1", "PHX2", "PVX1", "PVX2", "PPX1", "PPX2", "PPX3", "PPX4", "RBX1", "RBX2", "RBX3",
    "RCX1", "REX1", "REX2", "RHX1",
    # Lateral force, pure (4.E19-4.E30) and combined (4.E58-4.E67).
    "PCY1", "PDY1", "PDY2", "PDY3", "PEY1", "PEY2", "PEY3", "PEY4", "PEY5", "PKY1", "PKY2",
    "PKY3", "PKY4", "PKY5", "PKY6", "PKY7", "PHY1", "PHY2", "PVY1", "PVY2", "PVY3", "PVY4",
    "PPY1", "PPY2", "PPY3", "PPY4", "PPY5", "RBY1", "RBY2", "RBY3", "RBY4", "RCY1", "REY1",
    "REY2", "RHY1", "RHY2", "RVY1", "RVY2", "RVY3", "RVY4", "RVY5", "RVY6",
    # Aligning moment (4.E31-4.E49, 4.E71-4.E78 with the TNO corrections of docs/tyre.md section 5).
    "QBZ1", "QBZ2", "QBZ3", "QBZ4", "QBZ5", "QBZ9", "QBZ10", "QCZ1", "QDZ1", "QDZ2", "QDZ3",
    "QDZ4", "QDZ6", "QDZ7", "QDZ8", "QDZ9", "QDZ10", "QDZ11", "QEZ1", "QEZ2", "QEZ3",
    "QEZ4", "QEZ5", "QHZ1", "QHZ2", "QHZ3", "QHZ4", "PPZ1", "PPZ2", "SSZ1", "SSZ2", "SSZ3",
    "SSZ4",
)

# Index of each name in NAMES. Plain module-level ints: numba freezes globals at compile
# time, so ``p[I_PKY1]`` inside a kernel is a load at a constant offset.
I_LFZO = 0
I_LCX = 1
I_LMUX = 2
I_LEX = 3
I_LKX = 4
I_LHX = 5
I_LVX = 6
I_LCY = 7
I_LMUY = 8
I_LEY = 9
I_LKY = 10
I_LHY = 11
I_LVY = 12
I_LTR = 13
I_LRES = 14
I_LXAL = 15
I_LYKA = 16
I_LVYKA = 17
I_LS = 18
I_LKYC = 19
I_LKZC = 20
I_LMUV = 21
I_FNOMIN = 22
I_UNLOADED_RADIUS = 23
I_NOMPRES = 24
I_INFLPRES = 25
I_LONGVL = 26
I_VXLOW = 27
I_VERTICAL_STIFFNESS = 28
I_PFZ1 = 29
I_BREFF = 30
I_DREFF = 31
I_FREFF = 32
I_Q_RE0 = 33
I_Q_V1 = 34
I_PCX1 = 35
I_PDX1 = 36
I_PDX2 = 37
I_PDX3 = 38
I_PEX1 = 39
I_PEX2 = 40
I_PEX3 = 41
I_PEX4 = 42
I_PKX1 = 43
I_PKX2 = 44
I_PKX3 = 45
I_PHX1 = 46
I_PHX2 = 47
I_PVX1 = 48
I_PVX2 = 49
I_PPX1 = 50
I_PPX2 = 51
I_PPX3 = 52
I_PPX4 = 53
I_RBX1 = 54
I_RBX2 = 55
I_RBX3 = 56
I_RCX1 = 57
I_REX1 = 58
I_REX2 = 59
I_RHX1 = 60
I_PCY1 = 61
I_PDY1 = 62
I_PDY2 = 63
I_PDY3 = 64
I_PEY1 = 65
I_PEY2 = 66
I_PEY3 = 67
I_PEY4 = 68
I_PEY5 = 69
I_PKY1 = 70
I_PKY2 = 71
I_PKY3 = 72
I_PKY4 = 73
I_PKY5 = 74
I_PKY6 = 75
I_PKY7 = 76
I_PHY1 = 77
I_PHY2 = 78
I_PVY1 = 79
I_PVY2 = 80
I_PVY3 = 81
I_PVY4 = 82
I_PPY1 = 83
I_PPY2 = 84
I_PPY3 = 85
I_PPY4 = 86
I_PPY5 = 87
I_RBY1 = 88
I_RBY2 = 89
I_RBY3 = 90
I_RBY4 = 91
I_RCY1 = 92
I_REY1 = 93
I_REY2 = 94
I_RHY1 = 95
I_RHY2 = 96
I_RVY1 = 97
I_RVY2 = 98
I_RVY3 = 99
I_RVY4 = 100
I_RVY5 = 101
I_RVY6 = 102
I_QBZ1 = 103
I_QBZ2 = 104
I_QBZ3 = 105
I_QBZ4 = 106
I_QBZ5 = 107
I_QBZ9 = 108
I_QBZ10 = 109
I_QCZ1 = 110
I_QDZ1 = 111
I_QDZ2 = 112
I_QDZ3 = 113
I_QDZ4 = 114
I_QDZ6 = 115
I_QDZ7 = 116
I_QDZ8 = 117
I_QDZ9 = 118
I_QDZ10 = 119
I_QDZ11 = 120
I_QEZ1 = 121
I_QEZ2 = 122
I_QEZ3 = 123
I_QEZ4 = 124
I_QEZ5 = 125
I_QHZ1 = 126
I_QHZ2 = 127
I_QHZ3 = 128
I_QHZ4 = 129
I_PPZ1 = 130
I_PPZ2 = 131
I_SSZ1 = 132
I_SSZ2 = 133
I_SSZ3 = 134
I_SSZ4 = 135

#: Names that have no default: a tyre without them cannot be evaluated. The reader raises
#: TirError for a missing FNOMIN / UNLOADED_RADIUS and fills NOMPRES and INFLPRES from each
#: other when only one is given.
REQUIRED: tuple[str, ...] = ("FNOMIN", "UNLOADED_RADIUS", "NOMPRES", "INFLPRES")

#: Coefficients the force equations cannot do without: left out they default to 0, and
#: Fx (PCX1, PDX1, PKX1) or Fy (PCY1, PDY1, PKY1) is then zero at every slip, or the
#: cornering stiffness divides by zero (PKY2, 4.E25). A file that omits one is refused
#: when an evaluator is built from it (:meth:`evdiff.tyre.tir.TirFile.coefficients`).
NEEDED: tuple[str, ...] = ("PCX1", "PDX1", "PKX1", "PCY1", "PDY1", "PKY1", "PKY2")

#: Largest |value| of a non-dimensional Magic Formula coefficient (P*, Q*, R*, S*): fitted
#: files stay below ~100 (PKY1 ~ -20 to -100); 1e4 only refuses nonsense such as 1e300.
MAX_ABS_COEFFICIENT = 1e4
#: Largest |PDX1|, |PDY1|: the peak friction coefficient of a tyre (race slicks on a rig ~3).
MAX_ABS_PEAK_FRICTION = 10.0

#: Every other key of an MF 6.1 / 6.2 .tir file the reader knows (kept, not evaluated);
#: a key in neither this nor :data:`NAMES` is warned about (a typo such as PCX1_typo
#: would otherwise be ignored and leave PCX1 at its default).
OTHER_KEYS: frozenset[str] = frozenset("""
    FILE_TYPE FILE_VERSION FILE_FORMAT FITTYP TYRESIDE ROAD_INCREMENT ROAD_DIRECTION PROPERTY_FILE_FORMAT
    USER_SUB_ID N_TIRE_STATES USE_MODE HMAX_LOCAL TIME_SWITCH_INTEG FUNCTION_NAME SWITCH_INTEG MF_VERSION
    TYRE_NAME TIRE_NAME COMMENT WIDTH RIM_RADIUS RIM_WIDTH ASPECT_RATIO MASS IXX IYY BELT_MASS BELT_IXX
    BELT_IYY GRAVITY VERTICAL_DAMPING MC_CONTOUR_A MC_CONTOUR_B Q_V2 Q_FZ2 Q_FCX Q_FCY Q_CAM Q_FCY2 Q_CAM1
    Q_CAM2 Q_CAM3 Q_FYS1 Q_FYS2 Q_FYS3 BOTTOM_OFFST BOTTOM_STIFF LONGITUDINAL_STIFFNESS LATERAL_STIFFNESS
    YAW_STIFFNESS FREQ_LONG FREQ_LAT FREQ_YAW FREQ_WINDUP DAMP_LONG DAMP_LAT DAMP_YAW DAMP_WINDUP
    DAMP_RESIDUAL DAMP_VLOW Q_BVX Q_BVT PCFX1 PCFX2 PCFX3 PCFY1 PCFY2 PCFY3 PCMZ1 Q_RA1 Q_RA2 Q_RB1 Q_RB2
    ELLIPS_SHIFT ELLIPS_LENGTH ELLIPS_HEIGHT ELLIPS_ORDER ELLIPS_MAX_STEP ELLIPS_NWIDTH ELLIPS_NLENGTH
    PRESMIN PRESMAX FZMIN FZMAX KPUMIN KPUMAX ALPMIN ALPMAX CAMMIN CAMMAX LVMX LMX LMY LMP PTX1 PTX2 PTX3
    QSX1 QSX2 QSX3 QSX4 QSX5 QSX6 QSX7 QSX8 QSX9 QSX10 QSX11 QSX12 QSX13 QSX14 PPMX1 PTY1 PTY2 QSY1 QSY2
    QSY3 QSY4 QSY5 QSY6 QSY7 QSY8 QTZ1 MBELT PDXP1 PDXP2 PDXP3 PKYP1 PDYP1 PDYP2 PDYP3 PDYP4 PHYP1 PHYP2
    PHYP3 PHYP4 PECP1 PECP2 QDTP1 QCRP1 QCRP2 QBRP1 QDRP1 QDZ5 QBZ6 QEZ6 PKY8 PEY6
""".split())

#: Scaling factors whose neutral value is 1 (LMUV is a scaling factor too, neutral at 0).
SCALING_FACTORS: tuple[str, ...] = tuple(n for n in NAMES[: I_LMUV + 1])

DEFAULTS: dict[str, float] = {name: 0.0 for name in NAMES if name not in REQUIRED}
DEFAULTS.update({name: 1.0 for name in SCALING_FACTORS if name != "LMUV"})
DEFAULTS.update(
    {
        "PKY4": 2.0,  # sin(2 atan(.)) load dependency of MF 5.2 (docs/tyre.md section 3)
        "LONGVL": 16.7,  # MF-Tyre's reference speed V0 when a file omits it
        "VXLOW": 1.0,  # MF-Tyre's default low-speed threshold, m/s
        # Radius data only enter the effective rolling radius; Q_RE0 = 0 would make the
        # free radius zero, so its neutral value (1) is the default. VERTICAL_STIFFNESS = 0
        # means "unknown": mf_effective_radius then ignores the load deflection.
        "Q_RE0": 1.0,
    }
)


def pack(values: Mapping[str, float]) -> np.ndarray:
    """Pack coefficients into the flat float64 array the kernels read.

    Parameters
    ----------
    values : mapping of str to float
        Coefficient values by (upper-case) name. Names not in :data:`NAMES` are ignored,
        so a whole ``TirFile.values`` mapping can be passed; names of :data:`NAMES` that
        are missing take :data:`DEFAULTS`.

    Returns
    -------
    numpy.ndarray
        float64 array of length ``len(NAMES)``, ``p[I_<NAME>]`` being that coefficient.

    Raises
    ------
    KeyError
        If one of :data:`REQUIRED` is missing.
    """
    p = np.empty(len(NAMES), dtype=np.float64)
    for i, name in enumerate(NAMES):
        if name in values:
            p[i] = float(values[name])
        elif name in DEFAULTS:
            p[i] = DEFAULTS[name]
        else:
            raise KeyError(f"coefficient {name} is required and has no default")
    return p


def unpack(p: np.ndarray) -> dict[str, float]:
    """Inverse of :func:`pack`: ``{name: value}`` for every name of :data:`NAMES`."""
    return {name: float(p[i]) for i, name in enumerate(NAMES)}


def _check_indices() -> None:
    # The I_ constants are written out (so tools and readers see them); make sure they
    # cannot drift from NAMES.
    g = globals()
    for i, name in enumerate(NAMES):
        if g.get(f"I_{name}") != i:  # pragma: no cover - guards edits of this file
            raise RuntimeError(f"I_{name} does not match its position {i} in NAMES")
    if len(set(NAMES)) != len(NAMES):  # pragma: no cover
        raise RuntimeError("duplicate name in NAMES")


_check_indices()
