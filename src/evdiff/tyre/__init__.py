"""Magic Formula 6.1/6.2 tyre model: ``.tir`` reader, packed coefficients, scalar numba
kernels (:mod:`evdiff.tyre.mf61`) and the :class:`MagicFormula` convenience class."""

from evdiff.tyre.magic_formula import MagicFormula
from evdiff.tyre.tir import TirFile, read_tir, resolve_tyre_path, shipped_tyre_path

__all__ = ["MagicFormula", "TirFile", "read_tir", "resolve_tyre_path", "shipped_tyre_path"]
