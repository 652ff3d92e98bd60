"""A results folder shared by ``mrta run`` and ``mrta validate-physics``: create it, check
(or extend) its config, take its lock, load the finished runs to resume from.

``config.yaml`` pins the folder to one config. The one difference allowed is a larger
``experiment.runs``: the sweep is extended (run k keeps its common-random-number seed, so
only the new runs are computed); a smaller one is refused (it would report a subset).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml

from mrta.config import Config, config_from_dict, dump_config, replace
from mrta.errors import MrtaError
from mrta.experiment.store import RunStore, atomic_write

log = logging.getLogger(__name__)

Rows = dict[tuple[float, int, str, int], dict[str, Any]]


def prepare_out_dir(out: Path) -> None:
    """Create ``out`` (and parents); one-line errors when it cannot be written."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise MrtaError(f"{out}: cannot create the output folder ({exc.strerror})") from None
    if not os.access(out, os.W_OK):
        raise MrtaError(f"{out}: output folder is not writable")


def _stored_runs(text: str) -> int | None:
    """``experiment.runs`` of a stored config.yaml, None when unreadable."""
    try:
        runs = yaml.safe_load(text)["experiment"]["runs"]
    except (yaml.YAMLError, KeyError, TypeError):
        return None
    return runs if isinstance(runs, int) and not isinstance(runs, bool) else None


def _with_defaults(text: str, source: str) -> str | None:
    """A stored config.yaml dumped again with today's defaults filled in (keys added
    since it was written take their defaults, as when it was first read); None when it no
    longer reads as a config."""
    try:
        doc = yaml.safe_load(text)
        return dump_config(config_from_dict(doc if isinstance(doc, dict) else {}, source))
    except (yaml.YAMLError, MrtaError, ValueError, TypeError):
        return None


def prepare_out(cfg: Config, out: Path) -> None:
    """Create ``out`` or check that it holds results of this config (extending it to a
    larger ``experiment.runs``); :class:`MrtaError` otherwise, nothing written."""
    text = dump_config(cfg)
    prepare_out_dir(out)
    existing = out / "config.yaml"
    if not existing.exists():
        atomic_write(existing, text)
        return
    old = existing.read_text(encoding="utf-8")
    if old == text:
        return
    old = _with_defaults(old, str(existing)) or old  # a folder written before a new config key
    if old == text:
        return
    runs, old_runs = cfg.experiment.runs, _stored_runs(old)
    if old_runs is None or dump_config(replace(cfg, **{"experiment.runs": old_runs})) != old:
        raise MrtaError(f"{out}: holds results of a different config; use another --out "
                        "(results are never mixed)")
    if runs < old_runs:
        raise MrtaError(f"{out}: holds a sweep of {old_runs} runs per cell and strategy; "
                        f"--runs {runs} would report a subset of it: use --runs {old_runs} "
                        "(or more, to extend it) or another --out")
    log.info("extending %s from %d to %d runs per cell and strategy (runs 0..%d kept)", out,
             old_runs, runs, old_runs - 1)
    atomic_write(existing, text)


@contextmanager
def open_results(cfg: Config, out: Path) -> Iterator[tuple[RunStore, Rows]]:
    """:func:`prepare_out`, then the folder's lock and its finished rows (by run key).
    The lock is released on leaving the block."""
    prepare_out(cfg, out)
    store = RunStore(out)
    store.lock()
    try:
        yield store, store.load()
    finally:
        store.close()
