"""The performance figures of ``actionwords bench`` as a script (same code: ``actionwords.bench``).

    nice -n 19 python benchmarks/bench_env.py --json          # env, CACLA, data set, localizer, namer
    nice -n 19 python benchmarks/bench_env.py --json --train  # + a whole default train: wall time, stages, peak RSS

``train_cpu_s`` (with ``--train``: the CPU seconds, user + system, of the child
``train`` process) is closer to the unshared wall time than ``train_seconds`` on
a machine that other jobs share, as the code is single-threaded.
``--cpu-clock`` times the in-process figures with the process's CPU clock for
the same reason.
"""

import argparse
import sys
import time
import types

from actionwords import bench


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="actionwords performance benchmark (see docs/PERFORMANCE.md)")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    p.add_argument("--train", action="store_true", help="also time a whole train run (child process): the "
                                                         "default's, or --config's")
    p.add_argument("--quick", action="store_true", help="fewer repetitions (and a --quick train)")
    p.add_argument("--config", metavar="FILE", help="config file: its env for the environment figures, its run "
                                                    "for --train")
    p.add_argument("--cpu-clock", action="store_true",
                   help="time with this process's CPU clock instead of the wall clock (a machine shared with "
                        "other jobs); env, CACLA and module figures only")
    args = p.parse_args(argv)
    if args.config:
        from actionwords.config import load_config

        try:
            loaded = load_config(args.config)  # refused here, before any timing
        except (OSError, ValueError) as exc:
            print(f"bench_env: error: {exc}", file=sys.stderr)
            return 2
    else:
        loaded = None
    if args.cpu_clock:
        # every figure of actionwords.bench is a time.perf_counter() difference: read the CPU clock instead
        bench.time = types.SimpleNamespace(perf_counter=time.process_time)
        figures = {"loadavg_1min_start": bench.loadavg()}
        figures.update(bench.bench_env_repeated(500 if args.quick else 2000, 3, loaded and loaded.env,
                                                loaded and loaded.vocabulary))
        figures.update(bench.bench_cacla(1000 if args.quick else 5000, 3 if args.quick else 20))
        figures.update(bench.bench_modules())
        figures["loadavg_1min_end"] = bench.loadavg()
        figures["machine"] = bench.machine()
        figures["clock"] = "process_time"
    else:
        figures = bench.run(train=args.train, quick=args.quick, config=args.config)
    bench.print_figures(figures, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
