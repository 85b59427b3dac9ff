"""Plots and ``report.html`` of a run, rebuilt from the run folder's files alone (no retraining).

Reads ``config.json`` (its ``world.actions`` are the rows and colours of the
verbs; the paper's three where a run's config has none), ``metrics.json``, ``learning_curve.json``,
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


from actionwords.lexicon import ACTIONS, OBJECT_WORDS, SLOTS  # noqa: E402
from actionwords.fileio import write_text  # noqa: E402
from actionwords.experiment.folder import check_run_dir  # noqa: E402
from actionwords.jsonio import dig, read_json  # noqa: E402
from actionwords.plots import _load_npz, plot_action_pairs, plot_action_success, plot_generalisation, plot_learning_curve, plot_localizer, plot_namer_accuracy, plot_namer_outputs, plot_trajectories  # noqa: E402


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
    """Dotted keys whose value differs between a run's config and the band's (keys only one has are skipped,
    once the run's missing keys are filled with the values older runs were made with)."""
    from actionwords.experiment.runs import with_legacy_defaults

    a, b = _flatten(with_legacy_defaults(config)), _flatten(band_config)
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


def run_actions(config: dict) -> tuple[str, ...]:
    """The verbs of a run from its config (runs from before they were configurable: the paper's)."""
    actions = dig(config, "world.actions")
    if isinstance(actions, list) and actions and all(isinstance(a, str) for a in actions):
        return tuple(actions)
    return ACTIONS


def _names(config: dict, key: str) -> tuple[str, ...] | None:
    items = dig(config, f"world.{key}")
    if isinstance(items, list) and items and all(isinstance(i, dict) and isinstance(i.get("name"), str)
                                                 for i in items):
        return tuple(i["name"] for i in items)
    return None


def run_slots(config: dict) -> tuple[str, ...]:
    """The slots of a run's table from its config (runs from before the table was configurable: the paper's)."""
    return _names(config, "slots") or SLOTS


def run_object_words(config: dict) -> tuple[str, ...]:
    """The object words of a run's table, the colours then the shapes (older runs: the paper's)."""
    colors, shapes = _names(config, "colors"), _names(config, "shapes")
    return colors + shapes if colors and shapes else OBJECT_WORDS


def render_html(metrics: dict, config: dict, name: str) -> str:
    loc, act, nm = metrics["localizer"], metrics["action"], metrics["naming"]
    actions = run_actions(config)
    gen = metrics.get("generalisation", {})
    headline = [
        ("localizer test accuracy", loc.get("test_accuracy"), "~0.95"),
        ("localizer train accuracy", loc.get("train_accuracy"), "–"),
        (f"action success ({act.get('target_source')} target)", act.get("success_rate"),
         "\"sufficient for achieving the task\""),
        *[(f"action success: {a}", dig(act, f"by_action.{a}"), "") for a in actions],
        *[(f"action success: {s} slot", dig(act, f"by_position.{s}"), "") for s in run_slots(config)],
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
        _figure("localizer.png", "Localizer accuracy on the train and test parts of the "
                                 f"{(loc.get('n_train') or 0) + (loc.get('n_test') or 0)} inputs, and over epochs; "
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
        _figure("namer_outputs.png", f"The namer's {len(actions) + len(run_object_words(config))} output units over "
                                     "the steps of "
                                     "one test episode per action."),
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
    actions, slots, words = run_actions(config), run_slots(config), run_object_words(config)
    plots = run_dir / "plots"
    plots.mkdir(exist_ok=True)
    try:
        plot_localizer(metrics, curves, plots / "localizer.png")
        plot_action_success(metrics, plots / "action_success.png", actions, slots)
        plot_action_pairs(metrics, plots / "action_pairs.png", actions, slots)
        plot_learning_curve(curves, plots / "learning_curve.png", actions)
        plot_trajectories(traj, plots / "trajectories.png", actions, slots)
        plot_namer_outputs(namer_rec, activation, plots / "namer_outputs.png", actions, words)
        plot_namer_accuracy(metrics, plots / "namer_accuracy.png")
        plot_generalisation(metrics, plots / "generalisation.png")
    except (KeyError, IndexError, TypeError) as exc:
        raise ValueError(f"{str(run_dir)!r}: a record file is corrupt or incomplete ({type(exc).__name__}: {exc})") \
            from None
    out = run_dir / "report.html"
    write_text(out, render_html(metrics, config, name or run_dir.name))
    return out
