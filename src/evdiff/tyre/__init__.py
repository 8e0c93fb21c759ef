"""Magic Formula 6.1/6.2 tyre model: ``.tir`` reader, packed coefficients, scalar numba
kernels (:mod:`evdiff.tyre.mf61`) and the :class:`MagicFormula` convenience class.

The bottom layer of evdiff: it reads the file it is handed and knows nothing of vehicle
files or of the tyres evdiff ships."""

from evdiff.tyre.magic_formula import MagicFormula
from evdiff.tyre.tir import TirFile, read_tir

__all__ = ["MagicFormula", "TirFile", "read_tir"]
