"""Scalar functions chosen once per scalar type, so the laws keep one source.

The laws (quad_drake.plant, quad_drake.controller) take one of these
namespaces as ``sm``: a system picks it for its scalar type T at
construction. On floats, Python's ``math`` and built-ins are several times
cheaper per call than ``pydrake.math``'s overloads and give the same
IEEE results (both call the C library; min/max pick the same operand);
AutoDiffXd and symbolic Expression need ``pydrake.math``.
"""

import math
from types import SimpleNamespace

import pydrake.math as drake_math

__all__ = ["FLOAT_MATH", "DRAKE_MATH", "scalar_math"]

FLOAT_MATH = SimpleNamespace(
    sin=math.sin, cos=math.cos, tan=math.tan, sqrt=math.sqrt, asin=math.asin,
    atan2=math.atan2, abs=abs, min=min, max=max)
DRAKE_MATH = SimpleNamespace(
    sin=drake_math.sin, cos=drake_math.cos, tan=drake_math.tan, sqrt=drake_math.sqrt,
    asin=drake_math.asin, atan2=drake_math.atan2, abs=drake_math.abs, min=drake_math.min,
    max=drake_math.max)


def scalar_math(T) -> SimpleNamespace:
    """FLOAT_MATH for T = float, else DRAKE_MATH (AutoDiffXd, Expression)."""
    return FLOAT_MATH if T is float else DRAKE_MATH
