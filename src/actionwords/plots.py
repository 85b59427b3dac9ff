"""The plots of a run (``plots/*.png``), each drawn from the run folder's records alone.

Used by ``report.build``; every figure is written atomically (``save_figure``).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
import numpy as np  # noqa: E402

from actionwords.analysis.stats import PAPER  # noqa: E402
from actionwords.lexicon import ACTIONS, OBJECT_WORDS, SLOTS  # noqa: E402
from actionwords.fileio import atomic_path  # noqa: E402
from actionwords.jsonio import dig  # noqa: E402


ACTION_COLORS = {"point": "#1f77b4", "touch": "#2ca02c", "push": "#d62728"}
#: namer units: verbs solid in neutral colours, colour words dashed in their own colour
UNIT_COLORS = {"point": "#444444", "touch": "#9467bd", "push": "#ff7f0e", "red": "#d62728", "green": "#2ca02c",
               "blue": "#1f77b4", "block": "#8c564b", "cylinder": "#17becf", "ball": "#e377c2"}
#: colours for verbs without one of their own, taken in turn (those already in use skipped)
SPARE_COLORS = ("#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf", "#7f7f7f", "#ff7f0e", "#393b79",
                "#637939", "#8c6d31", "#843c39", "#7b4173")


def _colors_for(names, known: dict[str, str]) -> dict[str, str]:
    """``known``'s colour for each name it has; the others, in order, the next spare colour not yet in use."""
    out = {n: known[n] for n in names if n in known}
    spare = [c for c in SPARE_COLORS if c not in out.values()] or list(SPARE_COLORS)
    for k, n in enumerate(n for n in names if n not in known):
        out[n] = spare[k % len(spare)]
    return out


def action_colors(actions=ACTIONS) -> dict[str, str]:
    """A line colour per verb: the paper's verbs keep theirs, another verb gets a spare one."""
    return _colors_for(list(actions), ACTION_COLORS)


def unit_colors(actions=ACTIONS, words=OBJECT_WORDS) -> dict[str, str]:
    """A line colour per namer unit (the verbs, then the object words)."""
    return _colors_for(list(actions) + list(words), UNIT_COLORS)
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


def plot_action_success(metrics: dict, path: Path, actions=ACTIONS, slots=SLOTS) -> None:
    act = metrics["action"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), sharey=True, layout="constrained")
    for ax, group, names in ((axes[0], "by_action", actions), (axes[1], "by_position", slots)):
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


def plot_action_pairs(metrics: dict, path: Path, actions=ACTIONS, slots=SLOTS) -> None:
    act = metrics["action"]
    fig, axes = plt.subplots(1, 2, figsize=(9.5, 3.4), layout="constrained")
    for ax, cond, title in ((axes[0], "with_localizer", "localizer's target"), (axes[1], "with_truth", "true target")):
        grid = np.array([[_num(dig(act, f"{cond}.by_pair").get(f"{a} {s}") if dig(act, f"{cond}.by_pair") else None)
                          for s in slots] for a in actions])
        im = ax.imshow(grid, vmin=0, vmax=1, cmap="viridis")
        for i in range(len(actions)):
            for j in range(len(slots)):
                v = grid[i, j]
                ax.text(j, i, "–" if not np.isfinite(v) else f"{v:.2f}", ha="center", va="center",
                        color="w" if (not np.isfinite(v) or v < 0.6) else "k")
        ax.set_xticks(range(len(slots)), slots)
        ax.set_yticks(range(len(actions)), actions if ax is axes[0] else [])  # one set of row labels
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


def plot_learning_curve(curves: dict, path: Path, actions=ACTIONS) -> None:
    cur = curves.get("action", {})
    colors = action_colors(actions)
    n = len(cur.get("episode", []))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 3.8), layout="constrained")
    window, w = learning_curve_windows(n)
    if n:
        ep = np.asarray(cur["episode"])
        acts = np.asarray(cur["action"])
        succ = np.asarray(cur["success"], dtype=float)
        ret = np.asarray(cur["return"], dtype=float)
        for a, name in enumerate(actions):
            m = acts == a
            if m.any():
                ys, yr = smooth(succ[m], w), smooth(ret[m], w)
                ax1.plot(ep[m], ys, color=colors[name], label=_label(name, ys))
                ax2.plot(ep[m], yr, color=colors[name], label=_label(name, yr))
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


def plot_trajectories(traj: dict, path: Path, actions=ACTIONS, slots=SLOTS) -> None:
    colors = action_colors(actions)
    fig, (top, side) = plt.subplots(1, 2, figsize=(11, 4.4))
    slot_xy = traj.get("slot_xy", np.zeros((0, 2)))
    table_z = float(traj.get("table_height", 0.0))
    for k, (x, y) in enumerate(slot_xy):
        top.add_patch(plt.Rectangle((y - 0.025, x - 0.025), 0.05, 0.05, color="#bbb", zorder=0))
        top.text(y, x - 0.045, slots[k] if k < len(slots) else str(k), ha="center", fontsize=8, color="#555")
        side.add_patch(plt.Rectangle((x - 0.025, table_z), 0.05, 0.05, color="#ddd", zorder=0))
    side.axhline(table_z, color="#8b5a2b", lw=2, label="table")
    seen, failed_drawn = set(), False
    for i in range(len(traj.get("action", []))):
        name = actions[int(traj["action"][i])]
        h = traj["hand"][i]
        h = h[np.isfinite(h).all(axis=1)]
        if len(h) == 0:
            continue
        ls = "-" if bool(traj["success"][i]) else "--"
        seen.add(name)
        failed_drawn = failed_drawn or not bool(traj["success"][i])
        top.plot(h[:, 1], h[:, 0], ls, color=colors[name], lw=1.2)
        side.plot(h[:, 0], h[:, 2], ls, color=colors[name], lw=1.2)
        for ax, (u, v) in ((top, (h[:, 1], h[:, 0])), (side, (h[:, 0], h[:, 2]))):
            ax.plot(u[0], v[0], "o", color=colors[name], ms=4)
            ax.plot(u[-1], v[-1], "x", color=colors[name], ms=6)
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
    handles = [Line2D([], [], color=colors[a], lw=1.2, label=a) for a in actions if a in seen]
    if failed_drawn:
        handles.append(Line2D([], [], color="#555", lw=1.2, ls="--", label="failed"))
    if handles:
        top.legend(handles=handles, fontsize=8, loc="upper left", bbox_to_anchor=(0.0, -0.16), ncol=len(handles),
                   frameon=False)  # below the axes, clear of the paths and the slots
    save_figure(fig, path)


def plot_namer_chain(rec: dict, activation: str, path: Path, actions=ACTIONS, words=OBJECT_WORDS) -> None:
    """The namer's outputs through one chain of commands (the stream protocol), a band per window."""
    y = rec[f"outputs_{activation}"][0]
    starts = list(rec["window_start"]) + [len(y)]
    units = list(actions) + list(words)
    colors = unit_colors(actions, words)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(12, 5.4), sharex=True, layout="constrained")
    for u, name in enumerate(units):
        ax = top if u < len(actions) else bottom
        ax.plot(np.arange(len(y)), y[:, u], color=colors[name], lw=1.3, label=_label(name, y[:, u]))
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


def plot_namer_outputs(rec: dict, activation: str, path: Path, actions=ACTIONS, words=OBJECT_WORDS) -> None:
    if "window_start" in rec:
        return plot_namer_chain(rec, activation, path, actions, words)
    outputs = rec.get(f"outputs_{activation}")
    commands = rec.get("command", np.array([]))
    n = max(1, len(commands))
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n + 1.2, 3.6), sharey=True, squeeze=False, layout="constrained")
    units = list(actions) + list(words)
    colors = unit_colors(actions, words)
    for i in range(len(commands)):
        ax = axes[0, i]
        y = outputs[i]
        for u, name in enumerate(units):
            ax.plot(np.arange(len(y)), y[:, u], "-" if u < len(actions) else "--", color=colors[name],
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
    n_full = len(bars)  # the full actor's conditions; then the held-out actor's and the changed command
    if "heldout" in gen:
        bars += [("held-out pairs\n(held-out actor)", dig(gen, "heldout.success_rate")),
                 ("trained pairs\n(held-out actor)", dig(gen, "heldout.trained_pairs_success_rate")),
                 ("same pairs\n(full actor)", dig(gen, "heldout.full_actor_success_rate"))]
    if "switch" in gen:
        bars.append(("changed\ncommand", dig(gen, "switch.success_rate")))
    fig, ax = plt.subplots(figsize=(max(6, 1.3 * len(bars)), 3.8))
    vals = [_num(v) for _, v in bars]
    ax.bar(range(len(bars)), vals, color=["#1f77b4"] * n_full + ["#9467bd"] * (len(bars) - n_full))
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
