"""The performance figures of ``actionwords bench`` as a script (same code: ``actionwords.bench``).

    nice -n 19 python benchmarks/bench_env.py --json          # env, CACLA, data set, localizer, namer
    nice -n 19 python benchmarks/bench_env.py --json --train  # + a whole default train: wall time, stages, peak RSS

With ``--train`` it adds ``train_cpu_s``: the CPU seconds (user + system) of the
child ``train`` process.  The code is single-threaded, so on a machine that
other jobs share this is closer to the unshared wall time than ``train_seconds``.
``--cpu-clock`` times the in-process figures with the process's CPU clock for
the same reason.
"""

import argparse
import json
import resource
import sys
import time
import types

from actionwords import bench


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="actionwords performance benchmark (see docs/PERFORMANCE.md)")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    p.add_argument("--train", action="store_true", help="also time a whole default train run (child process)")
    p.add_argument("--quick", action="store_true", help="fewer repetitions (and a --quick train)")
    p.add_argument("--cpu-clock", action="store_true",
                   help="time with this process's CPU clock instead of the wall clock (a machine shared with "
                        "other jobs); env, CACLA and module figures only")
    args = p.parse_args(argv)
    if args.cpu_clock:
        # every figure of actionwords.bench is a time.perf_counter() difference: read the CPU clock instead
        bench.time = types.SimpleNamespace(perf_counter=time.process_time)
        figures = {}
        figures.update(bench.bench_env(500 if args.quick else 2000))
        figures.update(bench.bench_cacla(1000 if args.quick else 5000, 3 if args.quick else 20))
        figures.update(bench.bench_modules())
        figures["machine"] = bench.machine()
        figures["clock"] = "process_time"
    else:
        figures = bench.run(train=args.train, quick=args.quick)
    if args.train:
        child = resource.getrusage(resource.RUSAGE_CHILDREN)
        figures["train_cpu_s"] = child.ru_utime + child.ru_stime
    with open("/proc/loadavg") as f:
        figures["loadavg_1min"] = float(f.read().split()[0])
    if args.json:
        print(json.dumps(figures, indent=2, sort_keys=True))
    else:
        for k, v in figures.items():
            if k != "machine":
                print(f"{k:32s} {v:12.4g}" if isinstance(v, float) else f"{k:32s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
