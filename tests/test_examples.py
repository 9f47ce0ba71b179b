"""The example notebook runs as written (its code cells, in order, at a smaller scale)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "quickstart.ipynb"


def test_quickstart_notebook_runs(tmp_path):
    cells = json.loads(NOTEBOOK.read_text())["cells"]
    code = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
    assert "run_study" in code and "steady_state" in code
    # Smaller: fewer disks and taps, so the test stays a few seconds long.
    code = code.replace(
        "equilibration_taps=60, production_taps=60, save_every=6",
        "n=120, width=8.0, equilibration_taps=3, production_taps=6, save_every=3",
    )
    code = code.replace(
        'at_scale("quick", gammas=(0.316, 0.447, 1.0))',
        'at_scale("quick", gammas=(0.447,), n=120, width=8.0, equilibration_taps=2, production_taps=6, save_every=3)',
    )
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(code, str(NOTEBOOK), "exec"), {})
    finally:
        os.chdir(here)
    assert (tmp_path / "notebook-study" / "study.json").exists() and (tmp_path / "packing.xyz").exists()
