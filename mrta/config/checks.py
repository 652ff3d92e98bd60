"""Config validation: type coercion with range and choice checks, and the cross-section
checks (groups, profiles, surfaces, obstacles)."""

from __future__ import annotations

import dataclasses
import difflib
import math
import reprlib
import types
import typing
from typing import Any

from mrta.config.fields import (
    LEG_MAX_ARENA_LIMIT,
    LEG_MAX_ARENA_SHARE,
    OBSTACLE_EDGE_CLEARANCE,
    PROFILE_VALUE_MAX,
    ConfigError,
)
from mrta.config.run import (
    Config,
    ProfilesConfig,
)
from mrta.names import (
    PROFILE_KINDS,
)
from mrta.registry import plugin

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxdict, _REPR.maxstring, _REPR.maxother = 2, 4, 4, 60, 60


def _show(value: Any) -> str:
    """A bounded repr for messages (a value may be a huge or deeply aliased YAML node)."""
    text = _REPR.repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        parts = [a for a in typing.get_args(tp) if a is not type(None)]
        return " or ".join(_type_name(a) for a in parts) + " or null"
    if origin is list:
        (inner,) = typing.get_args(tp)
        return f"a list of {_type_name(inner)}"
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    return {int: "an integer", float: "a number", bool: "true/false", str: "a string"}.get(
        tp, str(tp))


def _coerce(value: Any, tp: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        return _coerce(value, inner[0], where)
    if origin is list:
        (inner,) = typing.get_args(tp)
        if not isinstance(value, list):
            raise ConfigError(f"{where}: expected {_type_name(tp)}, got {_show(value)}")
        if dataclasses.is_dataclass(inner):
            return [_build(inner, v, f"{where}[{i}]") for i, v in enumerate(value)]  # type: ignore[arg-type]
        return [_coerce(v, inner, f"{where}[{i}]") for i, v in enumerate(value)]
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true/false, got {_show(value)}")
        return value
    if tp is int:
        if isinstance(value, float) and value.is_integer():  # 1e3, 2.5E+4: a whole number
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {_show(value)}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {_show(value)}")
        try:
            number = float(value)
        except OverflowError:
            raise ConfigError(f"{where}: expected a finite number, got an integer of "
                              f"{len(str(value))} digits") from None
        if not math.isfinite(number):
            raise ConfigError(f"{where}: expected a finite number, got {value!r}")
        return number
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {_show(value)}")
        return value
    raise ConfigError(f"{where}: unsupported type {tp}")  # pragma: no cover


def _check_range(value: Any, meta: dict[str, Any], where: str) -> None:
    if value is None:
        return
    items = value if isinstance(value, list) else [value]
    for v in items:
        choices = meta.get("choices")
        if choices and v not in choices:
            near = difflib.get_close_matches(str(v), choices, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise ConfigError(f"{where}: {_show(v)} is not one of {', '.join(choices)}{hint}")
        lo, hi = meta.get("lo"), meta.get("hi")
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            if lo is not None and (v <= lo if meta.get("lo_open") else v < lo):
                op = ">" if meta.get("lo_open") else ">="
                raise ConfigError(f"{where}: expected a value {op} {lo:g}, got {v!r}")
            if hi is not None and v > hi:
                raise ConfigError(f"{where}: expected a value <= {hi:g}, got {v!r}")


def _build(cls: type, data: Any, where: str) -> Any:
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{where or 'top level'}: expected a mapping, got {_show(data)}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        key_text = key if isinstance(key, str) and key.isprintable() else _show(key)  # one line
        path = f"{where}.{key_text}" if where else key_text
        if not isinstance(key, str) or key not in fields:
            near = difflib.get_close_matches(str(key), list(fields), n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise ConfigError(f"{path}: unknown key{hint} (valid: {', '.join(fields)})")
        tp = hints[key]
        if dataclasses.is_dataclass(tp):
            kwargs[key] = _build(tp, value, path)  # type: ignore[arg-type]
        else:
            v = _coerce(value, tp, path)
            _check_range(v, dict(fields[key].metadata), path)
            kwargs[key] = v
    return cls(**kwargs)


def _cross_checks(cfg: Config) -> None:
    """Constraints between keys."""
    if not cfg.name.strip() or cfg.name in (".", "..") or any(c in cfg.name for c in "/\\"):
        raise ConfigError(f"name: expected a folder name without '/' or '\\', got {cfg.name!r}")
    lr = cfg.learning
    if lr.evaluations_per_iteration % 3:
        raise ConfigError("learning.evaluations_per_iteration: expected a multiple of 3 "
                          f"(balanced +eps/0/-eps), got {lr.evaluations_per_iteration}")
    if lr.theta_min >= lr.theta_max:
        raise ConfigError(f"learning.theta_min: expected a value below learning.theta_max "
                          f"({lr.theta_max:g}), got {lr.theta_min:g}")
    if not lr.theta_min <= lr.initial_theta <= lr.theta_max:
        raise ConfigError(f"learning.initial_theta: expected a value in [learning.theta_min, "
                          f"learning.theta_max] = [{lr.theta_min:g}, {lr.theta_max:g}], "
                          f"got {lr.initial_theta:g}")
    _check_obstacles(cfg)
    _check_surfaces(cfg)
    _check_groups(cfg)
    for i, d in enumerate(cfg.team.degradation):
        where = f"team.degradation[{i}]"
        if d.robot >= cfg.team.n_robots:
            raise ConfigError(f"{where}.robot: expected a robot id < team.n_robots "
                              f"({cfg.team.n_robots}), got {d.robot}")
        if d.kind == "ramp" and d.end <= d.start:
            raise ConfigError(f"{where}.end: expected a time after start ({d.start:g} s) for a "
                              f"ramp, got {d.end:g}")
    if cfg.team.degradation and cfg.backend != "kinematic":
        raise ConfigError(f"team.degradation: supported on the kinematic backend only, got "
                          f"backend {cfg.backend!r}")
    for i, pm in enumerate(cfg.team.phase_models):
        if pm.robot >= cfg.team.n_robots:
            raise ConfigError(f"team.phase_models[{i}].robot: expected a robot id < "
                              f"team.n_robots ({cfg.team.n_robots}), got {pm.robot}")
    if cfg.team.phase_models and (cfg.backend != "kinematic" or cfg.profiles.mode != "factor"):
        raise ConfigError("team.phase_models: supported on the kinematic backend with factor "
                          f"robots only, got backend {cfg.backend!r}, profiles.mode "
                          f"{cfg.profiles.mode!r}")
    if lr.sharing != "none" and lr.scope != "per_auctioneer":
        raise ConfigError(f"learning.sharing: {lr.sharing!r} needs learning.scope "
                          f"'per_auctioneer' (a centralized learner shares everything), got "
                          f"{lr.scope!r}")
    ex = cfg.experiment
    for key in ("mus", "n_poor", "strategies"):
        items = getattr(ex, key)
        if key == "mus" and cfg.profiles.mode == "physical":
            continue  # unused: the true factors are the calibrated ratios
        if not items:
            raise ConfigError(f"experiment.{key}: expected a non-empty list")
        if len(set(items)) != len(items):
            raise ConfigError(f"experiment.{key}: expected distinct values, got {_show(items)}")
    negative = [k for k in ex.n_poor if k < 0]
    if negative:
        raise ConfigError(f"experiment.n_poor: expected counts >= 0, got {negative[0]}")
    too_many = [k for k in ex.n_poor if k > cfg.team.n_robots]
    if too_many:
        raise ConfigError(f"experiment.n_poor: expected counts <= team.n_robots "
                          f"({cfg.team.n_robots}), got {too_many[0]} poor performers")
    bad_mu = [m for m in ex.mus if m <= 0]
    if bad_mu:
        raise ConfigError(f"experiment.mus: expected factors > 0, got {bad_mu[0]:g}")
    if cfg.env.n_poor is not None and cfg.env.n_poor > cfg.team.n_robots:
        raise ConfigError(f"env.n_poor: expected a count <= team.n_robots ({cfg.team.n_robots}), "
                          f"got {cfg.env.n_poor}")
    if cfg.env.mu is not None and cfg.profiles.mode == "physical":
        raise ConfigError(f"env.mu: not used with profiles.mode physical (the true factors are "
                          f"the calibrated ratios), got {cfg.env.mu:g}; leave it null")
    _check_profiles(cfg)


def _check_groups(cfg: Config) -> None:
    groups = cfg.team.robots
    if not groups:
        return
    total = sum(g.count for g in groups)
    if total != cfg.team.n_robots:
        raise ConfigError(f"team.robots: expected counts summing to team.n_robots "
                          f"({cfg.team.n_robots}), got {total}")
    if cfg.profiles.mode == "physical":
        raise ConfigError("team.robots: mixed teams with profiles.mode physical are not "
                          "supported yet; expected profiles.mode factor")
    if cfg.physics.avoidance != "none":
        raise ConfigError(f"team.robots: mixed teams with physics.avoidance "
                          f"{cfg.physics.avoidance!r} are not supported yet; expected none")
    if cfg.robot.localization != "ground_truth":
        raise ConfigError(f"team.robots: mixed teams with robot.localization "
                          f"{cfg.robot.localization!r} are not supported yet; expected ground_truth")


def _check_profiles(cfg: Config) -> None:
    pr = cfg.profiles
    for kind in PROFILE_KINDS:
        lohi = getattr(pr.ranges, kind)
        if len(lohi) != 2 or lohi[0] > lohi[1]:
            raise ConfigError(f"profiles.ranges.{kind}: expected [lo, hi] with lo <= hi, "
                              f"got {_show(lohi)}")
        if lohi[1] > PROFILE_VALUE_MAX[kind]:
            raise ConfigError(f"profiles.ranges.{kind}: expected values <= "
                              f"{PROFILE_VALUE_MAX[kind]:g} (physical range), got {_show(lohi)}")
    if not pr.draw:
        raise ConfigError("profiles.draw: expected a non-empty list")
    tr = pr.target_ratio
    if tr is not None and (len(tr) != 2 or tr[0] > tr[1]):
        raise ConfigError(f"profiles.target_ratio: expected [lo, hi] with lo <= hi, got {_show(tr)}")
    if tr is not None and pr.mode != "physical":
        raise ConfigError("profiles.target_ratio: target ratios need profiles.mode: physical")
    soc = pr.initial_soc
    if len(soc) != 2 or soc[0] > soc[1]:
        raise ConfigError(f"profiles.initial_soc: expected [lo, hi] with lo <= hi, got {_show(soc)}")
    for i, r in enumerate(pr.robots):
        if r.value is not None and r.value > profile_value_max(r.profile):
            raise ConfigError(f"profiles.robots[{i}].value: expected a value <= "
                              f"{profile_value_max(r.profile):g} for {r.profile} (physical "
                              f"range), got {r.value:g}")
    ids = [r.robot for r in pr.robots]
    if len(set(ids)) != len(ids):
        raise ConfigError(f"profiles.robots: expected each robot at most once, got {_show(ids)}")
    if any(i >= cfg.team.n_robots for i in ids):
        raise ConfigError(f"profiles.robots: expected robot indices < team.n_robots "
                          f"({cfg.team.n_robots}), got {max(ids)}")
    if pr.robots and pr.mode != "physical":
        raise ConfigError("profiles.robots: fixed profiles need profiles.mode: physical")
    if pr.mode == "physical":
        low = [k for k in cfg.experiment.n_poor if k < len(ids)]
        if low:
            raise ConfigError(f"experiment.n_poor: expected counts >= len(profiles.robots) "
                              f"({len(ids)}), got {low[0]}")
    leg_min, leg_max = pr.calibration.leg_min, calibration_leg_max(cfg)
    rule = "" if pr.calibration.leg_max is not None else f" = {LEG_MAX_ARENA_SHARE:g} x arena.size"
    if leg_min > leg_max:
        raise ConfigError(f"profiles.calibration.leg_min: expected a value <= leg_max "
                          f"({leg_max:g}{rule}), got {leg_min:g}")
    if pr.mode == "physical" and leg_max > LEG_MAX_ARENA_LIMIT * cfg.arena.size:
        raise ConfigError(f"profiles.calibration.leg_max: expected a value <= "
                          f"{LEG_MAX_ARENA_LIMIT:g} x arena.size "
                          f"({LEG_MAX_ARENA_LIMIT * cfg.arena.size:g}), got {leg_max:g}")
    if pr.mode == "physical" and leg_min > cfg.arena.size / 2.0 - 1.0:
        raise ConfigError(f"profiles.calibration.leg_min: expected a value <= arena.size / 2 - 1 m "
                          f"({cfg.arena.size / 2.0 - 1.0:g}: the first leg starts at the centre and "
                          f"ends 1 m inside the arena), got {leg_min:g}")


def profile_value_max(kind: str) -> float:
    """The physical plausibility bound of profile ``kind``'s value (a plugin's
    ``value_max``)."""
    return PROFILE_VALUE_MAX[kind] if kind in PROFILE_VALUE_MAX else float(plugin("profile", kind).value_max)


def profile_range(profiles: ProfilesConfig, kind: str) -> tuple[float, float]:
    """[lo, hi] a drawn profile's value comes from: ``profiles.ranges.<kind>``, or a plugin
    profile's ``value_range``."""
    if kind in PROFILE_VALUE_MAX:
        lo, hi = getattr(profiles.ranges, kind)
    else:
        lo, hi = plugin("profile", kind).value_range
    return float(lo), float(hi)


def calibration_leg_max(cfg: Config) -> float:
    """``profiles.calibration.leg_max`` (m); null follows the arena:
    :data:`LEG_MAX_ARENA_SHARE` x ``arena.size``."""
    given = cfg.profiles.calibration.leg_max
    return LEG_MAX_ARENA_SHARE * cfg.arena.size if given is None else given


def _check_surfaces(cfg: Config) -> None:
    sc, size = cfg.arena.surfaces, cfg.arena.size
    if sc.size_min > sc.size_max:
        raise ConfigError(f"arena.surfaces.size_min: expected a value <= arena.surfaces.size_max "
                          f"({sc.size_max:g}), got {sc.size_min:g}")
    if sc.density > 0.0 and not sc.kinds:
        raise ConfigError("arena.surfaces.kinds: expected a non-empty list for generated zones")
    for i, z in enumerate(sc.zones):
        if not (0.0 <= z.x <= size and 0.0 <= z.y <= size):
            raise ConfigError(f"arena.surfaces.zones[{i}]: expected a centre inside the arena "
                              f"[0, {size:g}] m, got ({z.x:g}, {z.y:g})")


def _check_obstacles(cfg: Config) -> None:
    ob, size = cfg.arena.obstacles, cfg.arena.size
    if ob.size_min > ob.size_max:
        raise ConfigError(f"arena.obstacles.size_min: expected a value <= "
                          f"arena.obstacles.size_max ({ob.size_max:g}), got {ob.size_min:g}")
    inflate = cfg.robot.radius + ob.margin
    if ob.clearance <= inflate:
        raise ConfigError(f"arena.obstacles.clearance: expected a value > robot.radius + "
                          f"arena.obstacles.margin ({inflate:g} m), got {ob.clearance:g}")
    room = size - 2.0 * OBSTACLE_EDGE_CLEARANCE  # m left for a generated obstacle's diagonal
    if ob.density > 0.0 and math.sqrt(2.0) * ob.size_max >= room:
        raise ConfigError(f"arena.obstacles.size_max: expected a value < (arena.size - 2 x "
                          f"{OBSTACLE_EDGE_CLEARANCE:g} m) / sqrt(2) = {max(room, 0.0) / math.sqrt(2.0):.3g} m "
                          f"for generated obstacles (arena.obstacles.density > 0) in an arena of "
                          f"{size:g} m, got {ob.size_max:g}")
    for i, sh in enumerate(ob.shapes):
        if not (0.0 <= sh.x <= size and 0.0 <= sh.y <= size):
            raise ConfigError(f"arena.obstacles.shapes[{i}]: expected a centre inside the arena "
                              f"[0, {size:g}] m, got ({sh.x:g}, {sh.y:g})")


