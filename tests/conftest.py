"""Test-session settings.

One BLAS thread per process: the tests' matrices are tiny, and on a loaded
machine OpenBLAS's thread pool makes each small call (a 2x2 expm) wait for
cores it does not need (8-9 s instead of 2 s for the gust tests at load 10).
Set before NumPy is first imported; an explicit setting in the environment wins.
"""

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")
