"""mrta failure-study: the per-strategy summary (pure) and the command's argument errors."""

from __future__ import annotations

import math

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


def test_the_exposure_table_splits_failures_by_who_failed() -> None:
    """Rows with the exposure counts get a second table: failures of degraded and of nominal
    robots and the degraded robots' work, each a mean over the strategy's episodes; rows of
    an older study (no counts) get none."""
    def row(strategy: str, run: int, degraded: int, nominal: int, tasks: int) -> dict[str, float | int | str]:
        return {**_row(strategy, run, degraded + nominal, 0), "degraded_failures": degraded,
                "nominal_failures": nominal, "degraded_tasks": tasks, "degraded_busy_s": 10.0 * tasks,
                "degraded_leg_nominal_s": 2.0 * tasks}

    rows = [row("naive", 0, 3, 0, 8), row("naive", 1, 4, 1, 6),
            row("no_cooperation", 0, 4, 0, 20), row("no_cooperation", 1, 4, 0, 22)]
    table = report(summarize(rows)).splitlines()
    naive = next(line for line in table if line.startswith("| naive | 3.50"))
    assert "| 0.50 [" in naive and "| 7.00 [" in naive and "| 70 [" in naive and "| 14.0 [" in naive
    assert any(line.startswith("| no_cooperation | 4.00 [4.00, 4.00] | 0.00") for line in table)
    old = report(summarize([_row("naive", 0, 1, 4), _row("naive", 1, 2, 6)]))
    assert "degraded" not in old


def test_an_episode_without_degraded_legs_is_left_out_of_the_leg_time() -> None:
    """Naive lost every degraded robot before it finished a leg in one episode (the
    realistic study, 2026-12-25): its leg time is NaN, which made the column's mean NaN."""
    rows = [{**_row("naive", k, 4, 0), "degraded_failures": 4, "nominal_failures": 0,
             "degraded_tasks": t, "degraded_busy_s": 5.0, "degraded_leg_nominal_s": leg}
            for k, (t, leg) in enumerate(((0, math.nan), (2, 20.0), (3, 24.0)))]
    summary = summarize(rows)["naive"]
    assert summary["degraded_leg_nominal_s"][0] == 22.0 and summary["episodes_with_degraded_legs"] == 2
    assert "| 22.0 [" in report(summarize(rows)) and "(2 of 3 episodes: none in the others)" in report(summarize(rows))


def test_failure_study_refuses_zero_runs(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["failure-study", "tests/fixtures/tiny.yaml", "--runs", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--runs" in err[0]
