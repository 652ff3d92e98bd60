"""mrta failure-study: the per-strategy summary (pure) and the command's argument errors."""

from __future__ import annotations

import pytest

from mrta.cli import main
from mrta.experiment.failure_study import report, summarize


def _row(strategy: str, run: int, failures: int, recoveries: int) -> dict[str, float | int | str]:
    return {"n_poor": 2, "strategy": strategy, "run": run, "recoveries": recoveries,
            "robot_failures": failures, "failures_on_zones": 0, "tasks_lost": 0, "reauctions": 0,
            "misses": 0,
            "sim_time": 100.0}


def test_summary_pairs_failures_with_naive_over_the_same_runs() -> None:
    rows = [_row("naive", 0, 1, 4), _row("naive", 1, 2, 6), _row("naive", 2, 0, 2),
            _row("known_state", 0, 0, 1), _row("known_state", 1, 1, 3), _row("known_state", 2, 0, 2)]
    s = summarize(rows)
    assert s["naive"]["episodes"] == 3
    assert s["naive"]["recoveries"][0] == pytest.approx(4.0)
    lo, hi = s["naive"]["recoveries"][1:]
    assert lo < 4.0 < hi  # a t interval around the mean of 4, 6, 2
    diff = s["known_state"]["failures_minus_naive"]
    assert diff["mean"] == pytest.approx((-1 - 1 + 0) / 3)
    assert "failures_minus_naive" not in s["naive"]
    table = report(s)
    assert "| known_state | 3 |" in table and "-0.67" in table


def test_failure_study_refuses_zero_runs(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["failure-study", "tests/fixtures/tiny.yaml", "--runs", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--runs" in err[0]
