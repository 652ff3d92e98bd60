"""The sparse factor table: the exact sequential stream for small teams, keyed draws
(same value whoever asks) for large ones."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import mrta.scenario as scenario_mod
from mrta.config import Config, load_config, replace
from mrta.experiment.protocol import Cell, cell_team
from mrta.factor_table import FactorTable
from mrta.rng import generator
from mrta.scenario import EXACT_STREAM_MAX_ENTRIES, make_scenario

ROOT = Path(__file__).resolve().parents[1]


def _dense_reference(cfg: Config, team, rng: np.random.Generator) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The factor table as it was drawn before the sparse table: the scenario's draws,
    then one (n_robots, n_tasks) normal draw, poor rows clipped."""
    n, k = team.n_robots, cfg.tasks.per_robot
    rng.uniform(0.0, cfg.arena.size, size=(n, 2))
    rng.uniform(-np.pi, np.pi, size=(n, 1))
    rng.uniform(0.0, cfg.arena.size, size=(n, k, 2))
    noise = rng.normal(0.0, cfg.team.task_factor_sigma, size=(n, n * k))
    table = np.ones((n, n * k))
    for i in team.poor:
        table[i] = np.maximum(team.true_factors[i] + noise[i], cfg.team.min_factor)
    return table


@pytest.mark.parametrize("n_poor", [1, 3, 5])
def test_small_table_is_the_sequential_stream(n_poor: int) -> None:
    cfg = replace(Config(), **{"team.n_robots": 6, "tasks.per_robot": 20})
    team = cell_team(cfg, Cell(2.0, n_poor))
    sc = make_scenario(cfg, team, generator(3, "ft"))
    ref = _dense_reference(cfg, team, generator(3, "ft"))
    assert np.array_equal(np.asarray(sc.factor_table), ref)
    assert sc.factor_table.min() == ref.min()
    i = team.poor[-1]
    assert all(sc.factor_table[i, j] == ref[i, j] for j in range(ref.shape[1]))


def _large(cfg: Config, rng_path: str, threshold: int, monkeypatch: pytest.MonkeyPatch):  # type: ignore[no-untyped-def]
    monkeypatch.setattr(scenario_mod, "EXACT_STREAM_MAX_ENTRIES", threshold)
    team = cell_team(cfg, Cell(2.0, cfg.team.n_robots // 2))
    return team, make_scenario(cfg, team, generator(cfg.seed, rng_path))


def test_keyed_entries_are_the_same_whoever_asks_in_any_order(monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = replace(Config(), **{"team.n_robots": 8, "tasks.per_robot": 10})
    team, a = _large(cfg, "k", 0, monkeypatch)  # every table keyed
    _, b = _large(cfg, "k", 0, monkeypatch)
    assert a.factor_table.keyed and not a.factor_table.rows
    n, m = a.factor_table.shape
    cells = [(i, j) for i in range(n) for j in range(m)]
    first = {c: a.factor_table[c] for c in cells}
    order = np.random.default_rng(0).permutation(len(cells))
    second = {cells[k]: b.factor_table[cells[k]] for k in order}  # another strategy's order
    assert first == second
    assert np.array_equal(np.asarray(b.factor_table), np.asarray(a.factor_table))
    poor = team.poor[0]
    assert len({first[poor, j] for j in range(m)}) == m  # drawn per task, not one value
    good = next(i for i in range(n) if i not in team.poor)
    assert {first[good, j] for j in range(m)} == {1.0}
    _, other = _large(cfg, "k2", 0, monkeypatch)  # another run: other draws
    assert other.factor_table[poor, 0] != first[poor, 0]


def test_keyed_entries_follow_the_distribution(monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = replace(Config(), **{"team.n_robots": 10, "tasks.per_robot": 400,
                               "team.task_factor_sigma": 0.3})
    team, sc = _large(cfg, "dist", 0, monkeypatch)
    table = np.asarray(sc.factor_table)
    for i in team.poor:
        row = table[i]
        assert abs(row.mean() - team.true_factors[i]) < 0.02
        assert abs(row.std() - 0.3) < 0.02
    assert sc.factor_table.min() == cfg.team.min_factor  # the bound of a keyed table


def test_the_switch_is_automatic_by_size_and_spares_every_experiment_config() -> None:
    big = replace(Config(), **{"team.n_robots": 200, "tasks.per_robot": 50})
    team = cell_team(big, Cell(2.0, 100))
    table = make_scenario(big, team, generator(0, "big")).factor_table
    assert 200 * 200 * 50 > EXACT_STREAM_MAX_ENTRIES and table.keyed and not table.rows
    for path in sorted((ROOT / "experiments").glob("*.yaml")):
        cfg = load_config(path)
        n = cfg.team.n_robots
        assert n * n * cfg.tasks.per_robot <= EXACT_STREAM_MAX_ENTRIES, path.name


def test_table_indexing_and_shape() -> None:
    t = FactorTable(np.array([1.0, 1.5]), 3, rows={0: np.array([0.5, 2.0, 3.0])})
    assert t.shape == (2, 3) and t.size == 6
    assert t[0, 1] == 2.0 and t[1, 2] == 1.5 and t.min() == 0.5
    with pytest.raises(IndexError):
        t[2, 0]
    with pytest.raises(ValueError):
        FactorTable(np.ones(2), 3, rows={0: np.ones(2)})
