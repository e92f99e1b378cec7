"""fluidrod against PyElastica (coarse, fast), when the validation extra is installed."""

import importlib.util

import pytest

import fluidrod as fr

if importlib.util.find_spec("elastica") is None:  # the extra is optional by design
    pytest.skip("PyElastica (the validation extra) is not installed", allow_module_level=True)

from fluidrod.crosscheck import elastica_shape


def test_unpressurised_curved_carrier_stays_at_rest():
    design = fr.load_design("paper-curved")
    result = elastica_shape(design, 0.0, elements=20)
    assert result.max_distance_percent < 0.2  # the rest shape at 20 elements


def test_agreement_converges_with_elements():
    """At 2 bar the distance to fluidrod's shape falls as 1/n (first order): the remaining
    difference is PyElastica's discretisation."""
    design = fr.load_design("paper-curved")
    coarse = elastica_shape(design, 0.2, elements=10)
    fine = elastica_shape(design, 0.2, elements=20)
    assert fine.max_distance_percent < 5.0
    assert fine.max_distance_percent == pytest.approx(coarse.max_distance_percent / 2, rel=0.1)
