"""The files of a test-cylinder calibration: its JSON, the ``E(p)`` table and a figure."""

from __future__ import annotations

from pathlib import Path

from fluidrod.apps.plots import figure, save_figure
from fluidrod.calibration.fem import CalibrationResult
from fluidrod.io.outputs import ensure_folder, write_manifest
from fluidrod.io.tables import write_csv, write_json

__all__ = ["write_calibration"]


def write_calibration(result: CalibrationResult, folder: str | Path) -> list[Path]:
    """Write ``result`` into ``folder``: ``calibration.json``, ``modulus.csv`` (a table of
    ``E(p)``, MPa against bar, that design files can reference), ``fibre.csv`` (the
    fibre's nodes, mm), ``calibration.png`` and the manifest. Returns the files."""

    folder = ensure_folder(folder)
    files = [write_json(folder / "calibration.json", result.to_dict())]
    mat = result.material()
    files.append(
        write_csv(
            folder / "modulus.csv",
            ["pressure [bar]", "modulus [MPa]"],
            [[p * 10, e] for p, e in zip(mat.pressures, mat.moduli, strict=True)],
        )
    )
    if result.fibre.size:
        files.append(
            write_csv(
                folder / "fibre.csv",
                ["pressure [bar]", "node", "x [mm]", "y [mm]", "z [mm]"],
                [
                    [p * 10, k, *xyz]
                    for p, nodes in zip(result.pressures, result.fibre, strict=True)
                    for k, xyz in enumerate(nodes.tolist())
                ],
            )
        )
    fig = figure(10, 4)
    ax, bx = fig.subplots(1, 2)
    ax.plot(result.pressures * 10, result.curvature, "o-", label="FEM")
    ax.plot(
        result.pressures * 10,
        result.analytical_curvature,
        "s--",
        label=f"rod model, E = 3μ = {result.youngs_modulus:.3g} MPa",
    )
    ax.set_xlabel("pressure (bar)")
    ax.set_ylabel("fibre curvature (1/mm)")
    ax.legend()
    bx.plot(result.pressures * 10, result.effective_modulus, "o-", label="E(p) from FEM")
    bx.axhline(result.youngs_modulus, color="0.5", ls=":", label="3μ")
    bx.set_xlabel("pressure (bar)")
    bx.set_ylabel("effective modulus (MPa)")
    bx.legend()
    files.append(save_figure(fig, folder / "calibration.png"))
    files.append(
        write_manifest(
            folder,
            {f.name: "test-cylinder calibration" for f in files},
            extra={"what": "fluidrod calibrate"},
        )
    )
    return files
