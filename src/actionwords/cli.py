"""The ``actionwords`` command.

    actionwords train [--config FILE] [--seed N] [--out DIR] [--quick] [--no-progress] [--jobs J]
    actionwords evaluate DIR [--seed N] [--json] [--no-progress] [--jobs J]
    actionwords act DIR "COMMAND" [--then COMMAND ...] [--switch-at K] [--scene SCENE] [--seed N]
                    [--video FILE] [--json] [--verbose] [--no-progress]
    actionwords report DIR
    actionwords sweep --seeds N [--jobs J] [--out DIR] [--quick] [--config FILE] [--no-progress]
                      [--backend local|ray] [--address ADDR]
    actionwords bench [--json] [--train] [--quick] [--config FILE]
    actionwords serve DIR [--host 127.0.0.1] [--port 8000]

Bad input (unknown words, a malformed command or scene, a missing or corrupt
run folder, a bad config, an ``--out`` that is taken) ends with one line
``actionwords: error: ...`` on stderr and exit status 2; Ctrl-C with status
130, leaving no half-written run.  A bad option value always reads
``argument --OPTION: invalid value 'VALUE': ... is needed``.  ``--no-progress``
prints one line per finished stage instead of bars.
"""

from __future__ import annotations

import argparse
import ctypes
import sys
from typing import Sequence

PROG = "actionwords"


class UsageError(Exception):
    """A bad command line (argparse's complaint), reported in one line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, not usage + message
        raise UsageError(f"{message} (see '{self.prog} --help')")


def _integer(low: int, high: int | None, needed: str):
    """An argparse type: an integer in [low, high) (no upper bound if ``high`` is None), one message for all."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            v = None
        if v is None or v < low or (high is not None and v >= high):
            raise argparse.ArgumentTypeError(f"invalid value {text!r}: {needed} is needed")
        return v

    return parse


_seed = _integer(0, 2**32, "an integer in [0, 2**32)")
_positive = _integer(1, None, "an integer >= 1")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Grounded action learning and naming in a simulated iCub (Farkas 2011).")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    t = sub.add_parser("train", help="train localizer, action learner and namer; write a run folder")
    t.add_argument("--config", metavar="FILE", help="TOML or JSON file setting any part of the config")
    t.add_argument("--seed", type=_seed, help="root seed (overrides the config's)")
    t.add_argument("--out", metavar="DIR", help="run folder to create (default: runs/seed<N>-<time>)")
    t.add_argument("--quick", action="store_true", help="tiny budget for smoke tests (well under a minute)")
    t.add_argument("--no-progress", action="store_true", help="one line per finished stage instead of progress bars")
    t.add_argument("--jobs", type=_positive, help="processes for the stages that can run side by side (default 2, 1 "
                                                 "on a one-CPU machine; the files are the same for any value)")

    e = sub.add_parser("evaluate", help="re-run every evaluation of a trained run")
    e.add_argument("run_dir", metavar="DIR")
    e.add_argument("--seed", type=_seed, help="evaluation seed (default: the run's seed, which reproduces "
                                              "metrics.json)")
    e.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    e.add_argument("--no-progress", action="store_true", help="one line per finished stage instead of progress bars")
    e.add_argument("--jobs", type=_positive, help="processes for the evaluations that can run side by side (default "
                                                 "as for train; the metrics are the same for any value)")

    a = sub.add_parser("act", help="give the robot commands in one scene; the namer names them step by step")
    a.add_argument("run_dir", metavar="DIR")
    a.add_argument("sentence", metavar="COMMAND", help='two words, e.g. "push red"')
    a.add_argument("--then", metavar="COMMAND", action="append", default=[],
                   help="a command that follows in the stream, the arm kept and the objects tidied (repeatable)")
    a.add_argument("--switch-at", metavar="K", type=_integer(1, None, "a step >= 1"),
                   help="the first --then replaces COMMAND at step K of its window (a changed command)")
    a.add_argument("--scene", help='left to right, e.g. "red ball, green block, blue cylinder" (default: a seeded '
                                   'random scene)')
    a.add_argument("--seed", type=_seed, help="seed of the scene and initial posture (default: the run's seed)")
    a.add_argument("--video", metavar="FILE", help="write an MP4 (or GIF) over the robot's shoulder")
    a.add_argument("--json", action="store_true", help="print one JSON object")
    a.add_argument("--verbose", action="store_true", help="one line per step: the namer's words, the hand's "
                                                           "distance to the goal, the contacts")
    a.add_argument("--no-progress", action="store_true", help="one line instead of a bar while the video renders")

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
    s.add_argument("--no-progress", action="store_true", help="one line when the sweep ends instead of a bar")
    s.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local: a pool of processes here (default); ray: one Ray task per seed "
                        "(pip install 'actionwords[ray]')")
    s.add_argument("--address", metavar="ADDR", help="with --backend ray: a running Ray cluster (e.g. HOST:6379 or "
                                                     "'auto'); without it a local Ray with --jobs CPUs is started")

    b = sub.add_parser("bench", help="run the performance benchmark")
    b.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    b.add_argument("--train", action="store_true", help="also time a whole train run (in a child process)")
    b.add_argument("--quick", action="store_true", help="fewer repetitions (and a --quick train)")
    b.add_argument("--config", metavar="FILE", help="config file: its env for the environment figures, its run "
                                                    "for --train (default: the default config)")
    w = sub.add_parser("serve", help="command the robot from a web page (a local web server)")
    w.add_argument("run_dir", metavar="DIR")
    w.add_argument("--host", default="127.0.0.1", help="interface to listen on (default 127.0.0.1: this machine only)")
    w.add_argument("--port", type=int, default=8000, help="port (default 8000; 0 takes a free one)")
    return p


# ---------------------------------------------------------------------------
# Commands
# ---------------------------------------------------------------------------


def _progress(args, default=True):
    """What a command shows while it runs: bars, or with ``--no-progress`` one line per finished stage."""
    return "lines" if getattr(args, "no_progress", False) else default


def cmd_train(args) -> int:
    from pathlib import Path

    from actionwords.config import load_config
    from actionwords.experiment.jobs import default_jobs
    from actionwords.experiment.train import default_run_dir, train_run
    from actionwords.fileio import claim_path, release_claim

    config = load_config(args.config, seed=args.seed, quick_budget=args.quick)
    out = Path(args.out) if args.out is not None else default_run_dir(config.seed)
    marker = _claim_out(out, claim_path)
    restore = _terminate_as_interrupt()
    try:
        out = train_run(config, out, progress=_progress(args), jobs=args.jobs or default_jobs())
    finally:
        restore()
        release_claim(marker)
    from actionwords.jsonio import read_json

    m = read_json(out / "metrics.json", "metrics file")
    print(summary_lines(m))
    print(f"run folder: {out}")
    return 0


def _claim_out(out, claim_path):
    """Refuse an ``--out`` that is a file, a folder with files in it, or one another train is writing; claim it.

    The claim (a marker beside the folder) is taken before anything is trained, so a second train into the
    same folder fails at once."""
    def refuse(why: str):
        raise ValueError(f"--out {str(out)!r} {why}; choose another --out")

    if out.exists() and not out.is_dir():
        refuse("is an existing file, not a folder")
    if out.is_dir() and any(out.iterdir()):
        refuse("is a folder that already exists and is not empty")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        refuse(f"cannot be made ({exc.strerror or type(exc).__name__})")
    try:
        return claim_path(out)
    except FileExistsError as exc:
        refuse(f"is being written by another train ({exc})")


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


#: the first line of the summary of a ``--quick`` run
QUICK_NOTE = "quick budget (--quick): a smoke test of the program; its numbers mean nothing about the model"


def _f(v) -> str:
    return "n/a" if v is None else f"{v:.2f}"


def summary_lines(m: dict) -> str:
    loc, act, nm = m["localizer"], m["action"], m["naming"]
    gen = m.get("generalisation", {})
    lines = [QUICK_NOTE] if m.get("quick") else []
    lines += [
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
    from actionwords.experiment.jobs import default_jobs
    from actionwords.jsonio import dumps

    metrics = evaluate_run(args.run_dir, seed=args.seed, progress=_progress(args, default=not args.json),
                           jobs=args.jobs or default_jobs())
    if args.json:
        sys.stdout.write(dumps(metrics))
    else:
        print(f"evaluation of {args.run_dir} (seed {metrics['eval_seed']})")
        print(summary_lines(metrics))
    return 0


def cmd_act(args) -> int:
    from actionwords.experiment.act import act
    from actionwords.experiment.runs import load_run, run_vocabulary
    from actionwords.jsonio import dumps
    from actionwords.progress import Progress

    # check the words (the run's verbs) before loading the networks
    vocab = run_vocabulary(args.run_dir)
    for sentence in [args.sentence, *args.then]:
        vocab.parse(sentence)
    if args.scene is not None:
        vocab.parse_scene(args.scene)
    if args.switch_at is not None and not args.then:
        raise UsageError("argument --switch-at: needs a --then command to change to")
    run = load_run(args.run_dir)
    result = act(run, args.sentence, scene=args.scene, seed=args.seed, video=args.video, then=args.then,
                 switch_at=args.switch_at, progress=Progress(_progress(args, default=not args.json)))
    if args.json:
        sys.stdout.write(dumps(result))
        return 0
    print(act_text(result, verbose=args.verbose))
    return 0


def act_text(result: dict, verbose: bool = False) -> str:
    """What ``act`` prints: per command the localizer's answer, the namer's sentence and the verdict."""
    commands = result["commands"]
    n = len(commands)
    lines = [f"scene:   {result['scene']}  (left to right)"]
    for i, c in enumerate(commands):
        lines.append(f"command: {c['command']}" if n == 1 else f"command {i + 1} of {n}: {c['command']}")
        lines.append(f"localizer: the target is in the {c['localizer_slot']} slot (truly: {c['target_slot']}); "
                     f"the actor sees the {result['target_source']}'s position")
        if verbose:
            lines.append("step  verb             object            hand-goal  contacts")
            for s in c["trace"]:
                contacts = ", ".join(s["contacts"]) or "-"
                if s["touch"]:
                    contacts += " (fingertip sensor on)"
                lines.append(f"{s['step']:4d}  {s['verb']:<6} ({s['verb_value']:+.2f})  {s['object']:<8} "
                             f"({s['object_value']:+.2f})  {100 * s['hand_to_goal']:6.1f} cm  {contacts}")
        lines.append(f"sentence: {c['sentence']}")
        lines.append(_verdict(result, c, commands[i + 1]["command"] if i + 1 < n else None))
    if "video" in result:
        lines.append(f"video: {result['video']}")
    judged = [c for c in commands if c["success"] is not None]
    if len(judged) > 1:
        ok = sum(c["success"] for c in judged)
        lines.append(f"{ok} of {len(judged)} judged commands succeeded")
    return "\n".join(lines)


def _verdict(result: dict, c: dict, following: str | None) -> str:
    if c["success"] is None:
        return f"CHANGED: \"{c['command']}\" was replaced by \"{following}\" at step {c['replaced_at']} (not judged)"
    if result.get("protocol") == "first_success":
        return (f"SUCCESS: \"{c['command']}\" succeeded in {c['steps']} steps" if c["success"]
                else f"FAILED: \"{c['command']}\": {c['reason']} (after {c['steps']} steps)")
    if c["success"]:
        return f"SUCCESS: \"{c['command']}\" at the end of its {c['steps']}-step window"
    return f"FAILED: \"{c['command']}\": {c['reason']}"


def cmd_report(args) -> int:
    from actionwords import report

    path = report.build(args.run_dir)
    print(f"report: {path}")
    return 0


def cmd_sweep(args) -> int:
    from actionwords.experiment.sweep import sweep

    out = sweep(args.seeds, jobs=args.jobs, out_dir=args.out, quick=args.quick, config_file=args.config,
                first_seed=args.first_seed, progress=_progress(args), backend=args.backend, address=args.address)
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
    for flag in ("train", "quick", "config"):
        if flag in params:
            kwargs[flag] = getattr(args, flag)
        elif getattr(args, flag):
            raise UsageError(f"this benchmark has no --{flag} option")
    result = bench.main(**kwargs)
    return result if isinstance(result, int) else 0


def cmd_serve(args) -> int:
    from actionwords.serve import serve

    return serve(args.run_dir, host=args.host, port=args.port)


COMMANDS = {"train": cmd_train, "evaluate": cmd_evaluate, "act": cmd_act, "report": cmd_report,
            "sweep": cmd_sweep, "bench": cmd_bench, "serve": cmd_serve}


def main(argv: Sequence[str] | None = None) -> int:
    from concurrent.futures import BrokenExecutor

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
    except BrokenExecutor as exc:  # a worker of train --jobs died (killed, out of memory, a crash in C)
        print(f"{PROG}: error: a worker process died ({one_line(exc) or type(exc).__name__}); "
              f"rerun with --jobs 1 to see where", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except ctypes.ArgumentError as exc:  # Ctrl-C inside a ctypes call (the EGL context of offscreen rendering)
        if "KeyboardInterrupt" not in str(exc) and not isinstance(exc.__context__, KeyboardInterrupt):
            raise
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
