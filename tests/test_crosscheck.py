"""fluidrod against PyElastica (coarse, fast), when the validation extra is installed."""

import importlib.util

import pytest

import fluidrod as fr

if importlib.util.find_spec("elastica") is None:  # the extra is optional by design
    pytest.skip("PyElastica (the validation extra) is not installed", allow_module_level=True)

from pyelastica_model import elastica_shape


@pytest.mark.slow
def test_unpressurised_curved_carrier_stays_at_rest():
    design = fr.load_design("paper-curved")
    result = elastica_shape(design, 0.0, elements=20)
    assert result.max_distance_percent < 0.2  # the rest shape at 20 elements


@pytest.mark.slow
def test_agreement_converges_with_elements():
    """At 2 bar the distance to fluidrod's shape falls as 1/n (first order): the remaining
    difference is PyElastica's discretisation."""
    design = fr.load_design("paper-curved")
    coarse = elastica_shape(design, 0.2, elements=10)
    fine = elastica_shape(design, 0.2, elements=20)
    assert fine.max_distance_percent < 5.0
    assert fine.max_distance_percent == pytest.approx(coarse.max_distance_percent / 2, rel=0.1)


@pytest.mark.slow
def test_tip_contact_force_converges_to_pyelasticas():
    """The peer of the contact model: a straight cylinder curled by 0.02 bar with its tip
    against a flat wall at half its free rise (tests/test_contact.py), by PyElastica's
    damped relaxation with a penalty wall. Its tip force approaches the contact model's
    as its elements are refined (6.7 % low at 10, 2.4 % at 20 when written)."""
    import numpy as np
    from pyelastica_model import elastica_tip_contact
    from test_contact import E, H, L, R, cylinder, flat_wall, free_tip_surface

    from fluidrod.model.rod import FreePart
    from fluidrod.planning.contact import contact_equilibrium

    g = cylinder()
    p = 0.002
    part = FreePart(g, fr.ConstantModulus(E), L, 400)
    wall = (R - H) + 0.5 * (free_tip_surface(part, p) - (R - H))
    ours = contact_equilibrium(part, p, [flat_wall(wall)]).normal_force
    design = fr.Design("cylinder", g, fr.ConstantModulus(E))
    errors = []
    for n in (10, 20):
        peer = elastica_tip_contact(design, p, wall, elements=n)
        assert peer.penetration < 1e-3 * (wall - (R - H))  # the penalty's share is small
        assert np.isfinite(peer.force) and peer.kinetic_energy < 1e-10
        errors.append(abs(peer.force / ours - 1))
    assert errors[1] < 0.03
    assert errors[1] < 0.5 * errors[0]  # converging (faster than first order here)
