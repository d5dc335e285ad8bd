"""The scalar functions a law calls as ``sm.*``, in the form numba compiles (float64)."""

import math

sin, cos, tan, sqrt = math.sin, math.cos, math.tan, math.sqrt
asin, atan2 = math.asin, math.atan2
abs, min, max = abs, min, max  # noqa: A001 (the built-ins numba knows)
