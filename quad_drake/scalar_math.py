"""The scalar functions a law calls as ``sm.*`` (quad_drake.laws.binding).

DRAKE_MATH (pydrake.math) works on float, AutoDiffXd and symbolic Expression:
it is the laws' own ``sm``; quad_drake.laws.numba_math is the form numba
compiles for float64.
"""

from types import SimpleNamespace

import pydrake.math as drake_math

__all__ = ["DRAKE_MATH"]

DRAKE_MATH = SimpleNamespace(
    sin=drake_math.sin,
    cos=drake_math.cos,
    tan=drake_math.tan,
    sqrt=drake_math.sqrt,
    asin=drake_math.asin,
    atan2=drake_math.atan2,
    abs=drake_math.abs,
    min=drake_math.min,
    max=drake_math.max,
)
