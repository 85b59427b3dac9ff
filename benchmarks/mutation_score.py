"""The mutation score of the core rules, per file, from a finished ``mutmut run`` (docs/testing.md).

    rm -rf mutants && nice -n 15 mutmut run --max-children 2 $(python benchmarks/mutation_score.py --patterns)
    python benchmarks/mutation_score.py              # the table
    python benchmarks/mutation_score.py --survivors  # and each surviving mutant with its changed lines
    mutmut run --max-children 2 $(python benchmarks/mutation_score.py --unchecked)   # what a stopped run left

Reads ``mutmut results --all true``. The score is killed / (killed + survived), a timeout counting as
killed and a mutant that no selected test reaches ("no tests") as survived. In ``stream.py`` only the
summary functions count (``summarize_commands`` with its ``_reason_kind``, ``chain_summary``,
``switch_summary``, ``stream_naming_metrics``, ``heldout_rotation``): the rest of it drives the arm and
is checked by the end-to-end tests, too slow to run once per mutant. Equivalent mutants (no observable
change) are not taken out of the score; docs/testing.md lists them.
"""

from __future__ import annotations

import argparse
import collections
import re
import subprocess
import sys
from pathlib import Path

STREAM_SUMMARIES = {"summarize_commands", "_reason_kind", "chain_summary", "switch_summary",
                    "stream_naming_metrics", "heldout_rotation"}
KILLED = {"killed", "timeout"}
SURVIVED = {"survived", "no tests"}


def parse(text: str) -> list[tuple[str, str, str, str]]:
    """(module, function, status, mutant name) of each mutant in ``mutmut results --all true``'s output."""
    rows = []
    for line in text.splitlines():
        m = re.match(r"\s*(?P<full>(?P<name>\S+?)__mutmut_\d+): (?P<status>.+)$", line)
        if not m:
            continue
        module, _, func = m.group("name").rpartition(".")
        func = func.replace("ǁ", ".").removeprefix("x_").removeprefix("x.")
        rows.append((module, func, m.group("status").strip(), m.group("full")))
    return rows


def counted(module: str, func: str) -> bool:
    return module != "actionwords.stream" or func in STREAM_SUMMARIES


def changed_lines(name: str) -> list[str]:
    diff = subprocess.run([sys.executable, "-m", "mutmut", "show", name], capture_output=True, text=True).stdout
    return [ln for ln in diff.splitlines() if ln[:1] in "+-" and ln[:3] not in ("+++", "---")]


def patterns(pyproject: Path = Path(__file__).resolve().parents[1] / "pyproject.toml") -> list[str]:
    """The counted mutants as ``mutmut run``'s name patterns: every mutated module but ``stream``, whose
    summary functions only are named (the rule of ``counted``)."""
    import tomllib

    with open(pyproject, "rb") as f:
        files = tomllib.load(f)["tool"]["mutmut"]["only_mutate"]
    modules = [f.removeprefix("src/").removesuffix(".py").replace("/", ".") for f in files]
    out = [f"{m}.*" for m in modules if m != "actionwords.stream"]
    if "actionwords.stream" in modules:
        out += [f"actionwords.stream.x_{func}__mutmut_*" for func in sorted(STREAM_SUMMARIES)]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--survivors", action="store_true", help="list the surviving mutants and their changes")
    ap.add_argument("--unchecked", action="store_true",
                    help="print the names of the counted mutants not checked yet, one a line (for `mutmut run`)")
    ap.add_argument("--results", help="a saved `mutmut results --all true` output instead of running it")
    ap.add_argument("--patterns", action="store_true",
                    help="print the counted mutants as name patterns for `mutmut run` (from pyproject.toml)")
    args = ap.parse_args(argv)
    if args.patterns:
        print(" ".join(patterns()))
        return 0
    if args.results:
        with open(args.results, encoding="utf-8") as f:
            text = f.read()
    else:
        text = subprocess.run([sys.executable, "-m", "mutmut", "results", "--all", "true"], capture_output=True,
                              text=True, check=True).stdout
    rows = [r for r in parse(text) if counted(r[0], r[1])]
    if args.unchecked:
        print("\n".join(name for *_, status, name in rows if status == "not checked"))
        return 0
    if not rows:
        print("no mutants: run `mutmut run` first", file=sys.stderr)
        return 1
    by_file: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    survivors, other = [], []
    for module, func, status, name in rows:
        c = by_file[module + (" (summaries)" if module == "actionwords.stream" else "")]
        if status in KILLED:
            c["killed"] += 1
        elif status in SURVIVED:
            c["survived"] += 1
            c["no tests"] += status == "no tests"
            survivors.append((name, status))
        else:  # not checked, suspicious, skipped ...: a run that did not finish
            other.append(f"{name} ({status})")
    total: collections.Counter = collections.Counter()
    print(f"{'module':34s} {'killed':>6s} {'survived':>8s} {'(no tests)':>10s} {'score':>6s}")
    for key in sorted(by_file) + ["all"]:
        c = total if key == "all" else by_file[key]
        if key != "all":
            total.update(c)
        n = c["killed"] + c["survived"]
        score = f"{c['killed'] / n:.1%}" if n else "-"
        print(f"{key:34s} {c['killed']:6d} {c['survived']:8d} {c['no tests']:10d} {score:>6s}")
    if other:
        print(f"\nnot counted: {len(other)} mutants not checked (a run that did not finish; --unchecked names them)")
    if args.survivors:
        for name, status in survivors:
            print(f"\n{name} ({status})")
            for ln in changed_lines(name):
                print("    " + ln)
    return 0


if __name__ == "__main__":
    sys.exit(main())
