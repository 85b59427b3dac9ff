"""The ``actionwords`` command (SPEC section 5).

    actionwords train [--config FILE] [--seed N] [--out DIR] [--quick]
    actionwords evaluate DIR [--seed N] [--json]
    actionwords act DIR "COMMAND" [--scene SCENE] [--seed N] [--video FILE] [--json]
    actionwords report DIR
    actionwords sweep --seeds N [--jobs J] [--out DIR] [--quick] [--config FILE] [--backend local|ray] [--address ADDR]
    actionwords bench [--json] [--train] [--quick]

Bad input (unknown words, a malformed command or scene, a missing or corrupt
run folder, a bad config) ends with one line ``actionwords: error: ...`` on
stderr and exit status 2; Ctrl-C with status 130, leaving no half-written run.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

PROG = "actionwords"


class UsageError(Exception):
    """A bad command line (argparse's complaint), reported in one line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, not usage + message
        raise UsageError(f"{message} (see '{self.prog} --help')")


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid seed {text!r}: an integer >= 0 is needed") from None
    if not 0 <= v < 2**32:
        raise argparse.ArgumentTypeError(f"invalid seed {text!r}: an integer in [0, 2**32) is needed")
    return v


def _positive(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid count {text!r}: an integer >= 1 is needed") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"invalid count {text!r}: an integer >= 1 is needed")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Grounded action learning and naming in a simulated iCub (Farkas 2011).")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    t = sub.add_parser("train", help="train localizer, action learner and namer; write a run folder")
    t.add_argument("--config", metavar="FILE", help="TOML or JSON file setting any part of the config")
    t.add_argument("--seed", type=_seed, help="root seed (overrides the config's)")
    t.add_argument("--out", metavar="DIR", help="run folder to create (default: runs/seed<N>-<time>)")
    t.add_argument("--quick", action="store_true", help="tiny budget for smoke tests (well under a minute)")
    t.add_argument("--no-progress", action="store_true", help="no progress bars")

    e = sub.add_parser("evaluate", help="re-run every evaluation of a trained run")
    e.add_argument("run_dir", metavar="DIR")
    e.add_argument("--seed", type=_seed, help="evaluation seed (default: the run's seed, which reproduces "
                                              "metrics.json)")
    e.add_argument("--json", action="store_true", help="print the metrics as one JSON object")

    a = sub.add_parser("act", help="run one command in one scene and name it step by step")
    a.add_argument("run_dir", metavar="DIR")
    a.add_argument("sentence", metavar="COMMAND", help='two words, e.g. "push red"')
    a.add_argument("--scene", help='left to right, e.g. "red ball, green block, blue cylinder" (default: a seeded '
                                   'random scene)')
    a.add_argument("--seed", type=_seed, help="seed of the scene and initial posture (default: the run's seed)")
    a.add_argument("--video", metavar="FILE", help="write an MP4 (or GIF) of the episode")
    a.add_argument("--json", action="store_true", help="print one JSON object")

    r = sub.add_parser("report", help="rebuild the plots and report.html of a run folder")
    r.add_argument("run_dir", metavar="DIR")

    s = sub.add_parser("sweep", help="train many seeds in parallel and summarise them")
    s.add_argument("--seeds", type=_positive, required=True, help="number of seeds (0 .. N-1)")
    s.add_argument("--first-seed", type=_seed, default=0, help="first seed (default 0)")
    s.add_argument("--jobs", type=_positive, help="seeds at a time (default 1; with --backend ray --address: as many "
                                                 "as the cluster's CPUs take)")
    s.add_argument("--out", metavar="DIR", help="sweep folder (default: runs/sweep-<time>)")
    s.add_argument("--quick", action="store_true", help="tiny budget per seed")
    s.add_argument("--config", metavar="FILE", help="config file for every seed")
    s.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local: a pool of processes here (default); ray: one Ray task per seed "
                        "(pip install 'actionwords[ray]')")
    s.add_argument("--address", metavar="ADDR", help="with --backend ray: a running Ray cluster (e.g. HOST:6379 or "
                                                     "'auto'); without it a local Ray with --jobs CPUs is started")

    b = sub.add_parser("bench", help="run the performance benchmark")
    b.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    b.add_argument("--train", action="store_true", help="also time a whole train run (in a child process)")
    b.add_argument("--quick", action="store_true", help="fewer repetitions (and a --quick train)")
    return p


# ---------------------------------------------------------------------------
# Commands
# ---------------------------------------------------------------------------


def cmd_train(args) -> int:
    from actionwords.config import load_config
    from actionwords.experiment.train import train_run

    config = load_config(args.config, seed=args.seed, quick_budget=args.quick)
    restore = _terminate_as_interrupt()
    try:
        out = train_run(config, args.out, progress=not args.no_progress)
    finally:
        restore()
    from actionwords.jsonio import read_json

    m = read_json(out / "metrics.json", "metrics file")
    print(summary_lines(m))
    print(f"run folder: {out}")
    return 0


def _terminate_as_interrupt():
    """SIGTERM (a scheduler's kill) ends a train like Ctrl-C: the partial run folder is removed.

    Returns a function that puts the previous handler back."""
    import signal
    import threading

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    previous = signal.signal(signal.SIGTERM, interrupt)
    return lambda: signal.signal(signal.SIGTERM, previous)


def _f(v) -> str:
    return "n/a" if v is None else f"{v:.2f}"


def summary_lines(m: dict) -> str:
    loc, act, nm = m["localizer"], m["action"], m["naming"]
    gen = m.get("generalisation", {})
    lines = [
        f"localizer   train {_f(loc['train_accuracy'])}  test {_f(loc['test_accuracy'])}  (paper: test ~0.95)",
        f"actor       success {_f(act['success_rate'])}  "
        + "  ".join(f"{k} {_f(v)}" for k, v in act["by_action"].items())
        + f"  ({act.get('target_source')} target, {act['eval_episodes']} episodes)",
        "            by slot " + "  ".join(f"{k} {_f(v)}" for k, v in act["by_position"].items())
        + f"  | true target {_f(act['with_truth']['success_rate'])}"
        + f"  localizer's {_f(act['with_localizer']['success_rate'])}",
    ]
    if "held_to_end" in act:
        held = act["held_to_end"]
        lines.append("            judged at the time limit " + _f(held["success_rate"]) + "  "
                     + "  ".join(f"{k} {_f(v)}" for k, v in held["by_action"].items()))
    extra = []
    if "heldout" in gen:
        extra.append(f"held-out pairs {_f(gen['heldout']['success_rate'])}")
    if "switch" in gen:
        extra.append(f"changed command {_f(gen['switch']['success_rate'])}")
    if extra:
        lines.append("            " + "  ".join(extra))
    if "from_rest" in act:
        lines.append(f"            from rest {_f(act['from_rest']['success_rate'])}  pushes pulled towards the robot "
                     f"{_f(act.get('push_toward_robot_rate'))}  chains: {_f(m['chains']['mean_completed'])} of "
                     f"{m['chains']['length']} in a row  (judged at the end of {m['protocol']['window_steps']}-step "
                     f"windows)")
    tail = (f"latency after a change {_f(nm['switch_latency_steps'])} steps" if "switch_latency_steps" in nm
            else f"onset verb {_f(nm['verb_onset_step'])} object {_f(nm['object_onset_step'])}")
    lines.append(
        f"namer       sentence {_f(nm['sentence_accuracy'])}  verb {_f(nm['verb_accuracy'])}  "
        f"object {_f(nm['object_accuracy'])}  indecisive {_f(nm['indecisive_rate'])} (paper ~0.15)  " + tail
    )
    return "\n".join(lines)


def cmd_evaluate(args) -> int:
    from actionwords.experiment.evaluate import evaluate_run
    from actionwords.jsonio import dumps

    metrics = evaluate_run(args.run_dir, seed=args.seed, progress=not args.json)
    if args.json:
        sys.stdout.write(dumps(metrics))
    else:
        print(f"evaluation of {args.run_dir} (seed {metrics['eval_seed']})")
        print(summary_lines(metrics))
    return 0


def cmd_act(args) -> int:
    from actionwords.lexicon import Command, Scene
    from actionwords.experiment.act import act
    from actionwords.experiment.runs import load_run
    from actionwords.jsonio import dumps

    # check the words before loading anything
    Command.parse(args.sentence)
    if args.scene is not None:
        Scene.parse(args.scene)
    run = load_run(args.run_dir)
    result = act(run, args.sentence, scene=args.scene, seed=args.seed, video=args.video)
    if args.json:
        sys.stdout.write(dumps(result))
        return 0
    print(f"command: {result['command']}")
    print(f"scene:   {result['scene']}  (left to right)")
    print(f"localizer: the target is in the {result['localizer_slot']} slot "
          f"(truly: {result['target_slot']}); the actor sees the {result['target_source']}'s position")
    print("step  verb             object")
    for s in result["trace"]:
        print(f"{s['step']:4d}  {s['verb']:<6} ({s['verb_value']:+.2f})  {s['object']:<8} ({s['object_value']:+.2f})")
    print(f"sentence: {result['sentence']}")
    if "video" in result:
        print(f"video: {result['video']}")
    verdict = "SUCCESS" if result["success"] else "FAILED"
    print(f"{verdict}: \"{result['command']}\" {'succeeded' if result['success'] else 'did not succeed'} "
          f"in {result['steps']} steps")
    return 0


def cmd_report(args) -> int:
    from actionwords import report

    path = report.build(args.run_dir)
    print(f"report: {path}")
    return 0


def cmd_sweep(args) -> int:
    from actionwords.experiment.sweep import sweep

    out = sweep(args.seeds, jobs=args.jobs, out_dir=args.out, quick=args.quick, config_file=args.config,
                first_seed=args.first_seed, backend=args.backend, address=args.address)
    print((out / "summary.md").read_text(encoding="utf-8"))
    print(f"sweep folder: {out}")
    return 0


def cmd_bench(args) -> int:
    try:
        from actionwords import bench
    except ModuleNotFoundError as exc:
        if exc.name != "actionwords.bench":
            raise
        raise UsageError("the benchmark (actionwords.bench) is not part of this installation yet") from None
    import inspect

    params = inspect.signature(bench.main).parameters
    kwargs = {"json_output" if "json_output" in params else "json": args.json}
    for flag in ("train", "quick"):
        if flag in params:
            kwargs[flag] = getattr(args, flag)
        elif getattr(args, flag):
            raise UsageError(f"this benchmark has no --{flag} option")
    result = bench.main(**kwargs)
    return result if isinstance(result, int) else 0


COMMANDS = {"train": cmd_train, "evaluate": cmd_evaluate, "act": cmd_act, "report": cmd_report,
            "sweep": cmd_sweep, "bench": cmd_bench}


def main(argv: Sequence[str] | None = None) -> int:
    from actionwords.checks import one_line
    from actionwords.experiment.sweep import SweepFailed

    try:
        args = build_parser().parse_args(argv)
        return COMMANDS[args.command](args)
    except UsageError as exc:
        print(f"{PROG}: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except (ValueError, FileNotFoundError, OSError) as exc:
        print(f"{PROG}: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except SweepFailed as exc:
        print(f"{PROG}: error: {one_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
