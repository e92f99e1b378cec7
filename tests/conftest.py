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
