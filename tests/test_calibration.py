import math

import numpy as np
import pytest

import fluidrod as fr
from fluidrod.apps.calibration_files import write_calibration
from fluidrod.calibration.fem import TestCylinder as Cylinder
from fluidrod.calibration.fem import (
    calibrate,
    cylinder_mesh,
    effective_modulus,
    fit_circle,
)
from fluidrod.calibration.hyperelastic import (
    MODELS,
    SILICONES,
    drucker_unstable,
    fit_material,
    nominal_stress,
)
from fluidrod.io.cache import JsonCache

LAM = np.linspace(1.0, 2.5, 25)


def test_neo_hooke_closed_forms():
    mu = 0.3
    assert nominal_stress("neo-hooke", [mu], "uniaxial", LAM) == pytest.approx(mu * (LAM - LAM**-2))
    assert nominal_stress("neo-hooke", [mu], "biaxial", LAM) == pytest.approx(mu * (LAM - LAM**-5))
    assert nominal_stress("neo-hooke", [mu], "shear", LAM) == pytest.approx(mu * (LAM - LAM**-3))


def test_small_strain_slope_is_youngs_modulus():
    for name, model in MODELS.items():
        p = np.array(model.initial)
        if name == "ogden":
            p = np.array([0.4, 2.0, 0.05, -2.0])
        eps = 1e-6
        slope = nominal_stress(name, p, "uniaxial", [1 + eps])[0] / eps
        assert slope == pytest.approx(3 * model.shear_modulus(p), rel=1e-4), name


@pytest.mark.parametrize(
    ("model", "params"),
    [("neo-hooke", [0.28]), ("mooney-rivlin", [0.12, 0.03]), ("yeoh", [0.14, -0.004, 0.0005])],
)
def test_fit_recovers_known_parameters(model, params):
    rng = np.random.default_rng(7)
    data = {
        t: (LAM, nominal_stress(model, params, t, LAM) + rng.normal(0, 2e-4, LAM.size))
        for t in ("uniaxial", "biaxial", "shear")
    }
    fit = fit_material(model, data)
    got = np.array(list(fit.parameters.values()))
    errs = np.array(list(fit.standard_errors.values()))
    assert np.all(np.abs(got - params) < 5 * errs + 1e-9)
    assert fit.youngs_modulus == pytest.approx(
        3 * MODELS[model].shear_modulus(np.array(params)), rel=0.02
    )


def test_drucker_warning():
    assert drucker_unstable("neo-hooke", [0.3]) == []
    assert drucker_unstable("yeoh", [0.1, -0.05, 0.0])  # softening second term: unstable


def test_neo_hooke_tube_inflation_limit():
    """The plane-strain thick tube: small-strain stiffness, then the limit mu ln(B/A)."""
    from fluidrod.calibration.fem import neo_hooke_tube_pressure

    mu, a, b = 0.826 / 3, 0.95, 2.7
    p = neo_hooke_tube_pressure([1.0, 1.0001, 2.0, 50.0, 500.0], mu, a, b)
    assert p[0] == 0.0
    # linearised thick-walled cylinder, incompressible: dp/d(strain) = 2 mu (1 - a²/b²)
    assert p[1] / 1e-4 == pytest.approx(2 * mu * (1 - a**2 / b**2), rel=1e-3)
    assert np.all(np.diff(p) > 0)
    assert p[-1] == pytest.approx(mu * math.log(b / a), rel=1e-5)


def test_fit_circle_recovers_an_arc():
    phi = np.linspace(0.2, 1.1, 40)
    pts = np.column_stack([3 + 25 * np.cos(phi), -1 + 25 * np.sin(phi)])
    k, rms = fit_circle(pts)
    assert k == pytest.approx(1 / 25, rel=1e-10) and rms < 1e-10


def test_fit_circle_is_well_conditioned_for_a_nearly_straight_fibre():
    """A fibre that is nearly straight and not quite an arc (as at low pressure, radius
    2.5 m over 22 mm, with a 0.1 um wiggle): a round-off perturbation of the points
    (1e-13 mm) must not move the fitted curvature by more than round-off. (A centre and
    radius parametrisation moved it by 3e-5.)"""
    z = np.linspace(8.0, 30.0, 20)
    x = 1.65 + z**2 / 5000.0 + 1e-4 * np.sin(z / 3.0)
    points = np.column_stack([z, x])
    k, rms = fit_circle(points)
    noise = np.random.default_rng(3).normal(0.0, 1e-13, points.shape)
    k_perturbed, _ = fit_circle(points + noise)
    assert abs(k_perturbed / k - 1) < 1e-9
    assert k == pytest.approx(1 / 2500, rel=1e-2) and 0 < rms < 1e-4
    # the mirror image and a rigid rotation give the same circle
    assert fit_circle(points * [1, -1])[0] == pytest.approx(k, rel=1e-10)
    c, s = math.cos(0.7), math.sin(0.7)
    assert fit_circle(points @ np.array([[c, s], [-s, c]]))[0] == pytest.approx(k, rel=1e-9)


def test_effective_modulus_inverts_the_rod_model():
    cyl = Cylinder()
    p = np.array([0.1, 0.3])
    kappa = fr.pressure_moment(p, 0.95, 1.65) / (0.826 * cyl.second_moment)
    assert effective_modulus(cyl, p, kappa) == pytest.approx([0.826, 0.826])


def test_mesh_has_fibre_and_cavity():
    cyl = Cylinder()
    mesh, fibre, cavity = cylinder_mesh(cyl, "tiny")
    x = mesh.points[fibre]
    assert np.allclose(x[:, 0], 1.65) and np.allclose(x[:, 1], 0)
    assert x[0, 2] == 0 and x[-1, 2] == pytest.approx(cyl.length)
    import felupe as fem

    region = fem.RegionQuadraticHexahedron(mesh)
    volume = math.pi * (2.7**2 - 0.95**2) * 38 + math.pi * 2.7**2 * 2
    assert region.dV.sum() == pytest.approx(volume, rel=0.03)  # polygonal section
    assert np.all(region.dV > 0)
    cavity_faces = fem.RegionQuadraticHexahedronBoundary(mesh, mask=cavity)
    area = 2 * math.pi * 0.95 * 38 + math.pi * 0.95**2  # walls and cap
    assert cavity_faces.dV.sum() == pytest.approx(area, rel=0.02)


def test_half_mesh_is_the_whole_one_on_one_side_of_the_bending_plane():
    cyl = Cylinder()
    whole, fibre_w, cavity_w = cylinder_mesh(cyl, "tiny")
    half, fibre_h, cavity_h = cylinder_mesh(cyl, "tiny", half=True)
    assert len(half.cells) * 2 == len(whole.cells)
    assert half.points[:, 1].min() == 0.0
    np.testing.assert_allclose(half.points[fibre_h], whole.points[fibre_w], atol=1e-12)
    # every node of the whole mesh with y >= 0 is a node of the half mesh, and no other
    upper = whole.points[whole.points[:, 1] >= -1e-12]
    assert len(upper) == len(half.points)
    key = np.round(half.points, 9)
    assert {tuple(p) for p in np.round(upper, 9)} == {tuple(p) for p in key}
    # and the cavity surface's nodes on that side are the half's
    assert cavity_h.sum() == np.count_nonzero(cavity_w & (whole.points[:, 1] >= -1e-12))


@pytest.mark.slow
def test_half_model_gives_the_whole_models_solution():
    """Geometry, clamp and load are symmetric about the bending plane: the half model
    (normal displacement held on the plane, half the fibre's stiffness) must give the
    whole model's deformed fibre, curvature and cavity radius, with about half the
    unknowns."""
    kwargs = dict(mesh="tiny", tolerance=1e-9)
    whole = calibrate([0.05], symmetry=False, **kwargs)
    half = calibrate([0.05], symmetry=True, **kwargs)
    assert half.symmetry and not whole.symmetry
    assert half.dofs < 0.6 * whole.dofs
    np.testing.assert_allclose(half.fibre, whole.fibre, rtol=0, atol=1e-9)
    assert half.curvature[0] == pytest.approx(whole.curvature[0], rel=1e-8)
    assert half.cavity_radius_change[0] == pytest.approx(whole.cavity_radius_change[0], rel=1e-8)
    assert abs(whole.fibre[0][:, 1]).max() < 1e-9  # the whole model stays symmetric
    assert half.to_dict()["model"].startswith("half")


def test_fem_small_pressure_cap_load_gives_small_strain_modulus(tmp_path):
    """Pressure on the cap only (the rod model's load): E(p -> 0) close to 3 mu."""
    mu = 0.826 / 3
    res = calibrate([0.01], shear_modulus=mu, mesh="tiny", cache=JsonCache(tmp_path), load="cap")
    assert res.effective_modulus[0] == pytest.approx(3 * mu, rel=0.10)
    assert res.fit_residual[0] < 1e-3
    again = calibrate([0.01], shear_modulus=mu, mesh="tiny", cache=JsonCache(tmp_path), load="cap")
    assert again.curvature[0] == res.curvature[0]  # from the cache


def test_fem_walls_and_cap_hardly_bend_at_small_pressure():
    """With the pressure on the walls too, a nearly incompressible closed tube does not
    lengthen to first order (Lamé: axial strain (1 - 2 nu) p ri^2 / (E (ro^2 - ri^2))),
    so the inextensible fibre has little to act against: the curvature is a small
    fraction of the rod model's. This is a model-error finding, see docs/calibration.md."""
    mu = 0.826 / 3
    res = calibrate([0.01], shear_modulus=mu, mesh="tiny")
    assert res.curvature[0] < 0.1 * res.analytical_curvature[0]


def test_cli_calibrate_fit_and_fem(tmp_path, capsys):
    import json

    from fluidrod.apps.cli import main

    lam = np.linspace(1.0, 2.0, 12)
    ux = tmp_path / "ux.csv"
    ux.write_text(
        "stretch,stress [kPa]\n"
        + "".join(
            f"{v},{1000 * s}\n"
            for v, s in zip(
                lam, nominal_stress("neo-hooke", [0.2753], "uniaxial", lam), strict=True
            )
        )
    )
    code = main(
        [
            "calibrate",
            "--fit",
            f"uniaxial={ux}",
            "--pressures",
            "0.1bar",
            "--load",
            "cap",
            "--cache",
            str(tmp_path / "cache"),
            "--out",
            str(tmp_path / "out"),
            "--json",
            "-q",
        ]
    )
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["material_fit"]["shear_modulus_MPa"] == pytest.approx(0.2753, rel=1e-6)
    assert (tmp_path / "out" / "modulus.csv").read_text().startswith("pressure [bar],modulus [MPa]")
    # the deformed fibre, node by node from the clamp to the tip, round-trips through CSV
    fibre = np.loadtxt(tmp_path / "out" / "fibre.csv", delimiter=",", skiprows=1)
    assert fibre.shape[1] == 5 and np.all(np.diff(fibre[:, 4]) > 0)
    assert fibre[0, 4] == pytest.approx(0.0, abs=1e-12)  # clamped
    bad = tmp_path / "bad.csv"
    bad.write_text("stretch,stress\n1,0\n1.1,0.1\n")
    assert main(["calibrate", "--fit", f"uniaxial={bad}"]) == 2


def test_cli_calibrate_without_the_fibre_hardly_bends(capsys):
    """The fibre makes the cylinder bend: with its axial stiffness set to almost nothing
    (--fibre-stiffness) the cap load bends it 100 times less than the rod model says."""
    import json

    from fluidrod.apps.cli import main

    args = ["calibrate", "--pressures", "0.1bar", "--load", "cap", "--json", "-q"]
    assert main([*args, "--fibre-stiffness", "1e-6 N"]) == 0
    data = json.loads(capsys.readouterr().out)["fem"]
    assert data["fibre_axial_stiffness_N"] == pytest.approx(1e-6)
    assert data["curvature_per_mm"][0] < 0.01 * data["analytical_curvature_per_mm"][0]
    assert data["model"].startswith("half")
    # --whole solves the whole cylinder: the same solution with more unknowns
    assert main([*args, "--fibre-stiffness", "1e-6 N", "--whole"]) == 0
    whole = json.loads(capsys.readouterr().out)["fem"]
    assert whole["model"] == "whole" and whole["dofs"] > 1.8 * data["dofs"]
    assert whole["curvature_per_mm"][0] == pytest.approx(data["curvature_per_mm"][0], rel=1e-5)
    assert main([*args, "--fibre-stiffness", "0 N"]) == 2
    assert main([*args, "--fibre-stiffness", "3"]) == 2  # no unit
    assert main([*args, "--tolerance", "0"]) == 2
    capsys.readouterr()


def test_fem_yeoh_without_stiffening_is_neo_hooke(tmp_path):
    mu = 0.826 / 3
    neo = calibrate([0.01], shear_modulus=mu, mesh="tiny", load="cap", cache=JsonCache(tmp_path))
    yeoh = calibrate(
        [0.01],
        mesh="tiny",
        load="cap",
        law=("yeoh", {"C10": mu / 2, "C20": 0.0, "C30": 0.0}),
        cache=JsonCache(tmp_path),
    )
    # the law is part of the cache key: the second run is not the first one's cache
    assert len(list(tmp_path.glob("calibration-*.json"))) == 2
    # felupe's Neo-Hooke and our closed-form Yeoh with C20 = C30 = 0, to the Newton tolerance
    assert yeoh.curvature[0] == pytest.approx(neo.curvature[0], rel=1e-4)
    assert yeoh.shear_modulus == pytest.approx(mu)


def test_fem_modulus_table_drives_the_rod_model(tmp_path):
    """The E(p) table that calibrate writes is read by design files and used by shape."""
    res = calibrate([0.01], mesh="tiny", load="cap", cache=JsonCache(tmp_path / "cache"))
    write_calibration(res, tmp_path)
    design = tmp_path / "d.toml"
    design.write_text(
        'kind = "straight"\nlength = "40 mm"\ncavity_radius = "0.95 mm"\n'
        'fibre_offset = "1.65 mm"\n[outer_radius]\ntip = "2.7 mm"\nbase = "2.7 mm"\n'
        '[material]\ntable_file = "modulus.csv"\n'
    )
    d = fr.load_design(design)
    sh = fr.shape(d.geometry, d.material, [0.01])
    # the rod model with the FEM's E(p) reproduces the FEM's curvature
    assert sh.curvature[0, 0] == pytest.approx(res.curvature[0], rel=1e-9)
    with pytest.raises(fr.InputError, match="outside the E"):
        fr.shape(d.geometry, d.material, [0.05])


@pytest.mark.parametrize("name", sorted(SILICONES))
def test_builtin_silicones_are_stable_and_state_their_modulus(name):
    model, params, source = SILICONES[name]
    m = MODELS[model]
    mu = m.shear_modulus(np.array([params[k] for k in m.parameters], dtype=float))
    # the small-strain slope of the uniaxial nominal stress is E = 3 mu
    lam = 1.0 + np.array([1e-5, 2e-5])
    slope = np.diff(nominal_stress(model, [params[k] for k in m.parameters], "uniaxial", lam))
    assert slope[0] / 1e-5 == pytest.approx(3 * mu, rel=1e-3)
    assert drucker_unstable(model, [params[k] for k in m.parameters]) == []
    assert len(source) > 40  # a source, or what it is built from, is stated


def test_shore_a40_law_has_the_papers_modulus_and_m4601_stiffening():
    _, like, _ = SILICONES["shore-a40-m4644-like"]
    _, m4601, _ = SILICONES["elastosil-m4601-yeoh"]
    assert 6 * like["C10"] == pytest.approx(0.826)
    assert like["C20"] / like["C10"] == pytest.approx(m4601["C20"] / m4601["C10"])


def test_symmetric_solver_matches_a_general_solve():
    pytest.importorskip("pypardiso", reason="the optional 'fast' extra")
    import scipy.sparse as sp
    from scipy.sparse.linalg import spsolve

    from fluidrod.calibration.fem import _SymmetricPardiso

    rng = np.random.default_rng(5)
    a = sp.random(300, 300, density=0.02, random_state=rng)
    spd = (a @ a.T + 300 * sp.eye(300)).tocsr()
    b = rng.normal(size=300)
    solver = _SymmetricPardiso(general=spsolve)
    for scale in (1.0, 2.0):  # a second matrix of the same pattern reuses the ordering
        np.testing.assert_allclose(solver(scale * spd, b), spsolve(scale * spd, b), rtol=1e-9)
    # SciPy drops entries that sum to zero: a matrix on part of the pattern is solved on
    # the master pattern without a new ordering
    upper_rows, upper_cols = sp.triu(spd, 1).nonzero()
    i, j = int(upper_rows[0]), int(upper_cols[0])
    fewer = spd.tolil()
    fewer[i, j] = fewer[j, i] = 0.0
    fewer = fewer.tocsr()
    fewer.eliminate_zeros()
    assert fewer.nnz == spd.nnz - 2
    np.testing.assert_allclose(solver(fewer, b), spsolve(fewer, b), rtol=1e-9)
    assert solver.orderings == 1
    # back to the whole pattern: still no new ordering
    np.testing.assert_allclose(solver(3.0 * spd, b), spsolve(3.0 * spd, b), rtol=1e-9)
    assert solver.orderings == 1
    # new entries grow the master pattern: one new ordering, then reused again
    dense = spd.toarray()
    i, j = map(int, np.argwhere(np.triu(dense == 0.0, 1))[0])
    more = spd.tolil()
    more[i, j] = more[j, i] = 0.5
    more = more.tocsr()
    for scale in (1.0, 2.0):
        np.testing.assert_allclose(solver(scale * more, b), spsolve(scale * more, b), rtol=1e-9)
    assert solver.orderings == 2
    np.testing.assert_allclose(solver(fewer, b), spsolve(fewer, b), rtol=1e-9)
    assert solver.orderings == 2
    # an unsymmetric matrix after symmetric ones (the cap-only pressure is symmetric at
    # 0 bar only) goes to the general solver: every matrix is checked
    nonsym = (spd + sp.triu(a, 1)).tocsr()
    calls = []

    def general(m, rhs):
        calls.append(m.shape)
        return spsolve(m, rhs)

    solver._general = general
    np.testing.assert_allclose(solver(nonsym, b), spsolve(nonsym, b), rtol=1e-9)
    assert calls == [(300, 300)]
    # so does a slightly unsymmetric one (the cap-only tangent's skew part is 2.5e-8 of it)
    slightly = (spd + 1e-8 * abs(spd).max() * sp.triu(a, 1)).tocsr()
    solver(slightly, b)
    assert len(calls) == 2
    solver.release()


def test_closed_form_yeoh_equals_automatic_differentiation():
    """Stress and tangent of the closed-form Yeoh against felupe's tensortrax version."""
    fem = pytest.importorskip("felupe")
    from fluidrod.calibration.fem import _isochoric_yeoh

    rng = np.random.default_rng(11)
    # more cells than felupe's chunk of cells, so that chunked evaluation is covered
    f = np.eye(3)[:, :, None, None] + 0.1 * rng.normal(size=(3, 3, 4, 3000))
    state = np.zeros((0, 4, 3000))
    ours = _isochoric_yeoh(fem, 0.14, 0.025, 0.003)
    ad = fem.Hyperelastic(fem.yeoh, C10=0.14, C20=0.025, C30=0.003)
    for a, b in ((ours.gradient, ad.gradient), (ours.hessian, ad.hessian)):
        x, y = a([f, state])[0], b([f, state])[0]
        assert np.abs(x - y).max() <= 1e-10 * np.abs(y).max()


def test_soft_strip_is_no_inextensible_fibre():
    """A strip only 3 times as stiff as the silicone stretches: the rod bends far less than
    with the (inextensible) truss fibre, which the rod model assumes."""
    mu = 0.826 / 3
    truss = calibrate([0.01], shear_modulus=mu, mesh="tiny", load="cap")
    strip = calibrate(
        [0.01], shear_modulus=mu, mesh="tiny", load="cap", fibre="strip", strip_stiffness=3.0
    )
    assert strip.effective_modulus[0] > 2 * truss.effective_modulus[0]
    with pytest.raises(fr.InputError, match="strip_stiffness"):
        calibrate([0.01], mesh="tiny", fibre="strip", strip_stiffness=1.0)


def test_path_predictor_same_solution_in_fewer_iterations():
    """One 0 -> 1 bar increment from rest: felupe's first tangent (the new pressure's load
    stiffness with the unloaded wall) is indefinite; starting from the path's tangent
    reaches the same equilibrium in fewer Newton iterations."""
    kwargs = {"mesh": "tiny", "quadrature": "reduced", "max_step": 0.1}
    plain = calibrate([0.1], path_predictor=False, **kwargs)
    predicted = calibrate([0.1], **kwargs)
    assert predicted.curvature[0] == pytest.approx(plain.curvature[0], rel=1e-5)
    assert predicted.cavity_radius_change[0] == pytest.approx(
        plain.cavity_radius_change[0], rel=1e-5
    )
    assert predicted.newton_iterations[0] < plain.newton_iterations[0]


@pytest.mark.slow
def test_reduced_quadrature_has_spurious_unstable_modes_at_large_pressure():
    """Under the large wall stresses of 2 bar (Shore A 40 law), the reduced-integrated
    20-node brick's tangent has negative eigenvalues at the converged state (hourglass
    modes: the equilibrium found is unstable and need not be unique); with full
    quadrature it is positive definite. PARDISO's inertia reports it per pressure."""
    pytest.importorskip("pypardiso", reason="the inertia comes from the 'fast' extra")
    model, params, _ = SILICONES["shore-a40-m4644-like"]
    kwargs = {"mesh": "tiny", "law": (model, params), "max_step": 0.1}
    reduced = calibrate([0.2], quadrature="reduced", **kwargs)
    full = calibrate([0.2], quadrature="full", **kwargs)
    assert reduced.negative_eigenvalues[0] > 0
    np.testing.assert_array_equal(reduced.unstable_pressures, [0.2])
    assert full.negative_eigenvalues == (0,)
    assert full.unstable_pressures.size == 0
    # the curvature hardly shows it on this mesh (the coarse one: two equilibria at 4 bar)
    assert reduced.curvature[0] == pytest.approx(full.curvature[0], rel=2e-3)


def test_every_measured_silicone_file_reads_as_published(capsys):
    """The Soft Robotics Materials Database's files, as published: fitted without the
    FEM, with the keys of --json."""
    import json
    from pathlib import Path

    from fluidrod.apps.cli import main

    # the copies in tests/data (with the database's README: source and licence)
    folder = Path(__file__).resolve().parent / "data" / "soft-robotics-materials-database"
    shipped = Path(fr.__file__).parent / "data" / "SortaClear 40.csv"
    files = sorted(folder.glob("*.csv"))
    assert len(files) == 4
    for path in [*files, shipped]:
        assert (
            main(
                [
                    "calibrate",
                    "--fit",
                    f"uniaxial={path}",
                    "--model",
                    "yeoh",
                    "--fit-only",
                    "--json",
                ]
            )
            == 0
        )
        out = json.loads(capsys.readouterr().out)
        assert set(out["parameters_MPa"]) == {"C10", "C20", "C30"}
        assert set(out["standard_errors_MPa"]) == {"C10", "C20", "C30"}
        assert out["model"] == "yeoh" and out["rms_MPa"] >= 0
        assert 0.3 < out["small_strain_E_MPa"] < 1.5  # Shore 20-44 A silicones
        assert out["data"]["uniaxial"]["points"] > 50


def test_builtin_sortaclear_is_the_fit_of_the_shipped_file():
    from pathlib import Path

    from fluidrod.calibration.hyperelastic import SILICONES, fit_material
    from fluidrod.io.testdata import read_test_data

    data = read_test_data(Path(fr.__file__).parent / "data" / "SortaClear 40.csv").limited(3.0)
    fit = fit_material("yeoh", {"uniaxial": (data.stretch, data.stress)})
    model, params, _ = SILICONES["sortaclear-40"]
    assert model == "yeoh"
    for key, value in params.items():
        assert fit.parameters[key] == pytest.approx(value, rel=1e-6, abs=1e-10)
    assert fit.youngs_modulus == pytest.approx(0.826, abs=5e-4)
    assert data.metadata["Material"] == "SortaClear40" and data.metadata["Standard"] == "ASTM D412"


def test_plain_csv_with_units_and_strain_in_percent(tmp_path):
    from fluidrod.io.testdata import read_test_data

    path = tmp_path / "ux.csv"
    path.write_text("strain [%],stress [kPa]\n0,0\n10,80\n20,150\n50,320\n")
    data = read_test_data(path)
    assert data.stretch == pytest.approx([1.0, 1.1, 1.2, 1.5])
    assert data.stress == pytest.approx([0.0, 0.08, 0.15, 0.32])
    path.write_text("true strain,true stress [MPa]\n0,0\n0.1,0.1\n0.2,0.25\n")
    data = read_test_data(path)
    assert data.stretch == pytest.approx(np.exp([0, 0.1, 0.2]))
    assert data.stress == pytest.approx(np.array([0, 0.1, 0.25]) / np.exp([0, 0.1, 0.2]))
