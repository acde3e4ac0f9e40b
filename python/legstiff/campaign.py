"""Random variants of a scenario, each run through the pipeline and put in exactly one class:

- rejected_static: the planner finds no feasible q_f (named by it);
- rejected_timing: no timing of the path keeps (26) feasible;
- passed: every claim holds in closed loop;
- failed_closed_loop: accepted, then a claim failed;
- error: the pipeline raised (a bug to report, counted apart).

A variant tilts the wall's normal by up to 45 degrees about a random axis, scales the force by 0.25 to 2 and the
stiffness by 0.5 to 5 (log-uniform), and slides up to 10 cm in a random direction of the new plane. It runs with
the task-space reference and the end-effector loops on. Each variant
is generated from (seed, index) alone, so it is the same wherever and in whatever order it runs."""
from __future__ import annotations

import copy
import math
import time
from typing import Dict, List, Optional

import numpy as np

from . import pipeline, scenario as scenario_mod
from .geometry import rotate

CLASSES = ("rejected_static", "rejected_timing", "passed", "failed_closed_loop", "error")
MAX_TILT = math.radians(45.0)
FORCE_SCALE = (0.25, 2.0)
STIFFNESS_SCALE = (0.5, 5.0)
MAX_SLIDE = 0.10
_DEFAULTS = scenario_mod.Scenario.__dataclass_fields__


def variant(sc: scenario_mod.Scenario, seed: int, index: int) -> tuple:
    """Variant `index` of `sc` and the parameters drawn for it."""
    rng = np.random.default_rng([seed, index])
    planar = sc.model.floating_base.name == "Planar"
    n0 = np.asarray(sc.plane_normal, float)
    n0 = n0 / np.linalg.norm(n0)
    tilt = rng.uniform(0.0, MAX_TILT)
    if planar:
        axis = np.array([0.0, 0.0, 1.0]) * rng.choice([-1.0, 1.0])
    else:
        axis = np.cross(n0, rng.normal(size=3))
    n = rotate(n0, axis, tilt)
    if planar:
        tangent = np.array([-n[1], n[0], 0.0]) * rng.choice([-1.0, 1.0])
    else:
        t1 = np.cross(n, rng.normal(size=3))
        tangent = t1 / np.linalg.norm(t1)
    slide = rng.uniform(0.0, MAX_SLIDE) * tangent
    force = sc.press_force * rng.uniform(*FORCE_SCALE)
    stiffness = sc.stiffness * math.exp(rng.uniform(math.log(STIFFNESS_SCALE[0]), math.log(STIFFNESS_SCALE[1])))
    v = copy.copy(sc)
    v.name = f"{sc.name}#{index}"
    v.plane_normal, v.slide = n, slide  # 3-vectors, as a loaded scenario holds them; planar ones keep z = 0
    v.stiffness, v.depth = stiffness, force / stiffness
    # A variant runs the whole controller, the paper's included: a task-space reference, its timing found, and
    # the end-effector loops at their defaults (the paper-faithful scenario has them off).
    v.trajectory, v.trajectory_duration = "task_space", "auto"
    v.ee_position_gain = _DEFAULTS["ee_position_gain"].default
    v.ee_force_gain = _DEFAULTS["ee_force_gain"].default
    params = {"tilt_deg": math.degrees(tilt), "force_N": force, "stiffness_N_per_m": stiffness,
              "slide_m": float(np.linalg.norm(slide)), "normal": [float(x) for x in n]}
    return v, params


def run_variant(path: str, seed: int, index: int, engine: str = "legstiff",
                engine_settings: Optional[dict] = None) -> Dict[str, object]:
    """One row: the variant's parameters, its class and why, and the run's numbers when it ran. `engine` is
    'legstiff' (its own simulator) or 'mujoco' (the [mujoco] table, updated by `engine_settings`)."""
    sc = scenario_mod.load(path) if path != "paper" else scenario_mod.paper()
    v, row = variant(sc, seed, index)
    v.mujoco = {**sc.mujoco, **(engine_settings or {})}
    row.update(index=index, reason="", duration_s=None, plane_force_max_N=None, plane_force_final_N=None,
               engine=engine)
    t0 = time.perf_counter()
    try:
        if engine == "mujoco":
            from . import mujoco_run
            r = mujoco_run.run(v)
        else:
            r = pipeline.run(v)
    except pipeline.Rejected as e:
        row["class"] = "rejected_static" if e.stage == "planner" else "rejected_timing"
        row["reason"] = e.reason
    except Exception as e:  # noqa: BLE001 -- recorded, never sinks the campaign
        row["class"], row["reason"] = "error", f"{type(e).__name__}: {e}"
    else:
        mc = r.metrics["controller"]
        row["class"] = "passed" if r.passed else "failed_closed_loop"
        row["reason"] = "; ".join(f"{c.name}: {c.value}" for c in r.claims if not c.passed)
        if engine == "mujoco":
            row.update(duration_s=float(r.scenario.trajectory_duration), plane_force_max_N=mc["plate_force_max_N"],
                       plane_force_final_N=mc["plate_force_final_N"],
                       min_normal_force_N=min(mc["min_normal_force_N"].values()),
                       max_friction_ratio=max(mc["max_friction_ratio"].values()),
                       max_foot_slip_m=max(mc["max_foot_slip_m"].values()),
                       out_of_contact_fraction=max(mc["out_of_contact_fraction"].values()),
                       status_counts=mc["status_counts"])
            row["wall_s"] = time.perf_counter() - t0
            return row
        row.update(duration_s=r.reference["duration_s"], plane_force_max_N=mc["plane_force_max_N"],
                   plane_force_final_N=mc["plane_force_final_N"],
                   min_normal_force_N=min(mc["min_normal_force_N"].values()),
                   max_friction_ratio=max(mc["max_abs_friction_ratio"].values()),
                   status_counts=mc["status_counts"])
    row["wall_s"] = time.perf_counter() - t0
    return row


def _run_job(job):
    return run_variant(*job)


def run(path: str, samples: int, seed: int = 0, workers: Optional[int] = None, progress=None,
        engine: str = "legstiff", engine_settings: Optional[dict] = None,
        scheduler: Optional[str] = None) -> List[dict]:
    """All variants, in index order, on Dask (as `legstiff sweep`): a LocalCluster of `workers` processes (default:
    the machine's cores), or the cluster at `scheduler`; `workers=1` runs them in this process. A variant that
    raises is retried once; run_variant itself records what the pipeline raises as an 'error' row."""
    jobs = [(path, seed, i, engine, engine_settings) for i in range(samples)]
    rows = []
    if workers == 1 and not scheduler:
        for j in jobs:
            rows.append(run_variant(*j))
            if progress:
                progress(len(rows) / samples)
        return rows
    from .sweep import dask_map

    def done(row):
        rows.append(row)
        if progress:
            progress(len(rows) / samples)

    def failed(i, exc):  # run_variant records what the pipeline raises; this is the machinery failing twice
        sc = scenario_mod.load(path) if path != "paper" else scenario_mod.paper()
        row = variant(sc, seed, i)[1]
        row.update(index=i, engine=engine, reason=f"{type(exc).__name__}: {exc}", duration_s=None,
                   plane_force_max_N=None, plane_force_final_N=None, wall_s=None)
        row["class"] = "error"
        done(row)

    dask_map(_run_job, {j[2]: j for j in jobs}, f"legstiff-campaign-{seed}", done, failed, workers, scheduler)
    return sorted(rows, key=lambda r: r["index"])


def table(rows: List[dict]) -> str:
    """A markdown table of the classes, then one line per variant that did not pass."""
    counts = {c: sum(r["class"] == c for r in rows) for c in CLASSES}
    lines = ["| class | variants |", "|---|---|"] + [f"| {c} | {counts[c]} |" for c in CLASSES]
    lines.append(f"| total | {len(rows)} |")
    ran = [r for r in rows if r["plane_force_max_N"] is not None]
    if ran:
        over = max(r["plane_force_max_N"] / r["force_N"] for r in ran)
        lines += ["", f"Peak plane force over target, worst accepted variant: {over:.4f}x."]
    others = [r for r in rows if r["class"] != "passed"]
    if others:
        lines += ["", "| # | class | tilt (deg) | force (N) | k (N/m) | slide (m) | reason |", "|---|---|---|---|---|---|---|"]
        lines += [f"| {r['index']} | {r['class']} | {r['tilt_deg']:.1f} | {r['force_N']:.1f} | "
                  f"{r['stiffness_N_per_m']:.0f} | {r['slide_m']:.3f} | {r['reason']} |" for r in others]
    return "\n".join(lines)
