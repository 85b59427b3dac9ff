"""The report's reading (this seed in its protocol's reference band, the worst pair and word) and its plots."""

from __future__ import annotations

import html
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from actionwords import plots, report

ROOT = Path(__file__).resolve().parents[1]
BAND = {"source": "docs/results/x.json", "command": "actionwords sweep --seeds 3", "config_file": None,
        "seeds": [0, 1, 2], "config": {"cacla": {"gamma": 0.9}, "protocol": {"name": "first_success"}},
        "metrics": {"action.success_rate": {"mean": 0.9, "ci95": [0.88, 0.92], "seed_min": 0.8, "seed_max": 0.95,
                                            "n": 3}}}


def metrics(success=0.9, quick=False, protocol=None):
    m = {"quick": quick, "action": {"success_rate": success, "target_source": "localizer",
                                    "by_pair": {"point left": 0.9, "push left": 0.4, "touch right": 0.4}},
         "localizer": {"test_errors": {"by_word": {"red": {"n": 13, "accuracy": 4 / 13},
                                                   "ball": {"n": 14, "accuracy": 1.0}}}}}
    if protocol:
        m["protocol"] = {"name": protocol}
    return m


def test_reading_places_the_seed_in_the_band_of_its_protocol():
    config = {"seed": 4, "cacla": {"gamma": 0.9}, "protocol": {"name": "first_success"}}
    bands = {"first_success": BAND}
    for value, where in ((0.9, "within the 95% interval of the mean"),
                         (0.85, "below the mean's 95% interval, within the seeds' range"),
                         (0.97, "above every documented seed")):
        text = html.unescape(report.reading(metrics(value), config, bands))
        assert where in text and f"{value:.3f}" in text
    assert "push left, touch right</b>, success 0.40 each" in report.reading(metrics(), config, bands)
    assert "<b>red</b> (4 of 13 test inputs right), accuracy 0.31" in report.reading(metrics(), config, bands)
    same = metrics()
    same["action"]["by_pair"] = {k: 0.0 for k in same["action"]["by_pair"]}
    assert "Every action-slot pair has the same success, 0.00" in report.reading(same, config, bands)


def test_reading_says_when_there_is_no_band_or_the_run_was_trained_otherwise():
    config = {"seed": 4, "cacla": {"gamma": 0.8}, "protocol": {"name": "first_success"}}
    text = report.reading(metrics(), config, {"first_success": BAND})
    assert "configured otherwise (<code>cacla.gamma</code>)" in text and "within" not in text
    stream = report.reading(metrics(protocol="stream"), {"protocol": {"name": "stream"}}, {"first_success": BAND})
    assert "No reference band for this protocol (<code>stream</code>)" in stream
    assert "not compared" in report.reading(metrics(quick=True), config, {"first_success": BAND})
    # a run from before protocols existed is of the first-success protocol
    assert report.run_protocol({}, {"cacla": {}}) == "first_success"


def test_the_shipped_band_is_computed_from_the_documented_sweep(tmp_path):
    """No number in reference_band.json is typed in: benchmarks/reference_band.py writes it from docs/results."""
    out = tmp_path / "band.json"
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "reference_band.py"), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    shipped = report.reference_bands()
    assert shipped == json.loads(out.read_text())["protocols"]
    for protocol in ("first_success", "stream"):
        sweep = json.loads((ROOT / shipped[protocol]["source"]).read_text())
        for key, b in shipped[protocol]["metrics"].items():
            values = [v for v in sweep["metrics"][key]["values"] if v is not None]
            assert b["mean"] == pytest.approx(np.mean(values)) and b["seed_min"] == min(values), (protocol, key)


def test_heat_map_labels_rows_once_and_learning_curve_titles_state_the_window(monkeypatch, tmp_path):
    figs = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: figs.append(fig))
    pairs = {f"{a} {s}": 0.5 for a in ("point", "touch", "push") for s in ("left", "middle", "right")}
    plots.plot_action_pairs({"action": {"with_localizer": {"by_pair": pairs}, "with_truth": {"by_pair": pairs}}},
                             tmp_path / "p.png")
    left, right = figs[-1].axes[:2]
    assert [t.get_text() for t in left.get_yticklabels()] == ["point", "touch", "push"]
    assert right.get_yticklabels() == [] or all(t.get_text() == "" for t in right.get_yticklabels())
    n = 600
    curve = {"action": {"episode": list(range(n)), "action": [i % 3 for i in range(n)], "success": [0] * n,
                        "return": list(np.linspace(-1, 1, n))}}
    plots.plot_learning_curve(curve, tmp_path / "c.png")
    window, per_action = plots.learning_curve_windows(n)
    titles = [ax.get_title() for ax in figs[-1].axes]
    assert f"moving average over {window} episodes" in titles[0] and f"over {per_action} of" in titles[1]
    # a series that never changes says so in the legend, which stands outside the axes
    legend = figs[-1].axes[0].get_legend()
    assert "all (flat at 0.00)" in [t.get_text() for t in legend.get_texts()]
    assert legend.get_bbox_to_anchor().x0 > figs[-1].axes[0].get_window_extent().x1 - 1


def test_a_run_from_before_staged_goals_is_not_placed_in_the_staged_band():
    band = {**BAND, "config": {"env": {"stages": True}, "protocol": {"name": "stream"}}}
    old = {"seed": 4, "env": {"episode_steps": 60}, "protocol": {"name": "stream"}}  # written before the key
    text = report.reading(metrics(protocol="stream"), old, {"stream": band})
    assert "configured otherwise (<code>env.stages</code>)" in text and "within" not in text
    new = {"seed": 4, "env": {"episode_steps": 60, "stages": True}, "protocol": {"name": "stream"}}
    assert "within the 95% interval" in html.unescape(report.reading(metrics(protocol="stream"), new,
                                                                     {"stream": band}))
