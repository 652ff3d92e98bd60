"""What ``mrta validate-physics`` evaluates: the variants of a config, and per physical cause
how much of the phase model's gain in prediction a scalar recovers.

A variant is a strategy with, for ``policy_learner``, the learner that learned its policy,
the cost model (``scalar`` or ``phases``) and the place it learned (a backend); for
``known_state`` the oracle's family (the calibrated scalar or the calibrated phase model).
``experiment.learners`` and ``experiment.models`` list what is compared; left empty, the
config's ``learning.learner`` and ``learning.model`` alone, with the short names of the
first validation (``policy_learner@kinematic``).

Names: ``naive``, ``no_cooperation``, ``known_state`` (scalar oracle), ``known_state+phases``
(phase oracle), ``pgrl+scalar@kinematic`` (learner + model @ place).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from mrta.config import Config, replace
from mrta.names import BACKENDS
from mrta.records import EpisodeResult
from mrta.scenario import Team

LEARN_BACKENDS = BACKENDS  # learn on every backend
EVAL_BACKEND = "physics"
SUFFICES = 0.9  # a scalar suffices where it recovers at least this share of the phase model's gain


@dataclass(frozen=True)
class Variant:
    """strategy; learner, model and place (learning backend) of a ``policy_learner``
    variant (None otherwise); model also names ``known_state``'s oracle family; ``short``:
    the first validation's names (one learner and model)."""

    strategy: str
    model: str
    learner: str | None = None
    place: str | None = None
    short: bool = False

    @property
    def name(self) -> str:
        if self.place is not None:
            return f"{self.strategy}@{self.place}" if self.short else f"{self.learner}+{self.model}@{self.place}"
        if self.strategy == "known_state" and self.model != "scalar" and not self.short:
            return f"known_state+{self.model}"
        return self.strategy

    @property
    def learns(self) -> bool:
        return self.place is not None

    @property
    def learn_key(self) -> tuple[str, str, str]:
        """(place, learner, model) of the learning phase this variant starts from."""
        assert self.place is not None and self.learner is not None
        return self.place, self.learner, self.model

    def eval_config(self, cfg: Config) -> Config:
        """``cfg`` on the evaluation backend with this variant's learner and model."""
        keys: dict[str, Any] = {"backend": EVAL_BACKEND, "learning.model": self.model}
        if self.learner is not None:
            keys["learning.learner"] = self.learner
        return replace(cfg, **keys)


def compared(cfg: Config) -> tuple[list[str], list[str], bool]:
    """(learners, models, short names) the validation compares."""
    e = cfg.experiment
    short = not e.learners and not e.models
    return (list(e.learners) or [cfg.learning.learner], list(e.models) or [cfg.learning.model], short)


def variant_list(cfg: Config) -> list[Variant]:
    """Every evaluated variant, in the order of ``experiment.strategies``."""
    learners, models, short = compared(cfg)
    out: list[Variant] = []
    for s in cfg.experiment.strategies:
        if s == "policy_learner":
            out += [Variant(s, m, lr, b, short) for lr in learners for m in models for b in LEARN_BACKENDS]
        elif s == "known_state":
            out += [Variant(s, m, short=short) for m in (models if not short else models[:1])]
        else:
            out.append(Variant(s, models[0] if short else "scalar", short=short))
    return out


def learn_keys(cfg: Config) -> list[tuple[str, str, str]]:
    """(place, learner, model) of every learning phase, physics first (the longest)."""
    learners, models, _ = compared(cfg)
    return [(b, lr, m) for b in reversed(LEARN_BACKENDS) for lr in learners for m in models]


def oracle_of(v: Variant, names: Iterable[str]) -> str | None:
    """The oracle a learner variant is measured against: ``known_state`` of its model's
    family when evaluated, else ``known_state``; None when neither is."""
    have = set(names)
    family = Variant("known_state", v.model, short=v.short).name
    return family if family in have else ("known_state" if "known_state" in have else None)


# -- per physical cause: does a scalar predict the legs as well as the phase model? -----

def leg_errors(res: EpisodeResult, team: Team) -> dict[str, list[float] | list[int]]:
    """Per robot, over the completed legs whose (drive, turn, dwell) components are known:
    count and sums of squared leg-time errors (s^2) of three predictions — the nominal
    estimate (naive), the calibrated scalar x nominal, the calibrated phase model .
    components (``leg_err_*`` keys; none when the episode kept no components)."""
    n = team.n_robots
    scalar = team.oracle("scalar")
    phases = team.oracle("phases")
    count, naive, sc, ph = [0] * n, [0.0] * n, [0.0] * n, [0.0] * n
    seen = False
    for rec in res.completions:
        c = rec.leg_components
        if c is None or not math.isfinite(rec.leg_actual):
            continue
        seen = True
        i, a = rec.robot, rec.leg_actual
        count[i] += 1
        naive[i] += (a - rec.leg_nominal) ** 2
        sc[i] += (a - float(scalar[i]) * rec.leg_nominal) ** 2
        ph[i] += (a - float(np.dot(phases[i], c))) ** 2
    if not seen:
        return {}
    return {"leg_err_n": count, "leg_err_naive": naive, "leg_err_scalar": sc, "leg_err_phases": ph}


def _scalar_share(naive: np.ndarray, scalar: np.ndarray, phases: np.ndarray, axis: int = -1) -> np.ndarray:
    """(sum naive - sum scalar) / (sum naive - sum phases) along ``axis``."""
    gain_p = naive.sum(axis=axis) - phases.sum(axis=axis)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(np.where(gain_p != 0.0, (naive.sum(axis=axis) - scalar.sum(axis=axis)) / gain_p,
                                   np.nan))


def cause_table(rows: list[dict[str, Any]], team: Team, seed: int = 0,
                resamples: int = 2000) -> list[dict[str, Any]]:
    """Per physical cause (profile; ``nominal`` for the others) of ``team``: over the
    evaluation runs' legs with known components, the share of the phase model's reduction
    of the squared leg-time error (against the nominal estimate) that the calibrated
    scalar achieves, with a BCa bootstrap 95 % CI over runs (the unit: a run's legs of
    that cause's robots), the rms errors (s) and the verdict ``scalar suffices`` (share
    >= 0.9: ``yes``, qualified when the CI reaches below 0.9; below: ``no``, qualified when
    the CI reaches 0.9; ``n/a`` without legs or when the phase model gains nothing)."""
    from scipy.stats import bootstrap  # lazy: scipy.stats costs ~0.3 s at import

    causes: dict[str, list[int]] = {}
    for i in range(team.n_robots):
        prof = team.profiles[i] if team.profiles else None
        causes.setdefault("nominal" if prof is None else prof.profile, []).append(i)
    out = []
    for cause, robots in sorted(causes.items()):
        per_run: dict[tuple[str, int], list[float]] = {}
        for r in rows:
            if not r.get("leg_err_n"):
                continue
            acc = per_run.setdefault((r["strategy"], int(r["run"])), [0.0, 0.0, 0.0, 0.0])
            for i in robots:
                acc[0] += r["leg_err_n"][i]
                acc[1] += r["leg_err_naive"][i]
                acc[2] += r["leg_err_scalar"][i]
                acc[3] += r["leg_err_phases"][i]
        # one bootstrap unit per run number: the legs of every phase-pricing variant in it
        units: dict[int, list[float]] = {}
        for (_, k), acc in per_run.items():
            u = units.setdefault(k, [0.0, 0.0, 0.0, 0.0])
            for j in range(4):
                u[j] += acc[j]
        arr = np.array([units[k] for k in sorted(units)], dtype=float).reshape(-1, 4)
        legs = int(arr[:, 0].sum())
        entry: dict[str, Any] = {"cause": cause, "robots": robots, "runs": len(arr), "legs": legs,
                                 "share": math.nan, "share_ci95": [math.nan, math.nan]}
        if legs:
            entry["rms_naive_s"], entry["rms_scalar_s"], entry["rms_phases_s"] = (
                math.sqrt(arr[:, j].sum() / legs) for j in (1, 2, 3))
            entry["share"] = float(_scalar_share(arr[:, 1], arr[:, 2], arr[:, 3]))
        if len(arr) >= 3 and math.isfinite(entry["share"]):
            try:
                with np.errstate(divide="ignore", invalid="ignore"), warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # degenerate-data warnings: answered by NaN
                    res = bootstrap((arr[:, 1], arr[:, 2], arr[:, 3]), _scalar_share, paired=True,
                                    vectorized=True, n_resamples=resamples, method="BCa",
                                    rng=np.random.default_rng(seed))
                ci = [float(res.confidence_interval.low), float(res.confidence_interval.high)]
                entry["share_ci95"] = ci if all(math.isfinite(x) for x in ci) else [math.nan, math.nan]
            except ValueError:  # degenerate sample
                pass
        if not legs:
            entry["scalar_suffices"] = "n/a (no legs with phase components)"
        elif float(arr[:, 1].sum() - arr[:, 3].sum()) <= 0:
            entry["scalar_suffices"] = "n/a (the phase model is no better than the nominal estimate)"
        else:
            entry["scalar_suffices"] = _verdict(entry["share"], entry["share_ci95"])
        out.append(entry)
    return out


def _verdict(share: float, ci: list[float]) -> str:
    if not math.isfinite(share):
        return "n/a"
    if share >= SUFFICES:
        return "yes (CI reaches below 0.9)" if math.isfinite(ci[0]) and ci[0] < SUFFICES else "yes"
    return "no (CI reaches 0.9)" if math.isfinite(ci[1]) and ci[1] >= SUFFICES else "no"
