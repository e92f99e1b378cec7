r"""Hyperelastic material laws and their fit to test data (docs/calibration.md, step 1).

Incompressible isotropic models; stresses are **nominal** (force per undeformed area,
MPa) as functions of the stretch ``λ`` in the three standard tests:

* uniaxial tension: ``λ1 = λ, λ2 = λ3 = λ^(-1/2)``;
* equibiaxial tension: ``λ1 = λ2 = λ, λ3 = λ^(-2)``;
* pure (planar) shear: ``λ1 = λ, λ2 = 1, λ3 = 1/λ``.

With ``σ3 = 0``, ``σ1 = λ1 ∂W/∂λ1 − λ3 ∂W/∂λ3`` and ``P1 = σ1 / λ1``. For invariant-based
models this is :math:`P_1 = 2(\lambda_1^2 - \lambda_3^2)(W_1 + \lambda_2^2 W_2)/\lambda_1`.
The small-strain shear modulus ``μ`` and Young's modulus ``E = 3μ`` follow from the
parameters.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from fluidrod.errors import InputError

__all__ = [
    "MODELS",
    "SILICONES",
    "FitResult",
    "HyperelasticModel",
    "drucker_unstable",
    "fit_material",
    "law_shear_modulus",
    "nominal_stress",
]

FloatArray = NDArray[np.float64]
TESTS = ("uniaxial", "biaxial", "shear")


def _stretches(test: str, lam: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    if test == "uniaxial":
        return lam, lam**-0.5, lam**-0.5
    if test == "biaxial":
        return lam, lam, lam**-2.0
    if test == "shear":
        return lam, np.ones_like(lam), 1.0 / lam
    raise InputError(f"test: {test!r}; expected one of {', '.join(TESTS)}")


def _invariant_stress(w1: Callable, w2: Callable) -> Callable:
    def stress(params: FloatArray, test: str, lam: FloatArray) -> FloatArray:
        l1, l2, l3 = _stretches(test, lam)
        i1 = l1**2 + l2**2 + l3**2
        return 2.0 * (l1**2 - l3**2) * (w1(params, i1) + l2**2 * w2(params, i1)) / l1

    return stress


def _ogden_stress(params: FloatArray, test: str, lam: FloatArray) -> FloatArray:
    l1, _, l3 = _stretches(test, lam)
    mus, alphas = params[0::2], params[1::2]
    sigma = sum(m * (l1**a - l3**a) for m, a in zip(mus, alphas, strict=True))
    return sigma / l1


@dataclass(frozen=True)
class HyperelasticModel:
    """A material law: parameter names, nominal stress, and ``μ`` from the parameters."""

    name: str
    parameters: tuple[str, ...]
    stress: Callable[[FloatArray, str, FloatArray], FloatArray] = field(repr=False)
    shear_modulus: Callable[[FloatArray], float] = field(repr=False)
    initial: tuple[float, ...] = ()


MODELS: dict[str, HyperelasticModel] = {
    "neo-hooke": HyperelasticModel(
        "neo-hooke",
        ("mu",),
        _invariant_stress(lambda p, i1: 0.5 * p[0], lambda p, i1: 0.0 * i1),
        lambda p: float(p[0]),
        (0.3,),
    ),
    "mooney-rivlin": HyperelasticModel(
        "mooney-rivlin",
        ("C10", "C01"),
        _invariant_stress(lambda p, i1: p[0] + 0.0 * i1, lambda p, i1: p[1] + 0.0 * i1),
        lambda p: float(2 * (p[0] + p[1])),
        (0.1, 0.05),
    ),
    "yeoh": HyperelasticModel(
        "yeoh",
        ("C10", "C20", "C30"),
        _invariant_stress(
            lambda p, i1: p[0] + 2 * p[1] * (i1 - 3) + 3 * p[2] * (i1 - 3) ** 2,
            lambda p, i1: 0.0 * i1,
        ),
        lambda p: float(2 * p[0]),
        (0.15, 0.0, 0.0),
    ),
    "ogden": HyperelasticModel(
        "ogden",
        ("mu1", "alpha1", "mu2", "alpha2"),
        _ogden_stress,
        lambda p: float(0.5 * np.sum(p[0::2] * p[1::2])),
        (0.3, 2.0, 0.01, -2.0),
    ),
}


#: Built-in silicones: (model, parameters in MPa, source).
SILICONES: dict[str, tuple[str, dict[str, float], str]] = {
    "elastosil-m4644-paper": (
        "neo-hooke",
        {"mu": 0.826 / 3.0},
        "Neo-Hooke with the small-strain modulus E = 0.826 MPa that Zentner, Griebel, Hügl "
        "(2019) use for Elastosil M4644 (Shore A 40), from their reference [43]; Gent's "
        "hardness relation (1958) would give about 1.70 MPa for Shore A 40",
    ),
    "elastosil-m4601-yeoh": (
        "yeoh",
        {"C10": 0.11, "C20": 0.02, "C30": 0.0},
        "Yeoh law of Elastosil M4601 (Shore A 28) from Polygerinos, Wang, Overvelde, "
        "Galloway, Wood, Bertoldi, Walsh, 'Modeling of soft fiber-reinforced bending "
        "actuators', IEEE Trans. Robotics 31(3) (2015) 778-789: C10 = 0.11 MPa, "
        "C20 = 0.02 MPa; small-strain E = 6 C10 = 0.66 MPa",
    ),
    "sortaclear-40": (
        "yeoh",
        {"C10": 0.137692092349, "C20": 0.00619441049278, "C30": -6.86924628254e-05},
        "Measured: Yeoh law fitted (least squares, stretches 1.04-3) to the uniaxial test of "
        "Smooth-On SortaClear 40 (Shore 40 A, the paper's hardness) in the Soft Robotics "
        "Materials Database (Marechal et al., Soft Robotics 8(3) 2021 284-297; ODbL 1.0 / "
        "DbCL 1.0), shipped as fluidrod/data/SortaClear 40.csv; small-strain "
        "E = 6 C10 = 0.826 MPa, rms 0.0013 MPa. Not Elastosil M4644, but of its hardness",
    ),
    "shore-a40-m4644-like": (
        "yeoh",
        {"C10": 0.826 / 6.0, "C20": 0.826 / 6.0 * 0.02 / 0.11, "C30": 0.0},
        "Our construction, not a measurement: the Yeoh law of Elastosil M4601 (Polygerinos "
        "et al. 2015, C20/C10 = 0.02/0.11) scaled to the small-strain E = 0.826 MPa the "
        "paper uses for Elastosil M4644 (Shore A 40): C10 = 0.1377 MPa, C20 = 0.0250 MPa. "
        "It assumes M4644 stiffens like M4601; replace it by a fit to measured data",
    ),
}


def nominal_stress(model: str, params: ArrayLike, test: str, stretch: ArrayLike) -> FloatArray:
    """Nominal stress (MPa) of ``model`` with ``params`` (MPa, dimensionless exponents)."""
    m = _model(model)
    return m.stress(np.asarray(params, dtype=float), test, np.asarray(stretch, dtype=float))


def _model(name: str) -> HyperelasticModel:
    if name not in MODELS:
        raise InputError(f"model: {name!r}; expected one of {', '.join(MODELS)}")
    return MODELS[name]


def law_shear_modulus(model: str, parameters: dict[str, float]) -> float:
    """Small-strain shear modulus ``μ`` (MPa) of ``model`` with named ``parameters`` (MPa)."""
    m = _model(model)
    missing = [k for k in m.parameters if k not in parameters]
    if missing:
        raise InputError(f"law: {model} needs the parameters {', '.join(missing)}")
    return m.shear_modulus(np.array([parameters[k] for k in m.parameters], dtype=float))


def drucker_unstable(
    model: str, params: ArrayLike, stretch_range: tuple[float, float] = (0.5, 3.0)
) -> list[str]:
    """Where the law loses Drucker stability along the three tests (dP/dλ <= 0).

    Checked on 400 stretches per test over ``stretch_range``; returns messages, empty if
    stable. (Monotone nominal stress in the standard tests is the practical form of
    Drucker's condition used by FE codes for incompressible fits.)
    """
    lam = np.linspace(*stretch_range, 400)
    out = []
    for test in TESTS:
        p = nominal_stress(model, params, test, lam)
        slope = np.gradient(p, lam)
        bad = slope <= 0
        if np.any(bad):
            out.append(f"{test}: unstable (dP/dλ <= 0) from λ = {lam[np.argmax(bad)]:.3g}")
    return out


@dataclass(frozen=True)
class FitResult:
    """A fitted law with uncertainties (MPa; exponents dimensionless)."""

    model: str
    parameters: dict[str, float]
    standard_errors: dict[str, float]
    shear_modulus: float
    youngs_modulus: float
    rms_residual: float
    residuals: dict[str, FloatArray]
    warnings: tuple[str, ...]
    stretch_range: tuple[float, float]

    def to_dict(self) -> dict:
        return {
            "model": self.model,
            "parameters": self.parameters,
            "standard_errors": self.standard_errors,
            "shear_modulus_MPa": self.shear_modulus,
            "youngs_modulus_MPa": self.youngs_modulus,
            "rms_residual_MPa": self.rms_residual,
            "warnings": list(self.warnings),
            "data_stretch_range": list(self.stretch_range),
        }


def fit_material(
    model: str,
    data: dict[str, tuple[ArrayLike, ArrayLike]],
    *,
    stability_range: tuple[float, float] = (0.5, 3.0),
) -> FitResult:
    """Least-squares fit of ``model`` to test data ``{test: (stretch, nominal stress MPa)}``.

    Tests are ``uniaxial``, ``biaxial``, ``shear``; any subset, fitted jointly.
    Standard errors from the Jacobian at the optimum,
    ``sqrt(diag(s² (JᵀJ)⁻¹))`` with ``s²`` the residual variance. Warns if the law is
    Drucker-unstable inside ``stability_range`` (beyond the data, the classic trap of
    higher-order fits).
    """
    m = _model(model)
    if not data:
        raise InputError("fit: no test data")
    series = {}
    for test, (lam, stress) in data.items():
        lam = np.asarray(lam, dtype=float)
        stress = np.asarray(stress, dtype=float)
        if test not in TESTS:
            raise InputError(f"fit: unknown test {test!r}; expected {', '.join(TESTS)}")
        if lam.shape != stress.shape or lam.size < 2 or not np.all(np.isfinite(lam * stress)):
            raise InputError(f"fit: {test} data must be two equal-length finite columns")
        if np.any(lam <= 0):
            raise InputError(f"fit: {test} stretches must be positive")
        series[test] = (lam, stress)
    count = sum(v[0].size for v in series.values())
    if count <= len(m.parameters):
        raise InputError(f"fit: {count} points for {len(m.parameters)} parameters")

    def residual(p: FloatArray) -> FloatArray:
        return np.concatenate([m.stress(p, t, lam) - s for t, (lam, s) in series.items()])

    result = least_squares(
        residual,
        np.array(m.initial, dtype=float),
        method="lm",
        xtol=1e-14,
        ftol=1e-14,
        gtol=1e-14,
        max_nfev=20000,
    )
    p = result.x
    dof = max(count - len(p), 1)
    s2 = float(np.sum(result.fun**2)) / dof
    try:
        cov = s2 * np.linalg.inv(result.jac.T @ result.jac)
        errors = np.sqrt(np.abs(np.diag(cov)))
    except np.linalg.LinAlgError:
        errors = np.full(len(p), math.inf)
    mu = m.shear_modulus(p)
    lam_all = np.concatenate([v[0] for v in series.values()])
    warnings = drucker_unstable(model, p, stability_range)
    if mu <= 0:
        warnings.append(f"small-strain shear modulus {mu:.4g} MPa is not positive")
    res = {t: m.stress(p, t, lam) - s for t, (lam, s) in series.items()}
    return FitResult(
        model=model,
        parameters=dict(zip(m.parameters, map(float, p), strict=True)),
        standard_errors=dict(zip(m.parameters, map(float, errors), strict=True)),
        shear_modulus=mu,
        youngs_modulus=3.0 * mu,
        rms_residual=float(np.sqrt(np.mean(result.fun**2))),
        residuals=res,
        warnings=tuple(warnings),
        stretch_range=(float(lam_all.min()), float(lam_all.max())),
    )


def fit_summary_rows(results: Sequence[FitResult]) -> list[list[object]]:
    return [
        [r.model, r.shear_modulus, r.youngs_modulus, r.rms_residual, "; ".join(r.warnings)]
        for r in results
    ]
