"""A patient made in the tests: the walls of a basal turn as a CT segmentation gives them.

The inner wall is a straight entry (the hook region) followed by an inward logarithmic
spiral; the outer wall lies at the scala-tympani width outside it (1.85 mm at the base
to 1.60 mm after half a turn, as fluidrod's built-in walls). Points are sampled at
random along each wall, with Gaussian noise, then rotated and moved: what a
segmentation in the scanner's frame looks like. Lengths in mm (1:1).
"""

from __future__ import annotations

import math

import numpy as np

from fluidrod.numerics.curves import PlanarCurve

#: the spiral: radius r0 at its start, r = r0 exp(-b phi)
SPIRAL_START_RADIUS = 8.0
SPIRAL_PITCH = 0.35


def log_spiral_walls(
    entry: float = 2.0, length: float = 14.0, samples: int = 4001
) -> tuple[PlanarCurve, PlanarCurve]:
    """Inner and outer wall (mm): a straight entry of ``entry`` mm, then ``length`` mm of
    an inward log spiral (curvature 1/(r sqrt(1 + b^2)), r falling by b/sqrt(1 + b^2) per
    mm of arc)."""
    b, r0 = SPIRAL_PITCH, SPIRAL_START_RADIUS
    root = math.sqrt(1.0 + b * b)
    s = np.linspace(0.0, entry + length, samples)
    u = np.maximum(s - entry, 0.0)
    radius = r0 - u * b / root
    kappa = np.where(s < entry, 0.0, 1.0 / (radius * root))
    # turn: integral of kappa du = -(1/b) ln(r/r0)
    theta = np.where(s < entry, 0.0, -np.log(radius / r0) / b)
    inner = PlanarCurve.from_angle(s, theta, kappa)
    width = np.interp(theta, [0.0, math.pi], [1.85, 1.60])
    return inner, inner.offset(-width)


def segmented_points(
    curve: PlanarCurve,
    count: int,
    noise: float,
    seed: int,
    rotation: float = 0.7,
    shift: tuple[float, float] = (3.0, -2.0),
) -> np.ndarray:
    """``count`` points (mm) along ``curve`` with noise of SD ``noise`` mm, rotated by
    ``rotation`` rad and moved by ``shift`` mm; base first."""
    rng = np.random.default_rng(seed)
    s = np.sort(rng.uniform(0.0, curve.length, count))
    s[0], s[-1] = 0.0, curve.length
    x, y, _ = curve.at(s)
    p = np.column_stack([x, y]) + rng.normal(0.0, noise, (count, 2))
    c, sn = math.cos(rotation), math.sin(rotation)
    return np.column_stack([c * p[:, 0] - sn * p[:, 1], sn * p[:, 0] + c * p[:, 1]]) + shift


def write_points(path, points: np.ndarray) -> None:
    """A wall CSV as a segmentation tool writes it (x, y in mm)."""
    lines = ["x [mm],y [mm]"] + [f"{x:.5f},{y:.5f}" for x, y in points]
    path.write_text("\n".join(lines) + "\n")
