import os

import matplotlib
import pytest
from hypothesis import HealthCheck, settings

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
