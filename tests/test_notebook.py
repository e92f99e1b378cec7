"""The example notebook runs from CT points to moulds, as a user runs it."""

from __future__ import annotations

import shutil
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_ct_to_moulds_notebook_runs(tmp_path):
    import nbclient
    import nbformat

    shutil.copy(EXAMPLES / "ct_to_moulds.ipynb", tmp_path)
    shutil.copytree(EXAMPLES / "patient-ct", tmp_path / "patient-ct")
    nb = nbformat.read(tmp_path / "ct_to_moulds.ipynb", as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()  # raises CellExecutionError on the first failing cell
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    tables = [o for o in outputs if "text/html" in o.get("data", {})]
    assert len(images) >= 2 and len(tables) >= 3  # figures drawn, plan/design/frame tables
    text = "".join(o.get("text", "") + o.get("data", {}).get("text/plain", "") for o in outputs)
    assert "10/10 steps feasible" in text and "clear in" in text
    assert (tmp_path / "out" / "patient.toml").is_file()
    for name in ("carrier.stl", "mould-upper.stl", "mould-lower.stl", "manifest.json"):
        assert (tmp_path / "out" / "moulds" / name).stat().st_size > 0


def test_mean_model_3d_notebook_runs(tmp_path):
    """The 3D worked example: the mean scala tympani to a carrier clear in 3D."""
    import nbclient
    import nbformat

    shutil.copy(EXAMPLES / "mean_model_3d.ipynb", tmp_path)
    shutil.copytree(EXAMPLES / "scala-tympani-mean-model", tmp_path / "scala-tympani-mean-model")
    nb = nbformat.read(tmp_path / "mean_model_3d.ipynb", as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert len([o for o in outputs if "image/png" in o.get("data", {})]) >= 2
    text = "".join(o.get("text", "") + o.get("data", {}).get("text/plain", "") for o in outputs)
    assert "verdict: clear in 3D at every step" in text
