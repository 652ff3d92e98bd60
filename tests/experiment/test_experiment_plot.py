"""``mrta plot DIR`` redraws the figures of a results folder from saved files only."""

from __future__ import annotations

from pathlib import Path

import pytest

from mrta.cli import main
from mrta.config import load_config
from mrta.experiment.runner import run_experiment
from mrta.reports import write_figures

FIGS = ("fig5.png", "fig4a.png", "fig4b.png")


def test_plot_redraws_from_saved_results(tiny_yaml: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    cfg = load_config(tiny_yaml)
    write_figures(cfg, out, run_experiment(cfg, out, workers=1, progress=False))
    first = {f: (out / f).read_bytes() for f in FIGS}
    for f in FIGS:
        (out / f).unlink()
    (out / "runs.jsonl").unlink()  # plotting needs only the derived files
    assert main(["-q", "plot", str(out)]) == 0
    assert {f: (out / f).read_bytes() for f in FIGS} == first


def test_plot_of_a_non_results_folder_is_a_clear_error(tmp_path: Path, capsys) -> None:
    assert main(["plot", str(tmp_path)]) == 2
    assert "config.yaml: not found" in capsys.readouterr().err


def test_the_sweep_figure_shades_the_values_beyond_the_plausible_limit(tmp_path: Path, monkeypatch) -> None:
    """The wheel_radius panel gets a grey band from the 0.03 m limit to the smallest grid
    wheel; a kind with no value beyond its limit gets none."""
    import matplotlib.patches

    from mrta import plots

    figs = []
    monkeypatch.setattr(plots, "_save", lambda fig, path, description="": figs.append(fig) or path)
    rows = [{"value": v, "ratio": r} for v, r in ((0.05, 1.02), (0.03, 1.44), (0.02, 1.98))]
    doc = {"floors": ["concrete"], "target": 2.0, "legs": {"count": 12},
           "grid": {"wheel_radius": [0.05, 0.03, 0.02], "payload": [0.0, 25.0]},
           "limits": {"wheel_radius": 0.03, "payload": 25.0}, "beyond": {"wheel_radius": [0.02], "payload": []},
           "ratios": {"concrete": {"wheel_radius": rows, "payload": rows[:2]}}, "severity": {}}
    plots.plot_sweep(doc, tmp_path / "s.png")
    wheel, payload = figs[0].axes[:2]

    def bands(ax):  # type: ignore[no-untyped-def]  # axvspan: a Rectangle (a Polygon before matplotlib 3.9)
        return [sorted((p.get_x(), p.get_x() + p.get_width())) if isinstance(p, matplotlib.patches.Rectangle)
                else [min(p.get_xy()[:, 0]), max(p.get_xy()[:, 0])] for p in ax.patches]

    (band,) = bands(wheel)
    assert band[0] == pytest.approx(0.02) and band[-1] == pytest.approx(0.03)
    assert bands(payload) == []
