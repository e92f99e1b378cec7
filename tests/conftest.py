import os
import sys
from pathlib import Path

import matplotlib
import pytest
from hypothesis import HealthCheck, settings

# the benchmark scripts' own modules (benchmarks/pyelastica_model.py) import as they do there
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")

settings.register_profile(
    "fluidrod",
    derandomize=True,
    deadline=None,
    max_examples=40,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("fluidrod")


@pytest.fixture(scope="session")
def paper_anatomy():
    import fluidrod as fr

    return fr.get_anatomy("paper-basal-turn")


@pytest.fixture
def plans_with_either_kernels():
    """Plans with the numba and with the NumPy kernels, each building its wall tables
    afresh: ``plan(design, anatomy, **options)`` returns ``[numba plan, NumPy plan]``
    (both with NumPy's without numba); the numba kernels are in use again after."""
    import fluidrod as fr
    from fluidrod.numerics import kernels

    def plan(design, anatomy, **options):
        plans = []
        for compiled in (True, False):
            kernels.use_numba(compiled)
            plans.append(fr.plan_insertion(design, anatomy, **options))
        kernels.use_numba(True)
        return plans

    yield plan
    kernels.use_numba(True)
