"""fluidrod: fluid-mechanical compliant bending actuators.

Analysis, synthesis, scaling and insertion planning of silicone rods with a cavity and
an embedded inextensible fibre, after Zentner, Griebel, Hügl, *Fluid-mechanical
compliant actuator for the insertion of a cochlear implant electrode carrier*,
Mechanism and Machine Theory 142 (2019) 103590.

Units: mm, N, MPa (pressures in the API are MPa; 1 bar = 0.1 MPa = ``fluidrod.BAR``).

>>> import fluidrod as fr
>>> design = fr.load_design("paper-curved")
>>> sh = fr.shape(design.geometry, design.material, [0.0, 6 * fr.BAR])
>>> round(float(sh.tip_angle[0]), 3)   # unpressurised: the pre-curve's turn (rad)
2.546
"""

from fluidrod._version import __version__
from fluidrod.anatomy.cochlea import Anatomy, escude_anatomy, polynomial_wall
from fluidrod.anatomy.wallfit import WallFit, anatomy_from_points, fit_wall
from fluidrod.design.synthesis import SynthesisResult, exact_radius, synthesize
from fluidrod.errors import (
    AnatomyError,
    DesignError,
    FluidrodError,
    InputError,
    UnreachableTargetError,
)
from fluidrod.io.anatomy_file import get_anatomy, load_anatomy_file, read_wall_points, save_anatomy
from fluidrod.io.designfile import builtin_designs, design_to_toml, load_design, save_design
from fluidrod.model.design import Design
from fluidrod.model.geometry import (
    CarrierGeometry,
    ConicalProfile,
    ConstantCurvature,
    PolynomialCurvature,
    TabulatedCurvature,
    TabulatedProfile,
    ZeroCurvature,
    pressure_moment,
    second_moment_of_area,
)
from fluidrod.model.material import ConstantModulus, TabulatedModulus
from fluidrod.model.rod import Shape, conical_pressure_angle, shape
from fluidrod.numerics.curves import PlanarCurve, WallDistance, integrate_tangent
from fluidrod.planning.insertion import InsertionPlan, InsertionStep, plan_insertion
from fluidrod.units import BAR, parse_quantity

__all__ = [
    "BAR",
    "Anatomy",
    "AnatomyError",
    "CarrierGeometry",
    "ConicalProfile",
    "ConstantCurvature",
    "ConstantModulus",
    "Design",
    "DesignError",
    "FluidrodError",
    "InputError",
    "InsertionPlan",
    "InsertionStep",
    "PlanarCurve",
    "PolynomialCurvature",
    "Shape",
    "SynthesisResult",
    "TabulatedCurvature",
    "TabulatedModulus",
    "TabulatedProfile",
    "UnreachableTargetError",
    "WallDistance",
    "WallFit",
    "ZeroCurvature",
    "__version__",
    "anatomy_from_points",
    "builtin_designs",
    "conical_pressure_angle",
    "design_to_toml",
    "escude_anatomy",
    "exact_radius",
    "fit_wall",
    "get_anatomy",
    "integrate_tangent",
    "load_anatomy_file",
    "load_design",
    "parse_quantity",
    "plan_insertion",
    "polynomial_wall",
    "pressure_moment",
    "read_wall_points",
    "save_anatomy",
    "save_design",
    "second_moment_of_area",
    "shape",
    "synthesize",
]
