"""Regenerate the figures in docs/figures (each figure's command is in the page that shows it).

    python docs/make_figures.py simulator     # docs/figures/sim_waterfall.png
    python docs/make_figures.py nadir         # docs/figures/nadir_scotsman.png and its numbers
    python docs/make_figures.py quicklook     # docs/figures/fcn_scotsman_quicklook.png (what `make demo` draws)
    python docs/make_figures.py all           # every figure
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from sssbathy.association import associate, concat_soundings
from sssbathy.formats.npz import load_swath
from sssbathy.plots import plot_waterfall_truth
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import load_truth, simulate_survey
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.stages.base import RunContext

FIGURES = Path(__file__).resolve().parent / "figures"


def simulator() -> None:
    """A gothenburg-like line with a crossing line: waterfall, truth, codes, sparse-depth image."""
    with tempfile.TemporaryDirectory() as tmp:
        overrides = {"width_m": 160.0, "height_m": 160.0, "lines": 1, "crossing_lines": 1, "boulders_per_ha": 120.0}
        settings, _ = resolve_settings("gothenburg", overrides, seed=21)
        survey = simulate_survey(settings, Path(tmp), seed=21)
        swaths = [load_swath(p) for p in survey.lines_npz]
        source = AltimeterSource(AltimeterOptions(), RunContext(crs=swaths[0].crs, resolution_m=1.0))
        image = associate(swaths[0], concat_soundings([source.soundings(s) for s in swaths]))
        truth = load_truth(survey.truth[0])
        plot_waterfall_truth(swaths[0], truth, FIGURES / "sim_waterfall.png", slice(200, 1400),
                             sparse=(image.port, image.starboard),
                             title="simulated gothenburg-like line (seed 21): sidescan, truth, validity, sparse depth")


def nadir() -> None:
    """sparse.nadir against the recorded altitude of the real Iver2 recording."""
    from sssbathy.sparse.nadir import nadir_report

    root = Path(__file__).resolve().parents[1]
    report = nadir_report(root / "examples" / "data" / "scotsman-iver2.xtf", FIGURES / "nadir_scotsman.png")
    for key, value in report.items():
        print(f"{key}: {value}")


def quicklook() -> None:
    """The quicklook `make demo` draws: examples/fcn.yaml (the shipped network on the Iver2 line)."""
    import shutil

    from sssbathy.pipeline import load_pipeline, run_pipeline

    root = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        run_pipeline(load_pipeline(root / "examples" / "fcn.yaml", out_dir=Path(tmp)))
        shutil.copy(Path(tmp) / "quicklook.png", FIGURES / "fcn_scotsman_quicklook.png")


FIGURE_MAKERS = {"simulator": simulator, "nadir": nadir, "quicklook": quicklook}

if __name__ == "__main__":
    FIGURES.mkdir(exist_ok=True)
    names = sys.argv[1:] or ["simulator"]
    for name in (list(FIGURE_MAKERS) if names == ["all"] else names):
        FIGURE_MAKERS[name]()
