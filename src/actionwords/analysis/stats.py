"""Statistics of episodes and of seeds: success rates and summaries, means with t confidence intervals.

Pure functions of plain records (the dicts ``cacla.evaluate`` and ``cacla.train``
return, the ``metrics.json`` of runs): nothing here imports the world or a
learner, so the report and the scripts that pool run folders can use them.
"""

from __future__ import annotations

import math

import numpy as np

from actionwords.jsonio import dig
from actionwords.lexicon import ACTIONS, DEFAULT_VOCABULARY, SLOTS, Vocabulary

#: the paper's values (Farkas 2011; Farkas, Malik & Rebrova 2012) where it gives one
PAPER = {
    "localizer.test_accuracy": 0.95,
    "action.success_rate": "sufficient for achieving the task",
    "naming.indecisive_rate": 0.15,
    "naming.verb_onset_step": "a few steps after the movement starts",
    "naming.object_onset_step": "a few steps after the movement starts",
    "naming_comparison.linear.sentence_accuracy": "linear reservoir better than tanh",
}

#: headline metrics (dotted paths into metrics.json), in table order, for the paper's verbs (``headline``)
HEADLINE = (
    "localizer.train_accuracy",
    "localizer.test_accuracy",
    "action.success_rate",
    "action.by_action.point",
    "action.by_action.touch",
    "action.by_action.push",
    "action.by_position.left",
    "action.by_position.middle",
    "action.by_position.right",
    "action.with_truth.success_rate",
    "action.with_localizer.success_rate",
    "action.held_to_end.success_rate",
    "action.held_to_end.by_action.point",
    "action.held_to_end.by_action.touch",
    "action.held_to_end.by_action.push",
    "action.from_rest.success_rate",
    "action.push_toward_robot_rate",
    "chains.mean_completed",
    "generalisation.heldout.success_rate",
    "generalisation.heldout.trained_pairs_success_rate",
    "generalisation.switch.success_rate",
    "naming.sentence_accuracy",
    "naming.verb_accuracy",
    "naming.object_accuracy",
    "naming.indecisive_rate",
    "naming.verb_onset_step",
    "naming.object_onset_step",
    "naming.switch_latency_steps",
    "naming_comparison.linear.sentence_accuracy",
    "naming_comparison.tanh.sentence_accuracy",
)

#: every (action, slot) pair of the paper's verbs, in table order (a run's own: ``Vocabulary.pairs``)
ALL_COMBOS = DEFAULT_VOCABULARY.pairs


def headline(actions: tuple[str, ...] = ACTIONS, slots: tuple[str, ...] = SLOTS) -> tuple[str, ...]:
    """``HEADLINE`` with a ``by_action`` entry for each of ``actions`` (a run's verbs) and a ``by_position`` entry
    for each of ``slots`` (its table's) instead of the paper's."""
    out: list[str] = []
    for key in HEADLINE:
        head, _, name = key.rpartition(".")
        for group, first, names in (("by_action", ACTIONS[0], actions), ("by_position", SLOTS[0], slots)):
            if head.endswith(group):
                if name == first:
                    out.extend(f"{head}.{n}" for n in names)
                break
        else:
            out.append(key)
    return tuple(out)


def _rate(flags) -> float | None:
    """The share of true flags (any iterable), or None for none."""
    flags = list(flags)
    return float(np.mean(flags)) if flags else None


def summarize(results: list[dict], vocab: Vocabulary = DEFAULT_VOCABULARY) -> dict:
    """Success overall, by action, by (true) slot and by pair; mean final distance and return."""
    ok = [r["success"] for r in results]
    actions = vocab.actions
    return {
        "success_rate": _rate(ok),
        "by_action": {name: _rate([r["success"] for r in results if r["action"] == a])
                      for a, name in enumerate(actions)},
        "by_position": {name: _rate([r["success"] for r in results if r["slot"] == s])
                        for s, name in enumerate(vocab.slots)},
        "by_pair": {f"{actions[a]} {vocab.slots[s]}": _rate([r["success"] for r in results
                                                        if r["action"] == a and r["slot"] == s])
                    for a, s in vocab.pairs if any(r["action"] == a and r["slot"] == s for r in results)},
        "mean_final_distance": float(np.mean([r["final_distance"] for r in results])) if results else None,
        "mean_return": float(np.mean([r["return"] for r in results])) if results else None,
        "eval_episodes": len(results),
    }


def training_summary(curve: list[dict], vocab: Vocabulary = DEFAULT_VOCABULARY) -> dict:
    """Success and return over the last fifth of training, overall and by action."""
    tail = curve[-max(1, len(curve) // 5):]
    return {
        "episodes": len(curve),
        "episodes_goal_moved_to_attended_slot": sum(1 for r in curve if "goal_slot" in r),
        "final_fifth_success_rate": _rate([r["success"] for r in tail]),
        "final_fifth_mean_return": float(np.mean([r["return"] for r in tail])) if tail else None,
        "final_fifth_by_action": {name: _rate([r["success"] for r in tail if r["action"] == a])
                                  for a, name in enumerate(vocab.actions)},
    }


#: two-sided 95% t quantiles t_{0.975, df}, df = 1..30 (beyond: the normal's 1.96 is within 2%)
T_975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
         2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
         2.045, 2.042)


def t_quantile(df: int) -> float:
    if df < 1:
        return float("nan")
    return T_975[df - 1] if df <= len(T_975) else 1.96 + 2.4 / df  # close to the exact value for df > 30


def mean_ci(values: list[float]) -> dict:
    """Mean, sample standard deviation and the 95% t confidence interval of the mean."""
    v = np.array([x for x in values if x is not None], dtype=float)
    n = len(v)
    if n == 0:
        return {"n": 0, "mean": None, "std": None, "ci95": [None, None]}
    mean = float(v.mean())
    if n == 1:
        return {"n": 1, "mean": mean, "std": None, "ci95": [None, None]}
    sd = float(v.std(ddof=1))
    half = t_quantile(n - 1) * sd / math.sqrt(n)
    return {"n": n, "mean": mean, "std": sd, "ci95": [mean - half, mean + half]}


def summarize_runs(metrics_list: list[dict], seeds: list[int], keys: tuple[str, ...] = HEADLINE) -> dict:
    table = {}
    for key in keys:
        stats = mean_ci([dig(m, key) for m in metrics_list])
        stats["paper"] = PAPER.get(key)
        stats["values"] = [dig(m, key) for m in metrics_list]
        table[key] = stats
    return {"seeds": seeds, "n_runs": len(metrics_list), "metrics": table}


def summary_markdown(summary: dict, command: str) -> str:
    def fmt(v) -> str:
        return "–" if v is None else f"{v:.3f}"

    lines = [f"# actionwords: {summary['n_runs']} seeds ({', '.join(map(str, summary['seeds']))})", "",
             f"Made by `{command}`" + (f" at commit {summary['commit'][:10]}" if summary.get("commit") else "")
             + " (the resolved config is in summary.json).", "",
             "| metric | mean | std | 95% CI | paper |", "|---|---|---|---|---|"]
    for key, s in summary["metrics"].items():
        lo, hi = s["ci95"]
        ci = "–" if lo is None else f"[{lo:.3f}, {hi:.3f}]"
        paper = s["paper"]
        paper = "" if paper is None else (f"{paper:.2f}" if isinstance(paper, float) else str(paper))
        lines.append(f"| {key} | {fmt(s['mean'])} | {fmt(s['std'])} | {ci} | {paper} |")
    failed = summary.get("failed") or []
    if failed:
        lines += ["", f"Failed seeds (not in the table): {', '.join(map(str, failed))}."]
    lines += ["", "Onset steps count from 0 (the first step of the episode); CI: mean +- t(0.975, n-1) sd / sqrt(n).",
              ""]
    return "\n".join(lines)
