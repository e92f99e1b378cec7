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

import importlib
from typing import TYPE_CHECKING, Any

from fluidrod._version import __version__

if TYPE_CHECKING:  # the names as imported eagerly, for type checkers and IDEs
    from fluidrod.anatomy.cochlea import Anatomy, escude_anatomy, polynomial_wall
    from fluidrod.anatomy.depth import angular_depth
    from fluidrod.anatomy.lumen import InsertionPlane, Lumen
    from fluidrod.anatomy.lumen_anatomy import anatomy_from_lumen
    from fluidrod.anatomy.wallfit import WallFit, anatomy_from_points, fit_wall, plane_of_points
    from fluidrod.design.designer import DesignResult, design_carrier
    from fluidrod.design.in_lumen import design_in_lumen
    from fluidrod.design.robust import RobustDesign, design_robust
    from fluidrod.design.synthesis import SynthesisResult, exact_radius, synthesize
    from fluidrod.design.to_depth import design_to_depth
    from fluidrod.errors import (
        AnatomyError,
        DesignError,
        FluidrodError,
        InputError,
        UnreachableTargetError,
    )
    from fluidrod.io.anatomy_file import (
        get_anatomy,
        load_anatomy_file,
        read_wall_points,
        read_walls_in_plane,
        save_anatomy,
    )
    from fluidrod.io.designfile import builtin_designs, design_to_toml, load_design, save_design
    from fluidrod.io.lumen_file import import_cochlea
    from fluidrod.io.point_lists import read_point_list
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
    from fluidrod.planning.clearance3d import (
        PlanClearance3D,
        best_insertion_plane,
        plan_clearance_3d,
    )
    from fluidrod.planning.insertion import InsertionPlan, InsertionStep, plan_insertion
    from fluidrod.planning.out_of_plane import out_of_plane_response
    from fluidrod.planning.schedule import Schedule, operating_schedule
    from fluidrod.planning.sensitivity import ToleranceAdvice, tolerance_advice
    from fluidrod.planning.uncertainty import Robustness, Uncertainty, plan_robustness
    from fluidrod.planning.walls import WallTables
    from fluidrod.units import BAR, parse_quantity

#: the public API: each name and the module it is imported from on first use, so that
#: ``import fluidrod`` (and the command line's start, which installs its interrupt
#: handling before anything heavy is imported) does not import NumPy, SciPy and the
#: model up front
_API = {
    "Lumen": "fluidrod.anatomy.lumen",
    "InsertionPlane": "fluidrod.anatomy.lumen",
    "anatomy_from_lumen": "fluidrod.anatomy.lumen_anatomy",
    "import_cochlea": "fluidrod.io.lumen_file",
    "PlanClearance3D": "fluidrod.planning.clearance3d",
    "plan_clearance_3d": "fluidrod.planning.clearance3d",
    "best_insertion_plane": "fluidrod.planning.clearance3d",
    "out_of_plane_response": "fluidrod.planning.out_of_plane",
    "design_carrier": "fluidrod.design.designer",
    "design_robust": "fluidrod.design.robust",
    "design_in_lumen": "fluidrod.design.in_lumen",
    "RobustDesign": "fluidrod.design.robust",
    "design_to_depth": "fluidrod.design.to_depth",
    "angular_depth": "fluidrod.anatomy.depth",
    "operating_schedule": "fluidrod.planning.schedule",
    "Schedule": "fluidrod.planning.schedule",
    "tolerance_advice": "fluidrod.planning.sensitivity",
    "ToleranceAdvice": "fluidrod.planning.sensitivity",
    "DesignResult": "fluidrod.design.designer",
    "plan_robustness": "fluidrod.planning.uncertainty",
    "Robustness": "fluidrod.planning.uncertainty",
    "Uncertainty": "fluidrod.planning.uncertainty",
    "WallTables": "fluidrod.planning.walls",
    "Anatomy": "fluidrod.anatomy.cochlea",
    "anatomy_from_points": "fluidrod.anatomy.wallfit",
    "AnatomyError": "fluidrod.errors",
    "BAR": "fluidrod.units",
    "builtin_designs": "fluidrod.io.designfile",
    "CarrierGeometry": "fluidrod.model.geometry",
    "conical_pressure_angle": "fluidrod.model.rod",
    "ConicalProfile": "fluidrod.model.geometry",
    "ConstantCurvature": "fluidrod.model.geometry",
    "ConstantModulus": "fluidrod.model.material",
    "Design": "fluidrod.model.design",
    "design_to_toml": "fluidrod.io.designfile",
    "DesignError": "fluidrod.errors",
    "escude_anatomy": "fluidrod.anatomy.cochlea",
    "exact_radius": "fluidrod.design.synthesis",
    "fit_wall": "fluidrod.anatomy.wallfit",
    "FluidrodError": "fluidrod.errors",
    "get_anatomy": "fluidrod.io.anatomy_file",
    "InputError": "fluidrod.errors",
    "InsertionPlan": "fluidrod.planning.insertion",
    "InsertionStep": "fluidrod.planning.insertion",
    "integrate_tangent": "fluidrod.numerics.curves",
    "load_anatomy_file": "fluidrod.io.anatomy_file",
    "load_design": "fluidrod.io.designfile",
    "parse_quantity": "fluidrod.units",
    "plan_insertion": "fluidrod.planning.insertion",
    "PlanarCurve": "fluidrod.numerics.curves",
    "polynomial_wall": "fluidrod.anatomy.cochlea",
    "PolynomialCurvature": "fluidrod.model.geometry",
    "pressure_moment": "fluidrod.model.geometry",
    "read_wall_points": "fluidrod.io.anatomy_file",
    "read_walls_in_plane": "fluidrod.io.anatomy_file",
    "read_point_list": "fluidrod.io.point_lists",
    "plane_of_points": "fluidrod.anatomy.wallfit",
    "save_anatomy": "fluidrod.io.anatomy_file",
    "save_design": "fluidrod.io.designfile",
    "second_moment_of_area": "fluidrod.model.geometry",
    "Shape": "fluidrod.model.rod",
    "shape": "fluidrod.model.rod",
    "SynthesisResult": "fluidrod.design.synthesis",
    "synthesize": "fluidrod.design.synthesis",
    "TabulatedCurvature": "fluidrod.model.geometry",
    "TabulatedModulus": "fluidrod.model.material",
    "TabulatedProfile": "fluidrod.model.geometry",
    "UnreachableTargetError": "fluidrod.errors",
    "WallDistance": "fluidrod.numerics.curves",
    "WallFit": "fluidrod.anatomy.wallfit",
    "ZeroCurvature": "fluidrod.model.geometry",
}

#: the subpackages, importable as attributes (``fr.planning.insertion``)
_SUBPACKAGES = {"anatomy", "apps", "calibration", "design", "io", "model", "numerics", "planning"}


def __getattr__(name: str) -> Any:
    if name in _API:
        value = getattr(importlib.import_module(_API[name]), name)
        globals()[name] = value
        return value
    if name in _SUBPACKAGES:
        return importlib.import_module(f"fluidrod.{name}")
    raise AttributeError(f"module 'fluidrod' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_API, *_SUBPACKAGES])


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
    "DesignResult",
    "FluidrodError",
    "InputError",
    "InsertionPlan",
    "InsertionPlane",
    "InsertionStep",
    "Lumen",
    "PlanClearance3D",
    "PlanarCurve",
    "PolynomialCurvature",
    "RobustDesign",
    "Robustness",
    "Schedule",
    "Shape",
    "SynthesisResult",
    "TabulatedCurvature",
    "TabulatedModulus",
    "TabulatedProfile",
    "ToleranceAdvice",
    "Uncertainty",
    "UnreachableTargetError",
    "WallDistance",
    "WallFit",
    "WallTables",
    "ZeroCurvature",
    "__version__",
    "anatomy_from_lumen",
    "anatomy_from_points",
    "angular_depth",
    "best_insertion_plane",
    "builtin_designs",
    "conical_pressure_angle",
    "design_carrier",
    "design_in_lumen",
    "design_robust",
    "design_to_depth",
    "design_to_toml",
    "escude_anatomy",
    "exact_radius",
    "fit_wall",
    "get_anatomy",
    "import_cochlea",
    "integrate_tangent",
    "load_anatomy_file",
    "load_design",
    "operating_schedule",
    "out_of_plane_response",
    "parse_quantity",
    "plan_clearance_3d",
    "plan_insertion",
    "plan_robustness",
    "plane_of_points",
    "polynomial_wall",
    "pressure_moment",
    "read_point_list",
    "read_wall_points",
    "read_walls_in_plane",
    "save_anatomy",
    "save_design",
    "second_moment_of_area",
    "shape",
    "synthesize",
    "tolerance_advice",
]
