"""benchmarks/mutation_score.py: the score per file from mutmut's results, the stream's drivers left out."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "mutation_score.py"
RESULTS = """\
    actionwords.cacla.x_train__mutmut_1: killed
    actionwords.cacla.x_train__mutmut_2: timeout
    actionwords.cacla.x_train__mutmut_3: survived
    actionwords.cacla.xǁMLPǁstep__mutmut_1: no tests
    actionwords.cacla.xǁMLPǁstep__mutmut_2: not checked
    actionwords.stream.x_chain_summary__mutmut_1: killed
    actionwords.stream.x_train_stream__mutmut_1: not checked
    actionwords.stream.x_train_stream__mutmut_2: survived
"""


def run(tmp_path, *args):
    results = tmp_path / "results.txt"
    results.write_text(RESULTS, encoding="utf-8")
    return subprocess.run([sys.executable, str(SCRIPT), "--results", str(results), *args], capture_output=True,
                          text=True)


def test_the_score_counts_timeouts_as_killed_and_no_tests_as_survived_and_leaves_the_drivers_out(tmp_path):
    proc = run(tmp_path)
    assert proc.returncode == 0, proc.stderr
    rows = {line.split()[0]: line.split()[1:] for line in proc.stdout.splitlines()[1:] if line.strip()
            and not line.startswith("not counted")}
    assert rows["actionwords.cacla"] == ["2", "2", "1", "50.0%"]
    assert rows["actionwords.stream"] == ["(summaries)", "1", "0", "0", "100.0%"]
    assert rows["all"] == ["3", "2", "1", "60.0%"]
    assert "not counted: 1 mutants not checked" in proc.stdout  # a run that did not finish
    assert "train_stream" not in proc.stdout


def test_unchecked_lists_the_counted_mutants_not_run_yet(tmp_path):
    proc = run(tmp_path, "--unchecked")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["actionwords.cacla.xǁMLPǁstep__mutmut_2"]


def test_patterns_name_every_counted_mutant_and_no_driver_of_the_stream(tmp_path):
    import fnmatch

    proc = subprocess.run([sys.executable, str(SCRIPT), "--patterns"], capture_output=True, text=True,
                          cwd=tmp_path)  # the project's pyproject.toml wherever it is run from
    assert proc.returncode == 0, proc.stderr
    pats = proc.stdout.split()
    assert "actionwords.cacla.*" in pats and "actionwords.tasks.push.*" in pats

    def matched(name):
        return any(fnmatch.fnmatch(name, p) for p in pats)

    names = [line.split(":")[0].strip() for line in RESULTS.splitlines()]
    assert [n for n in names if matched(n)] == [n for n in names if "train_stream" not in n]
    assert matched("actionwords.stream.x__reason_kind__mutmut_3")
    assert not matched("actionwords.stream.x_chain_sequences__mutmut_1")
