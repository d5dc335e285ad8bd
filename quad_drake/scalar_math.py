"""The scalar functions a law calls as ``sm.*`` (quad_drake.laws.binding), per target.

DRAKE_MATH (pydrake.math) works on float, AutoDiffXd and symbolic Expression:
it is the laws' own ``sm``. FLOAT_MATH (Python's math and built-ins) gives
the same IEEE results on floats; quad_drake.laws.numba_math is the form
numba compiles.
"""

import math
from types import SimpleNamespace

import pydrake.math as drake_math

__all__ = ["FLOAT_MATH", "DRAKE_MATH"]

FLOAT_MATH = SimpleNamespace(
    sin=math.sin, cos=math.cos, tan=math.tan, sqrt=math.sqrt, asin=math.asin,
    atan2=math.atan2, abs=abs, min=min, max=max)
DRAKE_MATH = SimpleNamespace(
    sin=drake_math.sin, cos=drake_math.cos, tan=drake_math.tan, sqrt=drake_math.sqrt,
    asin=drake_math.asin, atan2=drake_math.atan2, abs=drake_math.abs, min=drake_math.min,
    max=drake_math.max)
