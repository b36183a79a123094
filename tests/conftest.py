"""Shared fixtures of the geardyn test suite."""

import os

# Small matrices only: BLAS threads would spin on the 2 shared cores (scipy's expm on 2x2
# to 10x10 matrices ran 20-50x slower with OpenBLAS threads on a loaded machine).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import matplotlib  # noqa: E402
import pytest  # noqa: E402

matplotlib.use("Agg")

import geardyn  # noqa: E402


@pytest.fixture
def baseline() -> geardyn.GearPair:
    """The paper's baseline pair (Table 1 + docs/conventions.md §7)."""
    return geardyn.GearPair.vaishya_singh_2001()
