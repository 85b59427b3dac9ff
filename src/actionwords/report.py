"""Plots and ``report.html`` of a run, rebuilt from the run folder's files alone (no retraining).

Reads ``config.json``, ``metrics.json``, ``learning_curve.json``,
``trajectories.npz`` and ``namer_outputs.npz``; writes ``plots/*.png`` and
``report.html`` (which references the plots by relative path).  Each file is
written atomically.  The paper's values stand next to ours where it gives one.

The page opens with a short reading: where this seed lies in the reference
band of its protocol (``assets/reference_band.json``: the mean, its 95%
interval and the range over the seeds of a documented sweep, written by
``benchmarks/reference_band.py``; a protocol without one is said to have
none), the worst action-slot pair and the localizer's worst word.
"""

from __future__ import annotations

import html
import json
import os
from importlib import resources
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
import numpy as np  # noqa: E402

from actionwords.lexicon import ACTIONS, OBJECT_WORDS, SLOTS  # noqa: E402
from actionwords.fileio import atomic_path, write_text  # noqa: E402
from actionwords.analysis.stats import PAPER  # noqa: E402
from actionwords.experiment.folder import check_run_dir  # noqa: E402
from actionwords.jsonio import dig, read_json  # noqa: E402

ACTION_COLORS = {"point": "#1f77b4", "touch": "#2ca02c", "push": "#d62728"}
#: namer units: verbs solid in neutral colours, colour words dashed in their own colour
UNIT_COLORS = {"point": "#444444", "touch": "#9467bd", "push": "#ff7f0e", "red": "#d62728", "green": "#2ca02c",
               "blue": "#1f77b4", "block": "#8c564b", "cylinder": "#17becf", "ball": "#e377c2"}
PLOTS = ("localizer.png", "action_success.png", "action_pairs.png", "learning_curve.png", "trajectories.png",
         "namer_outputs.png", "namer_accuracy.png", "generalisation.png")


def save_figure(fig, path: Path) -> None:
    """Write ``fig`` to ``path`` atomically (a PNG, 90 dpi, cropped) and close it."""
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=90, bbox_inches="tight", metadata={"Software": None})
    finally:
        plt.close(fig)


def _num(v) -> float:
    return float("nan") if v is None else float(v)


def _load_npz(path: Path, what: str) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise ValueError(f"{what} {str(path)!r} is missing") from None
    except Exception as exc:  # noqa: BLE001 - any failure to read is a corrupt file
        raise ValueError(f"{what} {str(path)!r} is corrupt ({type(exc).__name__})") from None


def smooth(values, window: int) -> np.ndarray:
    """Trailing moving average (shorter at the start)."""
    v = np.asarray(values, dtype=float)
    if len(v) == 0:
        return v
    c = np.cumsum(np.insert(v, 0, 0.0))
    idx = np.arange(1, len(v) + 1)
    lo = np.maximum(0, idx - window)
    return (c[idx] - c[lo]) / (idx - lo)


# ---------------------------------------------------------------------------
# Plots
# ---------------------------------------------------------------------------


def plot_localizer(metrics: dict, curves: dict, path: Path) -> None:
    loc = metrics["localizer"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 3.8), gridspec_kw={"width_ratios": [1, 2]}, layout="constrained")
    vals = [_num(loc.get("train_accuracy")), _num(loc.get("test_accuracy"))]
    ax1.bar(["train", "test"], vals, color=["#888", "#1f77b4"])
    ax1.axhline(PAPER["localizer.test_accuracy"], color="k", ls="--", lw=1, label="paper (test) ~0.95")
    for i, v in enumerate(vals):
        ax1.text(i, min(v, 1.0) + 0.02 if np.isfinite(v) else 0.02, f"{v:.2f}", ha="center")
    ax1.set_ylim(0, 1.1)
    ax1.set_ylabel("accuracy")
    ax1.set_title(f"localizer (n = {loc.get('n_train')}/{loc.get('n_test')})")
    ax1.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), fontsize=8, frameon=False)
    hist = curves.get("localizer", {})
    for key, label in (("train_accuracy", "train"), ("test_accuracy", "test")):
        if hist.get(key):
            ax2.plot(np.arange(1, len(hist[key]) + 1), hist[key], label=_label(label, hist[key]))
    ax2.axhline(PAPER["localizer.test_accuracy"], color="k", ls="--", lw=1, label="paper ~0.95")
    ax2.set_xlabel("epoch")
    ax2.set_ylabel("accuracy")
    ax2.set_ylim(0, 1.05)
    ax2.set_title("localizer learning curve")
    _legend_outside(ax2)
    save_figure(fig, path)


def plot_action_success(metrics: dict, path: Path) -> None:
    act = metrics["action"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), sharey=True, layout="constrained")
    for ax, group, names in ((axes[0], "by_action", ACTIONS), (axes[1], "by_position", SLOTS)):
        x = np.arange(len(names))
        for k, (cond, label, color) in enumerate((("with_localizer", "localizer's target", "#1f77b4"),
                                                  ("with_truth", "true target", "#ff7f0e"))):
            vals = [_num(dig(act, f"{cond}.{group}.{n}")) for n in names]
            ax.bar(x + (k - 0.5) * 0.38, vals, 0.38, label=label, color=color)
            for xi, v in zip(x + (k - 0.5) * 0.38, vals):  # the value over each bar: a bar at 0 still reads
                ax.text(xi, (v if np.isfinite(v) else 0) + 0.015, f"{v:.2f}" if np.isfinite(v) else "n/a",
                        ha="center", va="bottom", fontsize=7)
        ax.set_xticks(x, names)
        ax.set_ylim(0, 1.12)
        ax.set_title(f"success {group.replace('_', ' ')}")
    axes[0].set_ylabel("success rate (greedy, novel postures)")
    _legend_outside(axes[1])
    fig.suptitle(f"action learner: overall {_num(act.get('success_rate')):.2f} "
                 f"({act.get('target_source')} target; paper: \"sufficient for achieving the task\")", fontsize=10)
    save_figure(fig, path)


def plot_action_pairs(metrics: dict, path: Path) -> None:
    act = metrics["action"]
    fig, axes = plt.subplots(1, 2, figsize=(9.5, 3.4), layout="constrained")
    for ax, cond, title in ((axes[0], "with_localizer", "localizer's target"), (axes[1], "with_truth", "true target")):
        grid = np.array([[_num(dig(act, f"{cond}.by_pair").get(f"{a} {s}") if dig(act, f"{cond}.by_pair") else None)
                          for s in SLOTS] for a in ACTIONS])
        im = ax.imshow(grid, vmin=0, vmax=1, cmap="viridis")
        for i in range(len(ACTIONS)):
            for j in range(len(SLOTS)):
                v = grid[i, j]
                ax.text(j, i, "–" if not np.isfinite(v) else f"{v:.2f}", ha="center", va="center",
                        color="w" if (not np.isfinite(v) or v < 0.6) else "k")
        ax.set_xticks(range(len(SLOTS)), SLOTS)
        ax.set_yticks(range(len(ACTIONS)), ACTIONS if ax is axes[0] else [])  # one set of row labels
        ax.set_title(f"success by pair ({title})", fontsize=10)
    fig.colorbar(im, ax=axes, shrink=0.8, label="success rate")
    save_figure(fig, path)


def learning_curve_windows(n: int) -> tuple[int, int]:
    """The moving-average windows of the learning curve: over all episodes, and over one action's."""
    window = max(5, n // 15)
    return window, max(3, window // 3)


def _legend_outside(ax, **kw) -> None:
    """The legend right of the axes, where it covers no line."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=8, **kw)


def _flat(values) -> float | None:
    """The value of a series that never changes (None if it changes or is empty)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if len(v) and np.ptp(v) < 1e-9:
        return float(v[0])
    return None


def _label(name: str, values) -> str:
    flat = _flat(values)
    return name if flat is None else f"{name} (flat at {flat:.2f})"


def plot_learning_curve(curves: dict, path: Path) -> None:
    cur = curves.get("action", {})
    n = len(cur.get("episode", []))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 3.8), layout="constrained")
    window, w = learning_curve_windows(n)
    if n:
        ep = np.asarray(cur["episode"])
        acts = np.asarray(cur["action"])
        succ = np.asarray(cur["success"], dtype=float)
        ret = np.asarray(cur["return"], dtype=float)
        for a, name in enumerate(ACTIONS):
            m = acts == a
            if m.any():
                ys, yr = smooth(succ[m], w), smooth(ret[m], w)
                ax1.plot(ep[m], ys, color=ACTION_COLORS[name], label=_label(name, ys))
                ax2.plot(ep[m], yr, color=ACTION_COLORS[name], label=_label(name, yr))
        ya = smooth(succ, window)
        ax1.plot(ep, ya, color="k", lw=1.5, label=_label("all", ya))
    ax1.set_ylim(-0.04, 1.04)
    ax1.set_xlabel("training episode")
    ax1.set_ylabel("success (moving average)")
    ax1.set_title(f"success while exploring: moving average over {window} episodes\n"
                  f"(over {w} of the action's own episodes per action)", fontsize=10)
    ax2.set_xlabel("training episode")
    ax2.set_ylabel("return (moving average)")
    ax2.set_title(f"return: moving average over {w} of the action's own episodes", fontsize=10)
    if n:
        _legend_outside(ax1)
        _legend_outside(ax2)
    save_figure(fig, path)


def plot_trajectories(traj: dict, path: Path) -> None:
    fig, (top, side) = plt.subplots(1, 2, figsize=(11, 4.4))
    slot_xy = traj.get("slot_xy", np.zeros((0, 2)))
    table_z = float(traj.get("table_height", 0.0))
    for k, (x, y) in enumerate(slot_xy):
        top.add_patch(plt.Rectangle((y - 0.025, x - 0.025), 0.05, 0.05, color="#bbb", zorder=0))
        top.text(y, x - 0.045, SLOTS[k], ha="center", fontsize=8, color="#555")
        side.add_patch(plt.Rectangle((x - 0.025, table_z), 0.05, 0.05, color="#ddd", zorder=0))
    side.axhline(table_z, color="#8b5a2b", lw=2, label="table")
    seen, failed_drawn = set(), False
    for i in range(len(traj.get("action", []))):
        name = ACTIONS[int(traj["action"][i])]
        h = traj["hand"][i]
        h = h[np.isfinite(h).all(axis=1)]
        if len(h) == 0:
            continue
        ls = "-" if bool(traj["success"][i]) else "--"
        seen.add(name)
        failed_drawn = failed_drawn or not bool(traj["success"][i])
        top.plot(h[:, 1], h[:, 0], ls, color=ACTION_COLORS[name], lw=1.2)
        side.plot(h[:, 0], h[:, 2], ls, color=ACTION_COLORS[name], lw=1.2)
        for ax, (u, v) in ((top, (h[:, 1], h[:, 0])), (side, (h[:, 0], h[:, 2]))):
            ax.plot(u[0], v[0], "o", color=ACTION_COLORS[name], ms=4)
            ax.plot(u[-1], v[-1], "x", color=ACTION_COLORS[name], ms=6)
    top.invert_xaxis()  # the robot's left (+y) on the left of the picture
    top.set_xlabel("y: robot's left <-> right (m)")
    top.set_ylabel("x: forward (m)")
    top.set_title("hand trajectories from above (o start, x end; dashed = failed)", fontsize=10)
    top.set_aspect("equal", adjustable="datalim")
    side.set_xlabel("x: forward (m)")
    side.set_ylabel("z: height (m)")
    side.set_title("from the side", fontsize=10)
    side.set_aspect("equal", adjustable="datalim")
    # one solid entry per action drawn, whatever its first episode did; dashed lines are the failures
    handles = [Line2D([], [], color=ACTION_COLORS[a], lw=1.2, label=a) for a in ACTIONS if a in seen]
    if failed_drawn:
        handles.append(Line2D([], [], color="#555", lw=1.2, ls="--", label="failed"))
    if handles:
        top.legend(handles=handles, fontsize=8, loc="upper left", bbox_to_anchor=(0.0, -0.16), ncol=len(handles),
                   frameon=False)  # below the axes, clear of the paths and the slots
    save_figure(fig, path)


def plot_namer_chain(rec: dict, activation: str, path: Path) -> None:
    """The namer's outputs through one chain of commands (the stream protocol), a band per window."""
    y = rec[f"outputs_{activation}"][0]
    starts = list(rec["window_start"]) + [len(y)]
    units = list(ACTIONS) + list(OBJECT_WORDS)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(12, 5.4), sharex=True, layout="constrained")
    for u, name in enumerate(units):
        ax = top if u < len(ACTIONS) else bottom
        ax.plot(np.arange(len(y)), y[:, u], color=UNIT_COLORS.get(name), lw=1.3, label=_label(name, y[:, u]))
    for k, cmd in enumerate(rec["command"]):
        ok = bool(rec["success"][k]) if k < len(rec["success"]) else False
        for ax in (top, bottom):
            ax.axvspan(starts[k], starts[k + 1], color="#e8f5e9" if ok else "#fdecea", zorder=0)
            ax.axvline(starts[k], color="#888", lw=0.8)
        top.text((starts[k] + starts[k + 1]) / 2, 1.02, f'"{cmd}"', ha="center", va="bottom", fontsize=8,
                 transform=top.get_xaxis_transform())  # above the axes, clear of the lines
    for ax, label in ((top, "verb units"), (bottom, "object-word units")):
        ax.axhline(0.5, color="#999", lw=0.6, ls=":")
        ax.set_ylabel(label)
        ax.set_ylim(-0.3, 1.25)
        _legend_outside(ax)
    bottom.set_xlabel("step of the chain (a new command at each grey line; green: judged a success, red: failed)")
    fig.suptitle(f"namer outputs ({activation} reservoir) through one chain of commands, without reset", fontsize=10)
    save_figure(fig, path)


def plot_namer_outputs(rec: dict, activation: str, path: Path) -> None:
    if "window_start" in rec:
        return plot_namer_chain(rec, activation, path)
    outputs = rec.get(f"outputs_{activation}")
    commands = rec.get("command", np.array([]))
    n = max(1, len(commands))
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n + 1.2, 3.6), sharey=True, squeeze=False, layout="constrained")
    units = list(ACTIONS) + list(OBJECT_WORDS)
    for i in range(len(commands)):
        ax = axes[0, i]
        y = outputs[i]
        for u, name in enumerate(units):
            ax.plot(np.arange(len(y)), y[:, u], "-" if u < len(ACTIONS) else "--", color=UNIT_COLORS.get(name),
                    lw=1.8 if name in str(commands[i]).split() else 0.9, label=name)
        ok = "success" if bool(rec["success"][i]) else "failed"
        ax.set_title(f"\"{commands[i]}\" ({ok})", fontsize=10)
        ax.axhline(0.5, color="#999", lw=0.6, ls=":")
        ax.set_xlabel("step")
    axes[0, 0].set_ylabel(f"namer output ({activation})")
    _legend_outside(axes[0, -1])
    fig.suptitle("namer outputs over one test episode per action (verbs solid, object words dashed; "
                 "the command's words bold)", fontsize=10)
    save_figure(fig, path)


def plot_namer_accuracy(metrics: dict, path: Path) -> None:
    nm = metrics["naming"]
    if "switch_latency_steps" in nm:  # the stream protocol: judged at each window's end
        fig, ax = plt.subplots(figsize=(7, 3.6))
        keys = [("sentence", "sentence_accuracy"), ("verb", "verb_accuracy"), ("object word", "object_accuracy"),
                ("indecisive", "indecisive_rate")]
        vals = [_num(nm.get(k)) for _, k in keys]
        ax.bar([k for k, _ in keys], vals, color=["#333", "#1f77b4", "#ff7f0e", "#999"])
        for i, v in enumerate(vals):
            ax.text(i, (0 if np.isnan(v) else v) + 0.02, f"{v:.2f}", ha="center", fontsize=9)
        ax.set_ylim(0, 1.1)
        lat = nm.get("switch_latency_steps")
        ax.set_title("namer at the end of each command's window, in the stream; after a command change it says "
                     f"the new sentence within {_num(lat):.1f} steps on average", fontsize=9)
        save_figure(fig, path)
        return
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for key, label in (("verb_accuracy_by_step", "verb"), ("object_accuracy_by_step", "object word"),
                       ("sentence_accuracy_by_step", "sentence")):
        vals = [_num(v) for v in nm.get(key, [])]
        ax.plot(np.arange(len(vals)), vals, label=_label(label, vals))
    for key, ls in (("verb_onset_step", ":"), ("object_onset_step", "-.")):
        if nm.get(key) is not None:
            ax.axvline(nm[key], color="#555", ls=ls, lw=1, label=f"mean {key.replace('_', ' ')} {nm[key]:.1f}")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("step of the episode")
    ax.set_ylabel("accuracy on test episodes")
    ax.set_title("namer accuracy by step (paper: correct words a few steps after the movement starts)",
                 fontsize=10)
    _legend_outside(ax)
    save_figure(fig, path)


def plot_generalisation(metrics: dict, path: Path) -> None:
    gen = metrics.get("generalisation", {})
    act = metrics["action"]
    bars = [
        ("novel postures", dig(gen, "novel_postures.success_rate")),
        ("true target", dig(act, "with_truth.success_rate")),
        ("localizer's target", dig(act, "with_localizer.success_rate")),
    ]
    if "heldout" in gen:
        bars += [("held-out pairs\n(held-out actor)", dig(gen, "heldout.success_rate")),
                 ("trained pairs\n(held-out actor)", dig(gen, "heldout.trained_pairs_success_rate")),
                 ("same pairs\n(full actor)", dig(gen, "heldout.full_actor_success_rate"))]
    if "switch" in gen:
        bars.append(("changed\ncommand", dig(gen, "switch.success_rate")))
    fig, ax = plt.subplots(figsize=(max(6, 1.3 * len(bars)), 3.8))
    vals = [_num(v) for _, v in bars]
    ax.bar(range(len(bars)), vals, color=["#1f77b4"] * 3 + ["#9467bd"] * (len(bars) - 3))
    for i, v in enumerate(vals):
        ax.text(i, (v if np.isfinite(v) else 0) + 0.02, "n/a" if not np.isfinite(v) else f"{v:.2f}", ha="center")
    ax.set_xticks(range(len(bars)), [b for b, _ in bars], fontsize=8)
    ax.set_ylim(0, 1.1)
    ax.set_ylabel("success rate")
    ax.set_title("generalisation (greedy, novel initial postures)", fontsize=10)
    save_figure(fig, path)


# ---------------------------------------------------------------------------
# The page
# ---------------------------------------------------------------------------


def _fmt(v: Any) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.3f}"
    return html.escape(str(v))


def _table(rows: list[tuple], header: tuple) -> str:
    out = ["<table>", "<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>"]
    for row in rows:
        out.append("<tr>" + "".join(f"<td>{_fmt(c)}</td>" for c in row) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _figure(name: str, caption: str) -> str:
    return (f'<figure><img src="plots/{name}" alt="{html.escape(caption)}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


#: the metrics the reading places in the reference band, in its order
BAND_METRICS = (("action.success_rate", "action success"), ("action.by_action.point", "point"),
                ("action.by_action.touch", "touch"), ("action.by_action.push", "push"),
                ("localizer.test_accuracy", "localizer test accuracy"),
                ("generalisation.heldout.success_rate", "held-out pairs"),
                ("naming.sentence_accuracy", "namer sentence accuracy"))


def reference_bands(path: str | os.PathLike | None = None) -> dict:
    """The reference bands by protocol (``assets/reference_band.json``); ``{}`` if the file is missing."""
    try:
        if path is None:
            text = (resources.files("actionwords") / "assets" / "reference_band.json").read_text(encoding="utf-8")
        else:
            text = Path(path).read_text(encoding="utf-8")
        doc = json.loads(text)
    except (OSError, ValueError):
        return {}
    bands = doc.get("protocols") if isinstance(doc, dict) else None
    return bands if isinstance(bands, dict) else {}


def run_protocol(metrics: dict, config: dict) -> str:
    """The protocol a run was trained and judged under (runs from before protocols: first success)."""
    return str(dig(metrics, "protocol.name") or dig(config, "protocol.name") or "first_success")


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def config_differences(config: dict, band_config: dict) -> list[str]:
    """Dotted keys whose value differs between a run's config and the band's (keys only one has are skipped)."""
    a, b = _flatten(config), _flatten(band_config)
    return sorted(k for k in b if k in a and k != "seed" and a[k] != b[k])


def _place(v: float, band: dict) -> str:
    lo, hi = band["ci95"]
    if lo is not None and hi is not None and lo <= v <= hi:
        return "within the 95% interval of the mean"
    side = "below" if v < band["mean"] else "above"
    if band["seed_min"] <= v <= band["seed_max"]:
        return f"{side} the mean's 95% interval, within the seeds' range"
    return f"{side} every documented seed"


def _worst(items: dict[str, float | None]) -> tuple[float | None, list[str]]:
    vals = {k: v for k, v in items.items() if v is not None}
    if not vals:
        return None, []
    low = min(vals.values())
    return low, [k for k, v in vals.items() if v == low]


def reading(metrics: dict, config: dict, bands: dict | None = None) -> str:
    """The short reading at the top of the report (HTML): this seed in its band, the weakest pair and word."""
    bands = reference_bands() if bands is None else bands
    protocol = run_protocol(metrics, config)
    band = bands.get(protocol)
    out = ["<h2>Reading</h2>"]
    if metrics.get("quick"):
        out.append("<p>A quick-budget run is not compared with the reference band.</p>")
    elif not isinstance(band, dict):
        out.append(f"<p>No reference band for this protocol (<code>{html.escape(protocol)}</code>): no documented "
                   "sweep of it, so this seed is not placed among others.</p>")
    else:
        n = len(band.get("seeds") or [])
        differs = config_differences(config, band.get("config") or {})
        made = (f"{n} seeds of <code>{html.escape(str(band.get('command')))}</code> "
                f"(<code>{html.escape(str(band.get('source')))}</code>)"
                + (f", trained with the configuration <code>{html.escape(str(band['config_file']))}</code> gives"
                   if band.get("config_file") else ""))
        if differs:
            shown = ", ".join(f"<code>{html.escape(k)}</code>" for k in differs[:6])
            more = f" and {len(differs) - 6} more" if len(differs) > 6 else ""
            out.append(f"<p>The reference band of this protocol comes from {made}; this run was configured "
                       f"otherwise ({shown}{more}), so it is not compared.</p>")
        else:
            rows = []
            for key, label in BAND_METRICS:
                b = (band.get("metrics") or {}).get(key)
                v = dig(metrics, key)
                if not isinstance(b, dict) or v is None:
                    continue
                lo, hi = b["ci95"]
                rows.append((label, float(v), f"{b['mean']:.3f} ({_fmt(lo)}–{_fmt(hi)})",
                             f"{b['seed_min']:.3f}–{b['seed_max']:.3f}", _place(float(v), b)))
            out.append(f"<p>This seed against the reference band of its protocol: {made}. One seed is one draw; "
                       "the seeds' range says where single seeds have landed.</p>")
            out.append(_table(rows, ("measure", "this seed", "band: mean (95% interval of the mean)",
                                     "band: lowest–highest seed", "where this seed lies")))
    by_pair = dig(metrics, "action.by_pair") or {}
    low, pairs = _worst(by_pair)
    source = html.escape(str(dig(metrics, "action.target_source")))
    if pairs and len(pairs) == len(by_pair) > 1:
        out.append(f"<p>Every action-slot pair has the same success, {low:.2f} ({source} target).</p>")
    elif pairs and len(pairs) > 3:
        out.append(f"<p>Worst action-slot pairs: {len(pairs)} of {len(by_pair)} at success {low:.2f} "
                   f"({source} target).</p>")
    elif pairs:
        out.append(f"<p>Worst action-slot pair: <b>{html.escape(', '.join(pairs))}</b>, success {low:.2f}"
                   + (" each" if len(pairs) > 1 else "") + f" ({source} target).</p>")
    by_word = dig(metrics, "localizer.test_errors.by_word") or {}
    low, words = _worst({w: d.get("accuracy") for w, d in by_word.items() if isinstance(d, dict)})
    if words and low is not None and low < 1.0:
        parts = []
        for w in words:
            n_w = by_word[w].get("n") or 0
            parts.append(f"<b>{html.escape(w)}</b> ({round(low * n_w)} of {n_w} test inputs right)")
        out.append(f"<p>The localizer's worst word: {', '.join(parts)}, accuracy {low:.2f}.</p>")
    elif words:
        out.append("<p>The localizer makes no error on its test inputs.</p>")
    return "\n".join(out)


def render_html(metrics: dict, config: dict, name: str) -> str:
    loc, act, nm = metrics["localizer"], metrics["action"], metrics["naming"]
    gen = metrics.get("generalisation", {})
    headline = [
        ("localizer test accuracy", loc.get("test_accuracy"), "~0.95"),
        ("localizer train accuracy", loc.get("train_accuracy"), "–"),
        (f"action success ({act.get('target_source')} target)", act.get("success_rate"),
         "\"sufficient for achieving the task\""),
        *[(f"action success: {a}", dig(act, f"by_action.{a}"), "") for a in ACTIONS],
        *[(f"action success: {s} slot", dig(act, f"by_position.{s}"), "") for s in SLOTS],
        ("action success, true target", dig(act, "with_truth.success_rate"), ""),
        ("action success, localizer's target", dig(act, "with_localizer.success_rate"), ""),
        *([("action success, the same episodes judged at the time limit", dig(act, "held_to_end.success_rate"), "")]
          if "held_to_end" in act else []),
        *([("action success from the rest region", dig(act, "from_rest.success_rate"), ""),
           ("pushes that pulled the target towards the robot", act.get("push_toward_robot_rate"), ""),
           ("chains of 5: mean commands completed in a row", dig(metrics, "chains.mean_completed"), ""),
           ("namer: steps to name a new command", nm.get("switch_latency_steps"), "")]
          if "from_rest" in act else []),
        ("held-out pairs (held-out actor)", dig(gen, "heldout.success_rate"), "journal: generalises"),
        ("changed command (judged on the new one)", dig(gen, "switch.success_rate"), "journal: adapts"),
        ("namer sentence accuracy (end of episode)", nm.get("sentence_accuracy"), "–"),
        ("namer verb accuracy", nm.get("verb_accuracy"), "–"),
        ("namer object-word accuracy", nm.get("object_accuracy"), "–"),
        ("indecisive outputs (2+ object units > 0.5)", nm.get("indecisive_rate"), "~0.15"),
        ("verb onset step (mean)", nm.get("verb_onset_step"), "a few steps after movement onset"),
        ("object-word onset step (mean)", nm.get("object_onset_step"), "a few steps after movement onset"),
    ]
    comparison = metrics.get("naming_comparison", {})
    comp_rows = [(k, v.get("sentence_accuracy"), v.get("verb_accuracy"), v.get("object_accuracy"),
                  v.get("indecisive_rate")) for k, v in comparison.items()]
    errors = loc.get("test_errors") or {}
    word_rows = [(w, d.get("n"), d.get("accuracy")) for w, d in (errors.get("by_word") or {}).items()]
    slot_rows = [(s, d.get("n"), d.get("accuracy")) for s, d in (errors.get("by_slot") or {}).items()]
    training = act.get("training") or {}
    sw = gen.get("switch") or {}
    held = gen.get("heldout") or {}
    title = f"actionwords run: seed {metrics.get('seed')}" + (" (quick budget)" if metrics.get("quick") else "")
    parts = [
        "<!DOCTYPE html>",
        "<html lang=\"en\"><head><meta charset=\"utf-8\">",
        f"<title>{html.escape(title)}</title>",
        "<style>body{font-family:sans-serif;max-width:1150px;margin:1em auto;color:#222}"
        "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}"
        "th{background:#f0f0f0}figure{margin:1em 0}img{max-width:100%;border:1px solid #eee}"
        "figcaption{font-size:0.9em;color:#555}pre{background:#f7f7f7;padding:0.5em;font-size:0.8em;"
        "max-height:30em;overflow:auto}.warn{color:#a00}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        f"<p>Run folder <code>{html.escape(name)}</code>. Target position seen by the actor: "
        f"<b>{html.escape(str(act.get('target_source')))}</b>. {act.get('episodes_trained')} training episodes, "
        f"{act.get('eval_episodes')} greedy evaluation episodes per condition (evaluation seed "
        f"{metrics.get('eval_seed')}). Reference: Farkaš (ICDL-EPIROB 2011); Farkaš, Malík &amp; Rebrová "
        "(Front. Neurorobot. 2012).</p>",
    ]
    if metrics.get("quick"):
        parts.append("<p class=\"warn\">Quick budget: a smoke test, not an experiment. The numbers mean nothing.</p>")
    parts.append(reading(metrics, config))
    parts += [
        "<h2>Headline: ours vs the paper</h2>",
        _table(headline, ("measure", "ours", "paper")),
        "<h2>Target localizer</h2>",
        _figure("localizer.png", "Localizer accuracy on the train and test parts of the 216 inputs, and over epochs; "
                                 "dashed: the paper's ~95%."),
        "<h3>Test errors by word and by slot</h3>",
        "<div style=\"display:flex;gap:2em\">" + _table(word_rows, ("word", "n", "accuracy"))
        + _table(slot_rows, ("true slot", "n", "accuracy")) + "</div>",
        "<h2>Action learner (CACLA)</h2>",
        _figure("action_success.png", "Greedy success from novel initial postures, by action and by slot, with the "
                                      "localizer's target position and with the true one."),
        _figure("action_pairs.png", "Success by (action, slot) pair."),
        _figure("learning_curve.png", "Learning curves (exploring episodes): success and return, trailing moving "
                                      "averages (their windows in the titles), per action."),
        f"<p>Last fifth of training: success {_fmt(training.get('final_fifth_success_rate'))}, "
        f"mean return {_fmt(training.get('final_fifth_mean_return'))}.</p>",
        _figure("trajectories.png", "Hand (fingertip) trajectories of greedy episodes, from above and from the side."),
        "<h2>Generalisation</h2>",
        _figure("generalisation.png", "Novel postures, true vs localizer's target, held-out action-slot pairs, "
                                      "changed command half way."),
    ]
    if held:
        parts.append(f"<p>Held-out pairs: {html.escape(', '.join(held.get('pairs', [])))} — left out of the "
                     f"held-out actor's training; its success on them {_fmt(held.get('success_rate'))}, on the "
                     f"pairs it trained on {_fmt(held.get('trained_pairs_success_rate'))}; the full actor on the "
                     f"same pairs {_fmt(held.get('full_actor_success_rate'))}.</p>")
    if sw:
        bc = sw.get("by_change") or {}
        parts.append(f"<p>Changed command: success {_fmt(sw.get('success_rate'))} (verb changed "
                     f"{_fmt(bc.get('action'))}, object changed {_fmt(bc.get('slot'))}, both "
                     f"{_fmt(bc.get('both'))}).</p>")
    parts += [
        "<h2>Action namer (echo-state network)</h2>",
        _figure("namer_outputs.png", "The namer's 9 output units over the steps of one test episode per action."),
        _figure("namer_accuracy.png", "Verb, object-word and sentence accuracy at each step of the test episodes."),
        "<h3>Linear vs tanh reservoir (same episodes; paper: linear better)</h3>",
        _table(comp_rows, ("reservoir", "sentence", "verb", "object", "indecisive")),
        "<h2>Configuration</h2>",
        f"<pre>{html.escape(json.dumps(config, indent=2))}</pre>",
        "</body></html>",
    ]
    return "\n".join(parts) + "\n"


def build(run_dir: str | os.PathLike, require_complete: bool = True, name: str | None = None) -> Path:
    """(Re)write ``plots/*.png`` and ``report.html`` from the run folder's files; returns the report's path.

    ``name``: the folder name shown in the report (default: the folder's own name).
    """
    run_dir = check_run_dir(run_dir, require_complete=require_complete)
    metrics = read_json(run_dir / "metrics.json", "metrics file")
    config = read_json(run_dir / "config.json", "run config")
    curves = read_json(run_dir / "learning_curve.json", "learning curve file")
    if not all(isinstance(x, dict) for x in (metrics, config, curves)):
        raise ValueError(f"{str(run_dir)!r}: metrics.json, config.json or learning_curve.json is corrupt")
    for key in ("localizer", "action", "naming"):
        if not isinstance(metrics.get(key), dict):
            raise ValueError(f"metrics file {str(run_dir / 'metrics.json')!r} lacks {key!r}")
    traj = _load_npz(run_dir / "trajectories.npz", "trajectory file")
    namer_rec = _load_npz(run_dir / "namer_outputs.npz", "namer output file")
    activation = str(dig(config, "namer.activation") or "linear")
    plots = run_dir / "plots"
    plots.mkdir(exist_ok=True)
    try:
        plot_localizer(metrics, curves, plots / "localizer.png")
        plot_action_success(metrics, plots / "action_success.png")
        plot_action_pairs(metrics, plots / "action_pairs.png")
        plot_learning_curve(curves, plots / "learning_curve.png")
        plot_trajectories(traj, plots / "trajectories.png")
        plot_namer_outputs(namer_rec, activation, plots / "namer_outputs.png")
        plot_namer_accuracy(metrics, plots / "namer_accuracy.png")
        plot_generalisation(metrics, plots / "generalisation.png")
    except (KeyError, IndexError, TypeError) as exc:
        raise ValueError(f"{str(run_dir)!r}: a record file is corrupt or incomplete ({type(exc).__name__}: {exc})") \
            from None
    out = run_dir / "report.html"
    write_text(out, render_html(metrics, config, name or run_dir.name))
    return out
