"""Write ``src/actionwords/assets/reference_band.json``, the band a run's report places its seed in.

    python benchmarks/reference_band.py            # from docs/results/sweep30-defaults.json

The band is computed from a documented sweep's ``summary.json`` alone: per
metric the mean over its seeds, the 95% confidence interval of that mean (as
the sweep computed it, mean +- t(0.975, n-1) sd / sqrt(n)) and the lowest and
highest seed.  It is stored under the sweep's protocol together with the
resolved configuration the seeds were trained with (without the seed), so
that the report can say when a run was trained otherwise.  A protocol without
a documented sweep has no band, and the report says so.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: protocol -> (the documented sweep, the config file its seeds were trained with; None: the defaults)
SOURCES = {"first_success": ("docs/results/sweep30-defaults.json", "configs/first_success.toml"),
           "stream": ("docs/results/sweep10-governor-budget400.json", None)}
#: the command that makes a sweep today, where the one it was made with reads otherwise (the stream's sweep ran the
#: speed governor on point and touch at 400 commands per slot as a config file before it became the default: the same
#: settings)
COMMANDS = {"stream": "actionwords sweep --seeds 10 --jobs 2 (made at commit 58131a3 as --config "
                      "configs/governor_budget400.toml, a file of commit f6035b1: the settings of today's defaults)"}


def band(summary: dict, config: dict, source: str, config_file: str | None, command: str | None = None) -> dict:
    metrics = {}
    for key, m in summary["metrics"].items():
        values = [v for v in m.get("values", []) if v is not None]
        if m.get("mean") is None or not values:
            continue
        metrics[key] = {"mean": m["mean"], "ci95": m["ci95"], "seed_min": min(values), "seed_max": max(values),
                        "n": len(values)}
    return {
        "source": source,
        "command": command or summary.get("command"),
        "config_file": config_file,
        "seeds": summary.get("seeds"),
        "metrics": metrics,
        "config": config,
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(ROOT / "src" / "actionwords" / "assets" / "reference_band.json"))
    args = p.parse_args(argv)
    from actionwords.config import load_config

    bands = {}
    for protocol, (source, config_file) in SOURCES.items():
        summary = json.loads((ROOT / source).read_text(encoding="utf-8"))
        config = load_config(ROOT / config_file if config_file else None).to_dict()
        config.pop("seed", None)
        if config["protocol"]["name"] != protocol:
            raise SystemExit(f"error: {config_file} is not of protocol {protocol!r}")
        bands[protocol] = band(summary, config, source, config_file, COMMANDS.get(protocol))
    doc = {"about": "per protocol: the mean, the 95% confidence interval of the mean and the range over the seeds of "
                    "a documented sweep (benchmarks/reference_band.py writes this file)",
           "protocols": bands}
    Path(args.out).write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(f"wrote {args.out}: {', '.join(bands)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
