"""Matplotlib figures: Fig. 5 (scores), Fig. 4a (theta vs evaluations), Fig. 4b (reward).

Only this module imports matplotlib (Agg backend, headless). Figures are written with
fixed metadata so the same data gives the same PNG bytes.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import csv

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mrta.learning.rewards import make_reward  # noqa: E402

_META = {"Software": None}
COLORS = {"no_cooperation": "#9e9e9e", "naive": "#e07b39", "policy_learner": "#3a7dc9",
          "known_state": "#3c9a5f"}


def run_title(what: str, summary: dict[str, Any]) -> str:
    """A figure title naming what made it: ``what`` and the config name, backend, learner and
    runs per cell and strategy found in ``summary`` (keys ``name``, ``backend``, ``learner``,
    ``runs_per_group``; missing ones are left out)."""
    parts = [str(summary[k]) for k in ("name", "backend") if summary.get(k)]
    if summary.get("learner"):
        many = "," in str(summary["learner"])
        parts.append(f"learner{'s' if many else ''} {summary['learner']}")
    if summary.get("runs_per_group"):
        runs = summary["runs_per_group"]
        parts.append(f"{runs} run{'s' if runs != 1 else ''} per cell and strategy")
    return f"{what} ({', '.join(parts)})" if parts else what


def _suptitle(fig: Any, text: str, fontsize: float = 12.0) -> None:
    """A figure title wrapped to the figure's width (~0.55 em per character), so a long
    title on a one-panel figure is not cut off at the edges."""
    chars = max(20, int(fig.get_figwidth() * 72 / (0.55 * fontsize)))
    fig.suptitle(textwrap.fill(text, chars), fontsize=fontsize)


#: colours of strategies without one in COLORS (plugins), in order of appearance
_OTHER_COLORS = ("#8e44ad", "#c0392b", "#16a085", "#b7950b", "#6d4c41", "#d81b60")


def strategy_colors(names: Sequence[str]) -> dict[str, str]:
    """A colour for each strategy name (``base@variant`` uses its base's): the built-in
    ones keep theirs, any other name gets the next of :data:`_OTHER_COLORS` (cycled)."""
    out: dict[str, str] = {}
    others: dict[str, str] = {}
    for name in names:
        base = name.split("@")[0]
        if base not in COLORS and base not in others:
            others[base] = _OTHER_COLORS[len(others) % len(_OTHER_COLORS)]
        out[name] = COLORS.get(base) or others[base]
    return out


def _save(fig: Any, path: Path, description: str = "") -> Path:
    meta = {**_META, "Description": description} if description else _META
    fig.savefig(path, dpi=110, metadata=meta)
    plt.close(fig)
    return path


def plot_fig5(summary: dict[str, Any], path: Path, title: str = "") -> Path:
    """Mean score +/- 1 std per strategy against the number of poor performers, one panel
    per mu (paper Fig. 5)."""
    groups = summary["groups"]
    mus = sorted({g["mu"] for g in groups})
    poors = sorted({g["n_poor"] for g in groups})
    strategies = list(dict.fromkeys(g["strategy"] for g in groups))
    colors = strategy_colors(strategies)
    many = len(strategies) > 6  # the legend goes beside the panels, not over the bars
    fig, axes = plt.subplots(1, len(mus), figsize=(5.2 * len(mus) + (3.6 if many else 0.0), 4),
                             squeeze=False, sharey=True)
    width = 0.8 / max(len(strategies), 1)
    for ax, mu in zip(axes[0], mus):
        for j, s in enumerate(strategies):
            sel = {g["n_poor"]: g for g in groups if g["mu"] == mu and g["strategy"] == s}
            x = np.arange(len(poors)) + (j - (len(strategies) - 1) / 2) * width
            learned_on = s.partition("@")[2]  # validation variants: policy_learner@kinematic
            ax.bar(x, [sel[k]["score_mean"] for k in poors], width,
                   yerr=[sel[k]["score_std"] for k in poors], capsize=3,
                   color=colors[s], hatch="//" if learned_on == "kinematic" else None,
                   edgecolor="white", label=s)
        ax.set_xticks(np.arange(len(poors)), [str(k) for k in poors])
        physical = summary.get("profiles") == "physical"
        kind = "physically degraded robots" if physical else "poor performers"
        ax.set_xlabel(f"{kind} on a team of {summary.get('n_robots', 6)}")
        ax.set_title("physical profiles (true factor = calibrated ratio)" if physical
                     else f"mu = {mu:g}")
        ax.grid(axis="y", alpha=0.3)
    axes[0][0].set_ylabel("average global score (reward / cost s)")
    lo, hi = axes[0][0].get_ylim()
    if many:
        legend = axes[0][-1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), ncol=1)
    else:
        axes[0][0].set_ylim(lo, hi * 1.25)  # head room: the legend sits above the bars
        legend = axes[0][-1].legend(fontsize=8, loc="upper right", ncol=2)
    _suptitle(fig, title or run_title("Task performance", summary))
    fig.tight_layout()
    # the PNG's Description names what the legend shows (read back by the plugin check)
    return _save(fig, path, "legend: " + "; ".join(t.get_text() for t in legend.get_texts()))


def plot_learning_curve(traces: Sequence[tuple[str, Sequence[int], Sequence[float],
                                              float | Sequence[float]]],
                        path: Path, title: str = "Learning the cost factor") -> Path:
    """Fig. 4a: theta against evaluations. traces: (label, evaluations, thetas, true f:
    one number, or one per evaluation when it changes over the curve). Traces whose label
    starts with the same word share a colour (one colour per learner); good robots dotted."""
    fig, ax = plt.subplots(figsize=(7.2, 4.4))
    colors: dict[str, str] = {}
    drawn: set[tuple[tuple[int, ...], tuple[float, ...]]] = set()
    for label, ev, th, f in traces:
        key = label.split(":")[0]
        color = colors.setdefault(key, f"C{len(colors) % 10}")
        ls = ":" if "good" in label else "-"
        ax.plot(ev, th, lw=1.2, color=color, ls=ls, label=label)
        truth = [float(f)] * len(ev) if isinstance(f, (int, float)) else [float(x) for x in f]
        sig = (tuple(ev), tuple(round(x, 9) for x in truth))
        if sig not in drawn and ev:
            drawn.add(sig)
            ax.step(ev, truth, where="post", color="k", ls="--", lw=0.8, alpha=0.6)
    ax.plot([], [], color="k", ls="--", lw=0.8, label="true factor")
    ax.set_xlabel("evaluations (completed tasks of that robot)")
    ax.set_ylabel("theta (cost factor)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return _save(fig, path)


def plot_reward(shape: str, width: float, path: Path) -> Path:
    """Fig. 4b: the reward function over observed cost factors 0..4."""
    fn = make_reward(shape, width)
    c = np.linspace(0.0, 4.0, 401)
    fig, ax = plt.subplots(figsize=(5, 3.4))
    ax.plot(c, [fn(float(v)) for v in c])
    ax.axvline(1.0, color="k", lw=0.6, ls=":")
    ax.set_xlabel("observed cost factor c = actual / estimate")
    ax.set_ylabel("reward")
    ax.set_title(f"Cost factor reward ({shape}, width {width:g})")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def plot_learning_phase(panels: Sequence[tuple[str, Sequence[tuple[str, Sequence[int], Sequence[float], float]]]],
                        path: Path, title: str = "Learning phase: theta of every robot") -> Path:
    """Fig. 4a for a whole experiment: one panel per cell, theta of every robot against its
    evaluations, its true factor f_i dashed in the same colour.
    panels: (cell title, [(robot label, evaluations, thetas, true f)])."""
    n = max(len(panels), 1)
    cols = min(3, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.4 * rows), squeeze=False,
                             sharey=True)
    for ax, (cell_title, traces) in zip(axes.flat, panels):
        for i, (label, ev, th, f) in enumerate(traces):
            color = f"C{i % 10}"
            ax.plot(ev, th, lw=1.0, color=color, label=label)
            ax.axhline(f, color=color, ls="--", lw=0.8, alpha=0.8)
        ax.set_title(cell_title, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, ncol=2, loc="center right")
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("evaluations of that robot")
    for ax in axes[:, 0]:
        ax.set_ylabel("theta (dashed: true f_i)")
    _suptitle(fig, title)
    fig.tight_layout()
    return _save(fig, path)


def plot_validation(doc: dict[str, Any], path: Path, title: str = "") -> Path:
    """Validation under physics: per cell, true f_i, theta learned on each backend and the
    actual/estimated ratio measured in physics (bars per robot); and the scores of every
    evaluated variant on physics (mean +/- 1 std)."""
    cells_ = doc["cells"]
    n = len(cells_)
    many = any(len(c["scores"]) > 6 for c in cells_)  # slanted variant labels need height
    fig, axes = plt.subplots(n, 2, figsize=(11, (4.8 if many else 3.6) * n), squeeze=False,
                             gridspec_kw={"width_ratios": [3, 2]})
    series = [("true_factor", "true f_i", "#444444"),
              ("theta_kinematic", "theta learned on kinematic", "#e07b39"),
              ("theta_physics", "theta learned on physics", "#3a7dc9"),
              ("ratio_physics", "actual/estimate measured in physics", "#3c9a5f")]
    for row, c in enumerate(cells_):
        ax = axes[row][0]
        robots = c["robots"]
        x = np.arange(len(robots))
        w = 0.8 / len(series)
        for j, (key, label, color) in enumerate(series):
            ax.bar(x + (j - 1.5) * w, [r[key] for r in robots], w, color=color, label=label)
        ax.set_xticks(x, [f"r{r['robot']}" + ("*" if r["poor"] else "") for r in robots])
        ax.set_ylabel("cost factor")
        top = max(max(r[k] for k, _, _ in series if math.isfinite(r[k])) for r in robots)
        ax.set_ylim(0.0, (1.6 if many else 1.4) * top)
        which = ""
        if len(doc.get("learners", [])) * len(doc.get("models", [])) > 1:
            which = f"; theta of {doc['learners'][0]} + {doc['models'][0]}"
        ax.set_title(f"mu = {c['mu']:g}, {c['n_poor']} poor (*){which}", fontsize=10)
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=7, ncol=2, loc="upper center")
        ax = axes[row][1]
        scores = c["scores"]
        names = list(scores)
        ax.bar(np.arange(len(names)), [scores[s]["score_mean"] for s in names],
               yerr=[scores[s]["score_std"] for s in names], capsize=3,
               color=[strategy_colors(names)[s] for s in names])
        if len(names) > 6:  # many variants: slanted labels, one line each
            ax.set_xticks(np.arange(len(names)), names, fontsize=7, rotation=40, ha="right")
        else:
            ax.set_xticks(np.arange(len(names)), [s.replace("@", "\n@") for s in names], fontsize=7)
        lo = min(scores[s]["score_mean"] - scores[s]["score_std"] for s in names)
        hi = max(scores[s]["score_mean"] + scores[s]["score_std"] for s in names)
        pad = max(hi - lo, 0.05 * abs(hi), 1e-6)
        ax.set_ylim(max(0.0, lo - 0.15 * pad), hi + 0.1 * pad)
        ax.set_ylabel("score on physics (reward / cost s)")
        ax.set_title(f"{c['runs']} physics runs per variant", fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    _suptitle(fig, title or "Learned cost factors under realistic (PyBullet) motion")
    fig.tight_layout()
    return _save(fig, path)


def plot_calibration(doc: dict[str, Any], path: Path) -> Path:
    """calibration.json: per-leg ratio actual / nominal against leg length (dots), bin means
    +/- 1 std (line), the calibrated scalar (dashed); one row per cell, one panel per robot."""
    cells_ = doc["cells"]
    n = max(len(c["robots"]) for c in cells_)
    fig, axes = plt.subplots(len(cells_), n, figsize=(2.6 * n, 2.5 * len(cells_)),
                             squeeze=False, sharex=True)
    for row, c in enumerate(cells_):
        for col in range(n):
            ax = axes[row][col]
            if col >= len(c["robots"]):
                ax.axis("off")
                continue
            e = c["robots"][col]
            prof = e["profile"]
            kind = prof["profile"]
            unit = {"payload_kg": "kg", "max_torque_nm": "N m", "wheel_radius_m": "m",
                    "friction": "(mu)", "capacity_as": "A s", "c_rr": "(c_rr)",
                    "state_of_health": "(SoH)", "gearbox_friction_nm": "N m"}
            value = next((f"{v:.3g} {unit.get(k, k)}" for k, v in prof.items() if k != "profile"), "")
            color = "#777777" if kind == "nominal" else "#c0392b"
            ax.scatter([leg["length_m"] for leg in e["legs"]], [leg["ratio"] for leg in e["legs"]],
                       s=6, color=color, alpha=0.5)
            bins = [b for b in e["ratio_by_leg"] if b["n"]]
            mids = [(b["leg_min_m"] + b["leg_max_m"]) / 2 for b in bins]
            ax.errorbar(mids, [b["ratio_mean"] for b in bins], yerr=[b["ratio_std"] for b in bins],
                        color="black", marker="o", ms=3, capsize=2, lw=1)
            if e["ratio_mean"] is None:  # failed on its first leg
                ax.set_title(f"r{e['robot']} {kind} {value}\ncannot move", fontsize=8)
            else:
                ax.axhline(e["ratio_mean"], color=color, ls="--", lw=1)
                ax.set_title(f"r{e['robot']} {kind} {value}\nscalar {e['ratio_mean']:.3f}",
                             fontsize=8)
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7)
            if col == 0:
                ax.set_ylabel(f"{c['n_poor']} degraded\nactual / nominal", fontsize=8)
            if row == len(cells_) - 1:
                ax.set_xlabel("leg length, m", fontsize=8)
    fig.suptitle("Calibration: actual / nominal time per leg (dwell included)", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def plot_scaling(doc: dict[str, Any], path: Path) -> Path:
    """Episode CPU time on one core (s) against team size and tasks per robot, log-log,
    with the fitted growth order (exponent) of each series."""
    series = doc["series"]
    labels = {"constant_density": "kinematic, constant density (arena area ~ team)",
              "kinematic_n_robots": "kinematic, fixed 50 m arena",
              "physics_n_robots": "physics, fixed arena, 2 tasks/robot",
              "kinematic_tasks_per_robot": "kinematic, 6 robots"}
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for s in series:
        ax = axes[0] if s["vary"] == "n_robots" else axes[1]
        xs = [p["size"] for p in s["points"]]
        ys = [p.get("seconds", p["wall_s"]) for p in s["points"]]
        name = labels.get(s.get("name", ""), f"{s['backend']} ({s['note']})")
        ax.loglog(xs, ys, "o-", label=f"{name}: exponent {s.get('exponent', s['slope']):.2f}")
    axes[0].set_xlabel("robots on the team (50 tasks each unless stated)")
    axes[1].set_xlabel("tasks per robot (6 robots)")
    for ax in axes:
        ax.set_ylabel("CPU time per episode, s")
        ax.grid(alpha=0.3, which="both")
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi * 6)  # head room: the legend sits above the curves
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle("Episode cost against problem size (one core)")
    fig.tight_layout()
    return _save(fig, path)


def plot_dead_zone(rows: Sequence[dict[str, Any]], flat: Sequence[dict[str, Any]], path: Path) -> Path:
    """Left: PGRL's dead zone (theta where the unperturbed proposal always wins) against
    eps for each true factor: noise-free band, and its bounds in expectation under
    per-task noise for each gaussian reward width (markers). Right: the triangular reward's
    no-gradient region (all three proposals score 0) against the reward width.
    rows: :func:`mrta.experiment.learners.dead_zone_table`; flat: (factor, width, below,
    above) dicts."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    ax = axes[0]
    factors = sorted({r["factor"] for r in rows})
    widths = [k for k in rows[0] if k.startswith("width")]
    for i, f in enumerate(factors):
        sel = [r for r in rows if r["factor"] == f]
        eps = [r["epsilon"] for r in sel]
        lo = [r["noise_free"][0] for r in sel]
        hi = [r["noise_free"][1] for r in sel]
        color = f"C{i}"
        ax.fill_between(eps, lo, hi, color=color, alpha=0.25, label=f"f = {f:g}: noise-free dead zone")
        ax.axhline(f, color=color, ls="--", lw=0.8)
        for j, w in enumerate(widths):
            marker = "ov^s"[j % 4]
            ax.plot(eps, [r[w][0] for r in sel], marker, color=color, ms=3.5, mfc="none",
                    label=f"noise 0.1, reward {w}" if i == 0 else None)
            ax.plot(eps, [r[w][1] for r in sel], marker, color=color, ms=3.5, mfc="none")
    ax.set_xlabel("eps (perturbation)")
    ax.set_ylabel("theta")
    ax.set_title("PGRL dead zone: the unperturbed theta always wins")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    ax = axes[1]
    for i, f in enumerate(sorted({r["factor"] for r in flat})):
        sel = [r for r in flat if r["factor"] == f]
        ax.plot([r["width"] for r in sel], [max(0.0, r["below"]) for r in sel], "-", color=f"C{i}",
                label=f"f = {f:g}: stuck when theta <= this")
        ax.axhline(f, color=f"C{i}", ls="--", lw=0.8)
    ax.axhline(1.0, color="k", ls=":", lw=0.8, label="theta_0 = 1")
    ax.set_xlabel("triangular reward width")
    ax.set_ylabel("theta")
    ax.set_title("Triangular reward (eps 0.5): no gradient far below f")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def plot_drift(trace_csv: Path, doc: dict[str, Any], path: Path) -> Path:
    """Tracking figure of ``mrta drift``: one row per robot with changes, one column per
    detector; theta of every learner against time (s), the true factor dashed. For
    physical causes (``doc["reference"]``) the dashed line is the robot's in-episode ratio
    (centred median of 5) and the dots are the observed ratios (drift_ratios.csv)."""
    with trace_csv.open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    ratio_csv = trace_csv.with_name("drift_ratios.csv")
    physical = doc.get("reference") == "in-episode ratio" and ratio_csv.exists()
    dots: list[dict[str, str]] = []
    if physical:
        with ratio_csv.open(encoding="utf-8") as fh:
            dots = list(csv.DictReader(fh))
    truth_label = "in-episode ratio (median of 5)" if physical else "true factor"
    robots = list(dict.fromkeys(int(c[0]) for c in doc["changes"]))
    causes = {int(c[0]): str(c[1]) for c in doc["changes"]}
    dets = list(dict.fromkeys(r["detector"] for r in rows))
    learners = list(dict.fromkeys(r["learner"] for r in rows))
    fig, axes = plt.subplots(len(robots), len(dets), figsize=(6.0 * len(dets), 2.9 * len(robots)),
                             squeeze=False, sharex=True)
    for i, robot in enumerate(robots):
        for j, det in enumerate(dets):
            ax = axes[i][j]
            truth_drawn = False
            for n, name in enumerate(learners):
                sel = [r for r in rows if r["learner"] == name and r["detector"] == det
                       and int(r["robot"]) == robot]
                t = [float(r["time"]) for r in sel]
                ax.step(t, [float(r["theta"]) for r in sel], where="post", lw=1.0, color=f"C{n}",
                        label=name)
                seen = [d for d in dots if d["learner"] == name and d["detector"] == det
                        and int(d["robot"]) == robot]
                if seen:
                    ax.scatter([float(d["time"]) for d in seen], [float(d["ratio"]) for d in seen],
                               s=7, color=f"C{n}", alpha=0.35, linewidths=0)
                if not truth_drawn and sel:
                    ax.plot(t, [float(r["true_factor"]) for r in sel], "k--", lw=1.0, label=truth_label)
                    truth_drawn = True
            what = f" ({causes[robot]})" if physical else ""
            ax.set_title(f"robot {robot}{what}, change detection: {det}", fontsize=10)
            ax.grid(alpha=0.3)
            ax.set_ylabel("theta / ratio" if physical else "theta")
            if i == 0 and j == 0:
                ax.legend(fontsize=7, ncol=3)
    for ax in axes[-1]:
        ax.set_xlabel("episode time, s (run 0)")
    fig.suptitle("Tracking a changing cost factor" + (": physical causes, dots = observed ratios"
                                                       if physical else ""))
    fig.tight_layout()
    return _save(fig, path)


_SWEEP_UNITS = {"payload": "kg", "weak_motor": "N m", "wheel_radius": "m", "low_traction": "mu",
                "battery": "A s", "tyre": "c_rr", "aged_battery": "state of health",
                "hot_motor": "N m"}


def plot_sweep(doc: dict[str, Any], path: Path) -> Path:
    """Severity sweep (:mod:`mrta.experiment.severity`): calibrated ratio against each
    profile's parameter, one line per floor; "cannot move" drawn as crosses at the top;
    the target ratio and the value that gives it (default floor) dashed; grid values
    beyond the kind's plausible limit (``doc["beyond"]``, ``doc["limits"]``) on a grey band."""
    kinds = list(doc["grid"])
    cols = 4
    rows = math.ceil(len(kinds) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.7 * rows), squeeze=False)
    top = 5.0
    for k, kind in enumerate(kinds):
        ax = axes[k // cols][k % cols]
        for floor, colour in zip(doc["floors"], ("#2c3e50", "#c0392b")):
            rows_ = doc["ratios"][floor][kind]
            xs = [r["value"] for r in rows_]
            ys = [min(r["ratio"], top) if r["ratio"] is not None else top for r in rows_]
            ax.plot(xs, ys, marker="o", ms=3, color=colour, lw=1, label=floor)
            stuck = [x for x, r in zip(xs, rows_) if r["ratio"] is None or math.isinf(r["ratio"])]
            ax.scatter(stuck, [top] * len(stuck), marker="x", s=40, color=colour, zorder=3)
        ax.axhline(doc["target"], color="grey", ls="--", lw=0.8)
        beyond = doc.get("beyond", {}).get(kind)
        if beyond:  # grid values the target solver does not use: shaded
            limit = doc["limits"][kind]
            end = min(beyond) if min(beyond) < limit else max(beyond)
            ax.axvspan(limit, end, color="grey", alpha=0.15, lw=0)
            ax.text(0.5 * (limit + end), 4.4, "beyond the\nplausible limit", ha="center",
                    fontsize=7, color="dimgrey")
        sev = doc["severity"].get(kind, {}).get("value")
        if sev is not None:
            ax.axvline(sev, color="#2c3e50", ls=":", lw=1)
        ax.set_ylim(0.9, top + 0.2)
        ax.set_title(f"{kind}" + (f"  (2x at {sev:.3g})" if sev is not None else ""), fontsize=9)
        ax.set_xlabel(_SWEEP_UNITS.get(kind, ""), fontsize=8)
        if kind == "battery":
            ax.set_xscale("log")
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        if k % cols == 0:
            ax.set_ylabel("calibrated ratio", fontsize=8)
        if k == 0:
            ax.legend(fontsize=7)
    for k in range(len(kinds), rows * cols):
        axes[k // cols][k % cols].axis("off")
    fig.suptitle(f"Calibrated ratio per profile parameter ({doc['legs']['count']} legs each; "
                 f"x at the top = cannot move)", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def plot_oracle_gain(doc: dict[str, Any], path: Path, title: str = "") -> Path:
    """Per cell, left: each oracle's and each learner variant's score gain over naive
    (x 10^3, paired bootstrap 95 % CI); right: the share of its oracle's gain the learner
    recovers (0 = naive, 1 = the oracle) with its CI, drawn within [-2, 4] (an interval
    reaching beyond ends in an arrow: a share is undefined where the oracle's own gain
    spans 0)."""
    cells_ = [c for c in doc["cells"] if c.get("oracle_gain")]
    rows: list[tuple[str, float, list[float], float | None, list[float] | None, Any]] = []
    for c in cells_:
        tag = f"mu {c['mu']:g}, {c['n_poor']} poor"
        oracles: dict[str, dict[str, Any]] = {}
        for g in c["oracle_gain"].values():
            oracles.setdefault(g.get("oracle", "known_state"), g)
        for name, g in oracles.items():
            rows.append((f"{tag}: {name} (oracle)", g["oracle_gain"] * 1e3,
                         [x * 1e3 for x in g["oracle_gain_ci95"]], None, None, "#555555"))
        for i, (v, g) in enumerate(sorted(c["oracle_gain"].items())):
            rows.append((f"{tag}: {v} ({g['runs']} runs)", g["gain"] * 1e3, [x * 1e3 for x in g["gain_ci95"]],
                         g["share"], g["share_ci95"], plt.get_cmap("tab10")(i % 10)))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 1.2 + 0.42 * max(1, len(rows))), sharey=True,
                                 gridspec_kw={"width_ratios": [1.2, 1.0]})
    lo_x, hi_x = -2.0, 4.0
    for y, (_, gain, gci, share, sci, color) in enumerate(rows):
        if math.isfinite(gain):
            err = [[gain - gci[0]], [gci[1] - gain]] if all(map(math.isfinite, gci)) else None
            ax.errorbar([gain], [y], xerr=err, fmt="s" if share is None else "o", color=color, capsize=4)
        if share is None or sci is None or not math.isfinite(share):
            continue
        shown = min(max(share, lo_x), hi_x)
        bx.plot([shown], [y], "o", color=color)
        if all(map(math.isfinite, sci)):
            a, b = max(sci[0], lo_x), min(sci[1], hi_x)
            bx.plot([a, b], [y, y], color=color, lw=1.5)
            for edge, beyond, marker in ((lo_x, sci[0] < lo_x, "<"), (hi_x, sci[1] > hi_x, ">")):
                if beyond:
                    bx.plot([edge], [y], marker, color=color)
            if sci[0] < lo_x or sci[1] > hi_x:
                bx.annotate(f"CI [{sci[0]:.3g}, {sci[1]:.3g}]", (hi_x, y), xytext=(-4, 6),
                            textcoords="offset points", ha="right", fontsize=7, color=color)
    ax.axvline(0.0, color="#888888", lw=1)
    ax.set_yticks(range(len(rows)), [r[0] for r in rows], fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("score gain over naive (x 10^3), paired 95 % CI")
    ax.grid(axis="x", alpha=0.3)
    bx.axvline(0.0, color="#888888", lw=1)
    bx.axvline(1.0, color="#444444", lw=1, ls="--")
    bx.set_xlim(lo_x - 0.2, hi_x + 0.2)
    bx.set_xlabel("share of the oracle's gain, (L - N) / (O - N)")
    bx.grid(axis="x", alpha=0.3)
    _suptitle(fig, title or "How much of the oracle's gain each learner recovers (paired bootstrap 95 % CI)",
              fontsize=10)
    fig.tight_layout()
    return _save(fig, path)
