"""A carrier design: geometry, material and what it was designed for.

Lengths in mm, pressures and moduli in MPa.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from fluidrod.errors import DesignError
from fluidrod.model.geometry import CarrierGeometry
from fluidrod.model.material import ConstantModulus, Material
from fluidrod.units import BAR

__all__ = ["Design"]


@dataclass(frozen=True, repr=False)
class Design:
    """A named carrier design.

    Attributes
    ----------
    name : str
    geometry : CarrierGeometry
    material : Material
    scale : float
        Model scale relative to the patient (1.0 is 1:1, 9.5 the paper's demonstrator).
    design_pressure : float or None
        Pressure the carrier was designed for (MPa); also the default upper bound of
        insertion pressures (the pressure source and seals, the insertion procedure).
    target_offset : float or None
        ``a``: distance of the fibre from the inner wall at the stylet tip (mm).
    anatomy : str or None
        Name or path of the anatomy it was designed for.
    description : str
    insertion_plane : (float, float) or None
        The bending plane its 3D design chose in the lumen of ``anatomy``: the plane's
        height (mm, 1:1, along the lumen's CCS z at the stylet tip) and its roll about
        the trajectory (rad); None: none chosen (the default plane through the stylet
        tip at the lumen's centre line).
    """

    name: str
    geometry: CarrierGeometry
    material: Material
    scale: float = 1.0
    design_pressure: float | None = None
    target_offset: float | None = None
    anatomy: str | None = None
    description: str = ""
    insertion_plane: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not (self.scale > 0 and math.isfinite(self.scale)):
            raise DesignError(f"scale: {self.scale!r}; expected a positive number")
        if self.design_pressure is not None and not self.design_pressure > 0:
            raise DesignError(f"design_pressure: {self.design_pressure * 10:g} bar; expected > 0")
        if self.target_offset is not None and not self.target_offset >= 0:
            raise DesignError(f"target_offset: {self.target_offset:g} mm; expected >= 0")
        if self.insertion_plane is not None and not all(map(math.isfinite, self.insertion_plane)):
            raise DesignError(f"insertion_plane: {self.insertion_plane!r}; expected finite numbers")

    def validity_warnings(self) -> list[str]:
        """Where the design lies outside what the model is meant for (each a sentence):
        a carrier longer than 60 mm at 1:1 (a cochlea's two turns are about 40 mm of
        lateral wall, Escudé 2006)."""
        out = []
        limit = 60.0 * self.scale
        if self.length > limit:
            out.append(
                f"{self.name}: length {self.length:g} mm is more than 60 mm at 1:1 "
                f"({limit:g} mm at {self.scale:g}:1), beyond a cochlea's two turns"
            )
        return out

    @property
    def kind(self) -> str:
        return self.geometry.kind

    @property
    def length(self) -> float:
        return self.geometry.length

    def scaled(self, factor: float, name: str | None = None) -> Design:
        """The geometrically similar design (all lengths times ``factor``, the scaling rule).

        The material and the pressures do not change; nor do the shapes' angles.
        """
        return replace(
            self,
            name=name or self.name,
            geometry=self.geometry.scaled(factor),
            scale=self.scale * factor,
            target_offset=None if self.target_offset is None else self.target_offset * factor,
        )

    def __repr__(self) -> str:
        r = self.geometry.radius([0.0, self.length])
        pressure = "" if self.design_pressure is None else f", {self.design_pressure / BAR:g} bar"
        return (
            f"Design({self.name!r}, {self.kind}, {self.length:.4g} mm at {self.scale:g}:1, "
            f"radius {r[0]:.3g}-{r[1]:.3g} mm{pressure})"
        )

    def _repr_html_(self) -> str:
        from fluidrod.display import html_table

        rows = [(k, v) for k, v in self.summary().items() if not isinstance(v, (dict, list))]
        return html_table(["", ""], rows, caption=repr(self))

    def to_dict(self) -> dict:
        """The whole design as the design file holds it (JSON- and TOML-ready): lengths as
        ``"... mm"``, pressures as ``"... bar"``, the profile, curvature and material as
        tables; :func:`fluidrod.io.designfile.design_from_dict` reads it back."""
        g = self.geometry
        out: dict = {
            "name": self.name,
            "kind": g.kind,
            "length": f"{g.length:.12g} mm",
            "cavity_radius": f"{g.cavity_radius:.12g} mm",
            "fibre_offset": f"{g.fibre_offset:.12g} mm",
            "min_wall_thickness": f"{g.min_wall_thickness:.12g} mm",
            "scale": float(self.scale),
        }
        if self.design_pressure is not None:
            out["design_pressure"] = f"{self.design_pressure / BAR:.12g} bar"
        if self.target_offset is not None:
            out["target_offset"] = f"{self.target_offset:.12g} mm"
        if self.anatomy is not None:
            out["anatomy"] = self.anatomy
        if self.description:
            out["description"] = self.description
        out["outer_radius"] = g.outer_radius.to_dict()
        out["intrinsic_curvature"] = g.intrinsic_curvature.to_dict()
        out["material"] = self.material.to_dict()
        if self.insertion_plane is not None:
            height, roll = self.insertion_plane
            out["insertion_plane"] = {
                "height": f"{height:.12g} mm",
                "roll": f"{math.degrees(roll):.12g} deg",
            }
        if g.rigid_segments:
            out["rigid_segments"] = [
                {"start": f"{a:.12g} mm", "end": f"{b:.12g} mm"} for a, b in g.rigid_segments
            ]
        return out

    def summary(self) -> dict:
        """Key numbers of the design, JSON-ready."""
        g = self.geometry
        r = g.radius([0.0, g.length])
        out = {
            "name": self.name,
            "kind": g.kind,
            "scale": self.scale,
            "length_mm": g.length,
            "cavity_radius_mm": g.cavity_radius,
            "fibre_offset_mm": g.fibre_offset,
            "base_radius_mm": float(r[0]),
            "tip_radius_mm": float(r[1]),
            "profile": g.outer_radius.to_dict()["shape"],
            "intrinsic_curvature": g.intrinsic_curvature.to_dict()["shape"],
            "design_pressure_bar": None
            if self.design_pressure is None
            else self.design_pressure * 10.0,
            "target_offset_mm": self.target_offset,
            "anatomy": self.anatomy,
            "description": self.description,
        }
        if isinstance(self.material, ConstantModulus):
            out["modulus_MPa"] = self.material.youngs_modulus
        else:
            out["modulus"] = "E(p) table"
        return out
