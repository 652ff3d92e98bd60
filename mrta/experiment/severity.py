"""Severity of a physical profile: its calibrated ratio against its physical parameter.

:func:`profile_ratios` drives one robot per parameter value over the SAME calibration
legs (robot 0's legs of ``profiles.calibration``) in one physics world: an empty arena
(no obstacles, no surface zones, no collisions) on ``arena.floor``. A robot's ratio is
the mean actual / nominal of its legs (:mod:`mrta.experiment.calibration`); a robot that
fails before it has completed every leg counts as +inf ("cannot move": it would not
finish its tasks), its completed legs' mean is kept for the table.

:func:`severity_for_ratio` finds, for one profile kind, the parameter value whose ratio
equals a target by :func:`scipy.optimize.brentq` on ``ratio(value) - target`` over a
bracket (+inf is handed to brentq as :data:`CANNOT_MOVE`); None when the bracket does not
straddle the target. :data:`SWEEP_GRID` holds the value grids of ``mrta calibrate --sweep``
(chosen before any sweep was run: from the nominal value to where the robot cannot move
or reaches about 4x).

:class:`TargetSolver` chooses severity by calibration (``profiles.target_ratio``): for a
robot's drawn target it solves a profile's value on the solve legs (the first
``profiles.calibration.solve_legs`` of robot 0's calibration legs, the same for every
robot and profile, one robot alone in the world) over the profile's physical bracket
[nominal value, :func:`solve_limit`]. "Cannot move" (any leg failed) is not a ratio: the
solver first finds the movable part of the bracket on the solve legs
(:meth:`TargetSolver.reach`: the limit itself when the robot still finishes there, else
bisection between the nominal value, which moves, and the limit, which does not, keeping
the last value that moves; it stops once a value that moves reaches the largest possible
target). A profile whose movable part stays below the target cannot reach it. Otherwise
brentq runs over [nominal, that value] on the robot's OWN full calibration legs, the
robot alone in the world, where ratio - target changes sign (a value whose robot fails a
leg counts as :data:`CANNOT_MOVE`, above any target), and stops at the first evaluated
value that finishes every leg within :data:`TARGET_TOL` of the target; that evaluation
is the robot's calibration (so the value the robot runs with is one that finished, and
its recorded ratio is measured, not imposed). Near a stall the outcome of a leg is
chaotic (the same value can finish alone and stall beside other bodies), which is why a
solved robot is calibrated alone and not in the team's world.
"""

from __future__ import annotations

import json
import logging
import math
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from scipy.optimize import brentq

from mrta.config import Config, RobotProfile, profile_value_max, replace
from mrta.experiment.calibration import Leg, drive_legs
from mrta.experiment.store import atomic_write
from mrta.robots import wheel_radius_min

log = logging.getLogger(__name__)

CANNOT_MOVE = 1.0e3  # the ratio brentq sees for +inf
#: value grids per profile kind, nominal first (units as RobotProfile.value)
SWEEP_GRID: dict[str, tuple[float, ...]] = {
    "payload": (0.0, 5.0, 10.0, 15.0, 20.0, 25.0),
    "weak_motor": (0.25, 0.1, 0.05, 0.035, 0.025, 0.018),
    "wheel_radius": (0.05, 0.045, 0.04, 0.035, 0.03, 0.02, 0.0125),
    "low_traction": (0.75, 0.3, 0.15, 0.1, 0.07, 0.05, 0.03),
    "battery": (1.0e5, 800.0, 400.0, 200.0, 100.0, 50.0),
    "tyre": (0.015, 0.03, 0.06, 0.1, 0.15, 0.2, 0.3),
    "aged_battery": (1.0, 0.8, 0.6, 0.4, 0.3, 0.2),
    "hot_motor": (0.012, 0.05, 0.1, 0.15, 0.18, 0.2, 0.22, 0.24),
}
#: the nominal body's value of each kind (its ratio is the nominal robot's)
NOMINAL_VALUE = {kind: grid[0] for kind, grid in SWEEP_GRID.items()}
#: the physical limit of the kinds that degrade as their value falls (the others' limit is
#: the plausibility bound :func:`mrta.config.profile_value_max`; wheel_radius's is
#: :func:`mrta.robots.wheel_radius_min`): torque limit N m (below the gearbox's Coulomb
#: friction), tyre friction, battery capacity A s, state of health
FALLING_LIMIT = {"weak_motor": 0.01, "low_traction": 0.02, "battery": 20.0, "aged_battery": 0.1}
TARGET_TOL = 0.02  # the solver stops when |ratio - target| <= this share of the target
EDGE_TOL = 0.01  # the movable edge is found to this share of the bracket
EDGE_STEPS = 12  # bisection steps at most for the movable edge


def severity_config(cfg: Config, floor: str | None = None) -> Config:
    """``cfg`` as the severity sweep runs it: empty arena, no zones, ``floor`` (default
    the configured floor), physical profiles."""
    changes: dict[str, Any] = {"arena.obstacles.shapes": [], "arena.obstacles.density": 0.0,
                               "arena.surfaces.zones": [], "arena.surfaces.density": 0.0,
                               "profiles.mode": "physical"}
    if floor is not None:
        changes["arena.floor"] = floor
    return replace(cfg, **changes)


def _profile(kind: str, value: float) -> RobotProfile | None:
    if kind == "payload" and value == 0.0:
        return None  # no payload: the nominal body (a profile value must be > 0)
    return RobotProfile(0, kind, value)


def profile_ratios(cfg: Config, kind: str, values: Sequence[float]) -> list[dict[str, Any]]:
    """One entry per value: ``value``, ``ratio`` (+inf when it fails a leg), the completed
    legs' mean ``ratio_completed`` (None for none), ``legs`` completed and the failure
    ``reason`` (None)."""
    failures: dict[int, tuple[int, str]] = {}
    profiles = [_profile(kind, v) for v in values]
    legs = drive_legs(cfg, profiles, failures, leg_sets=[0] * len(profiles))
    out = []
    for i, v in enumerate(values):
        done = [leg.ratio for leg in legs[i]]
        mean = statistics.fmean(done) if done else None
        failed = failures.get(i)
        out.append({"value": float(v), "ratio": math.inf if failed or mean is None else mean,
                    "ratio_completed": mean, "legs": len(done),
                    "reason": failed[1] if failed else None})
    return out


def severity_for_ratio(cfg: Config, kind: str, target: float, lo: float, hi: float,
                       rel_tol: float = 0.01) -> dict[str, Any]:
    """The value of ``kind`` in [lo, hi] whose calibrated ratio is ``target``: brentq to
    ``rel_tol`` x |hi - lo|. Returns ``value`` (None when ratio - target has the same sign
    at both ends), the ratios at the ends and the evaluations made."""
    seen: dict[float, float] = {}

    def gap(v: float) -> float:
        if v not in seen:
            seen[v] = profile_ratios(cfg, kind, [v])[0]["ratio"]
            log.info("severity %s %.5g: ratio %.4g", kind, v, seen[v])
        r = seen[v]
        return (CANNOT_MOVE if math.isinf(r) else r) - target

    g_lo, g_hi = gap(lo), gap(hi)
    doc: dict[str, Any] = {"kind": kind, "target": target, "lo": lo, "hi": hi,
                           "ratio_lo": seen[lo], "ratio_hi": seen[hi], "value": None}
    if g_lo * g_hi < 0.0:
        doc["value"] = float(brentq(gap, lo, hi, xtol=rel_tol * abs(hi - lo), maxiter=40))
    doc["evaluations"] = [{"value": v, "ratio": r} for v, r in sorted(seen.items())]
    return doc


def run_sweep(cfg: Config, rough: str = "gravel", target: float = 2.0,
              kinds: Sequence[str] | None = None) -> dict[str, Any]:
    """The sweep of ``mrta calibrate --sweep``: every kind's grid on the configured floor
    and on ``rough``, and each kind's value for ``target`` on the configured floor
    (bracketed by the grid's nominal value and the first value at or beyond the target)."""
    chosen = list(kinds or SWEEP_GRID)
    cal = cfg.profiles.calibration
    doc: dict[str, Any] = {"target": target, "floors": [cfg.arena.floor, rough],
                           "legs": {"count": cal.legs, "leg_min_m": cal.leg_min,
                                    "leg_max_m": cal.leg_max, "turn_max_rad": cal.turn_max,
                                    "dwell_s": cfg.tasks.dwell, "same_for_every_value": True},
                           "grid": {k: list(SWEEP_GRID[k]) for k in chosen},
                           "limits": {k: solve_limit(k, cfg) for k in chosen},
                           "ratios": {}, "severity": {}}
    for floor in (cfg.arena.floor, rough):
        fcfg = severity_config(cfg, floor)
        doc["ratios"][floor] = {k: profile_ratios(fcfg, k, SWEEP_GRID[k]) for k in chosen}
    doc["beyond"] = {k: [v for v in SWEEP_GRID[k] if beyond_limit(k, v, doc["limits"][k])]
                     for k in chosen}
    base = severity_config(cfg)
    for k in chosen:
        rows = doc["ratios"][cfg.arena.floor][k]
        beyond = next((r for r in rows if r["ratio"] >= target), None)
        if beyond is None:
            doc["severity"][k] = {"kind": k, "target": target, "value": None,
                                  "why": f"the grid's worst value {rows[-1]['value']:g} gives "
                                         f"{rows[-1]['ratio']:.3f} < {target:g}"}
            continue
        doc["severity"][k] = severity_for_ratio(base, k, target, rows[0]["value"], beyond["value"])
    return doc


def beyond_limit(kind: str, value: float, limit: float) -> bool:
    """Whether ``value`` of ``kind`` lies beyond its :func:`solve_limit` ``limit`` (below it
    for the kinds that degrade as their value falls, above it for the others)."""
    falling = kind in FALLING_LIMIT or kind == "wheel_radius"
    return value < limit if falling else value > limit


def _beyond(doc: dict[str, Any], kind: str, value: float) -> bool:
    """``value`` of ``kind`` is beyond the limit the sweep ``doc`` records (no limit: no)."""
    limit = doc.get("limits", {}).get(kind)
    return limit is not None and beyond_limit(kind, value, limit)


def sweep_table(doc: dict[str, Any]) -> str:
    """Markdown: one row per (kind, value), the ratio on each floor; a value beyond the
    kind's plausible limit (:func:`solve_limit`, which the target solver keeps to) is
    marked."""
    floors = doc["floors"]
    lines = [f"| profile | value | {' | '.join(f'ratio on {f}' for f in floors)} |",
             "|---|---|" + "---|" * len(floors)]

    def cell(r: dict[str, Any]) -> str:
        if math.isinf(r["ratio"]):
            done = r["ratio_completed"]
            tail = f", {done:.3f} over {r['legs']}" if done is not None else ""
            return f"cannot move ({r['reason']} after {r['legs']} legs{tail})"
        return f"{r['ratio']:.3f}"

    for kind in doc["grid"]:
        for i, v in enumerate(doc["grid"][kind]):
            cells = [cell(doc["ratios"][f][kind][i]) for f in floors]
            mark = " (beyond the plausible limit)" if _beyond(doc, kind, v) else ""
            lines.append(f"| {kind} | {v:g}{mark} | {' | '.join(cells)} |")
    return "\n".join(lines)


def severity_table(doc: dict[str, Any]) -> str:
    """Markdown: each kind's value for the target ratio on the default floor."""
    lines = [f"| profile | value for ratio {doc['target']:g} | how |", "|---|---|---|"]
    for kind, s in doc["severity"].items():
        if s["value"] is None:
            why = s.get("why") or (f"ratio {s['ratio_lo']:.3f} at {s['lo']:g}, "
                                   f"{s['ratio_hi']:.3f} at {s['hi']:g}")
            lines.append(f"| {kind} | none | {why} |")
        else:
            tail = (f"; beyond the plausible limit {doc['limits'][kind]:.4g}: the target solver "
                    f"does not use it" if _beyond(doc, kind, s["value"]) else "")
            lines.append(f"| {kind} | {s['value']:.4g} | brentq in [{s['lo']:g}, {s['hi']:g}], "
                         f"{len(s['evaluations'])} evaluations{tail} |")
    return "\n".join(lines)


def _jsonable(x: Any) -> Any:
    """``x`` with +inf ratios as null (JSON has no infinity)."""
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_jsonable(v) for v in x]
    if isinstance(x, float) and math.isinf(x):
        return None
    return x


def write_sweep(doc: dict[str, Any], out: Path) -> list[Path]:
    """sweep.json, sweep.md and sweep.png into ``out``."""

    from mrta.plots import plot_sweep  # matplotlib: only when drawing

    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "sweep.json", out / "sweep.md"]
    atomic_write(paths[0], json.dumps(_jsonable(doc), indent=1) + "\n")
    atomic_write(paths[1], sweep_table(doc) + "\n\n" + severity_table(doc) + "\n")
    paths.append(plot_sweep(doc, out / "sweep.png"))
    return paths


def solve_limit(kind: str, cfg: Config) -> float:
    """The worst physically meaningful value of ``kind`` on the robot of ``cfg`` (the
    solver's bracket end): the plausible true wheel radius for ``wheel_radius``."""
    if kind == "wheel_radius":
        return wheel_radius_min(cfg)
    return FALLING_LIMIT[kind] if kind in FALLING_LIMIT else profile_value_max(kind)


def solve_config(cfg: Config) -> Config:
    """The world of the target solver: :func:`severity_config` on the configured floor with
    ``profiles.calibration.solve_legs`` legs."""
    return replace(severity_config(cfg), **{"profiles.calibration.legs": cfg.profiles.calibration.solve_legs})


class _Close(Exception):
    """brentq's early exit: a value within :data:`TARGET_TOL` of the target."""

    def __init__(self, value: float) -> None:
        super().__init__(value)
        self.value = value


class TargetSolver:
    """Solves profile values for target ratios (see the module doc). ``ratio`` evaluates
    on the shared solve legs (cached per (kind, value)) and serves :meth:`reach`;
    :meth:`solve` runs brentq on the robot's own full calibration legs, the robot alone in
    the world (cached per (robot, kind, value)), so the solved value's evaluation is the
    robot's calibration. ``top``: the largest target asked for (the edge search stops
    once a value that moves reaches it)."""

    def __init__(self, cfg: Config, top: float) -> None:
        self.cfg, self.top = solve_config(cfg), top
        self.full = severity_config(cfg)
        self.legs = self.cfg.profiles.calibration.legs
        self.seen: dict[tuple[str, float], float] = {}
        self.reaches: dict[str, tuple[float, float]] = {}
        self.own: dict[tuple[int, str, float], tuple[float, list[Leg]]] = {}

    def ratio(self, kind: str, value: float) -> float:
        """The calibrated ratio of ``kind`` at ``value`` on the solve legs (+inf: failed a leg)."""
        key = (kind, float(value))
        if key not in self.seen:
            self.seen[key] = profile_ratios(self.cfg, kind, [value])[0]["ratio"]
            log.debug("target solver %s %.5g: ratio %.4g", kind, value, self.seen[key])
        return self.seen[key]

    def own_ratio(self, robot: int, kind: str, value: float) -> tuple[float, list[Leg]]:
        """``kind`` at ``value`` alone on robot ``robot``'s full calibration legs: the mean
        ratio (+inf when it failed a leg) and the legs."""
        key = (robot, kind, float(value))
        if key not in self.own:
            failures: dict[int, tuple[int, str]] = {}
            (legs,) = drive_legs(self.full, [_profile(kind, value)], failures, leg_sets=[robot])
            mean = statistics.fmean(leg.ratio for leg in legs) if legs and not failures else math.inf
            self.own[key] = (mean, legs)
            log.debug("target solver robot %d %s %.5g: ratio %.4g", robot, kind, value, mean)
        return self.own[key]

    def reach(self, kind: str) -> tuple[float, float]:
        """(value, ratio): the worst value of ``kind``'s bracket found to move on the solve
        legs, and its ratio (the largest ratio ``kind`` reaches, or at least :attr:`top`)."""
        if kind in self.reaches:
            return self.reaches[kind]
        lo, limit = NOMINAL_VALUE[kind], solve_limit(kind, self.cfg)
        best = (limit, self.ratio(kind, limit))
        if math.isinf(best[1]):
            best, hi = (lo, self.ratio(kind, lo)), limit
            for _ in range(EDGE_STEPS):
                if best[1] >= self.top or abs(hi - best[0]) <= EDGE_TOL * abs(limit - lo):
                    break
                mid = 0.5 * (best[0] + hi)
                r = self.ratio(kind, mid)
                if math.isinf(r):
                    hi = mid
                else:
                    best = (mid, r)
        self.reaches[kind] = best
        return best

    def solve(self, kind: str, target: float, robot: int = 0) -> dict[str, Any] | None:
        """``kind``'s value whose ratio on robot ``robot``'s own calibration legs is
        ``target`` (within :data:`TARGET_TOL`): ``value``, ``solve_ratio``, ``bracket``,
        ``evaluations`` and the evaluation's ``legs`` (:class:`Leg`); None when the
        movable part of its bracket on the solve legs does not reach ``target``, when on
        the robot's own legs no value that finishes every leg comes within the tolerance
        (brentq treats a failed leg as :data:`CANNOT_MOVE`), or for a kind without a
        solver bracket (a plugin's)."""
        if kind not in NOMINAL_VALUE:
            return None
        lo = NOMINAL_VALUE[kind]
        edge, top = self.reach(kind)
        nominal = self.ratio(kind, lo)
        if top < target or nominal >= target:
            return None
        before = len(self.own)

        def gap(v: float) -> float:
            if v == lo:  # the nominal body: its ratio on the solve legs (about 1.02 anywhere)
                return nominal - target
            r = self.own_ratio(robot, kind, v)[0]
            if math.isfinite(r) and abs(r - target) <= TARGET_TOL * target:
                raise _Close(v)
            return (CANNOT_MOVE if math.isinf(r) else r) - target

        try:
            if gap(edge) < 0.0:
                return None
            brentq(gap, lo, edge, xtol=1e-6 * abs(edge - lo), maxiter=40)
            return None  # converged on a stall edge: no value that finishes comes close
        except RuntimeError:  # brentq did not converge in maxiter
            return None
        except _Close as close:
            value = close.value
        ratio, legs = self.own_ratio(robot, kind, value)
        return {"kind": kind, "value": value, "solve_ratio": ratio, "bracket": [lo, edge],
                "evaluations": len(self.own) - before, "legs": legs}

    def maxima(self, kinds: Sequence[str]) -> str:
        """'payload 1.55, weak_motor >= 3.5, ...': the largest ratio each kind reaches."""
        parts = []
        for k in kinds:
            if k not in NOMINAL_VALUE:
                parts.append(f"{k} (no solver bracket)")
                continue
            r = self.reach(k)[1]
            parts.append(f"{k} >= {r:.3f}" if r >= self.top else f"{k} {r:.3f}")
        return ", ".join(parts)
