"""`legstiff sweep STUDY.toml`: every cell of a study (legstiff.study) run to its stage on Dask, results streamed to
results.csv as they arrive (so that `--resume` goes on where an interrupted sweep stopped), then results.parquet,
maps and report.md.

Classes of a cell: infeasible (no q_f; `binding` names what the planner violates), no_timing (no duration keeps (26)
feasible along the path; `binding` names the families), feasible (passes its stage: planner or path check),
passed / failed_closed_loop (stage 'simulation'), invalid (the cell's scenario is rejected as input), error (an
unexpected failure, after one retry).
"""
from __future__ import annotations

import csv
import os
import tempfile
import time
from typing import Callable, Dict, List, Optional

import numpy as np

from . import _core, pipeline, scenario, timing
from .study import Study, apply

CLASSES = ("infeasible", "no_timing", "feasible", "passed", "failed_closed_loop", "invalid", "error")
METRICS = ("class", "binding", "cost", "margin_normal_N", "margin_friction", "torque_fraction", "duration_s",
           "plane_force_peak_N", "plane_force_final_N", "wall_s", "message")


def payload(study: Study, index: int) -> dict:
    """Cell `index` as plain data: what a worker on another machine needs, and nothing else."""
    axes = {a.field: a for a in study.axes}
    return {"index": index, "name": f"{study.name}#{index}", "cell": study.cells[index],
            "doc": apply(study.base, study.cells[index], axes, study.source), "files": study.files,
            "stage": study.stage, "engine": study.engine}


def _margins(sc, stance, plane, states) -> Dict[str, float]:
    """Smallest N - N_L, zeta - |f|/N and largest |tau|/limit of (26) over the given (q, v, a) states."""
    ctrl = _core.Controller(sc.model, stance, plane, pipeline.controller_settings(sc, _core.ControllerMode.Qp))
    d = stance.dim
    mn = mf = np.inf
    tf = 0.0
    lim = np.where(sc.torque_limit > 0, sc.torque_limit, np.inf)
    for q, v, a in states:
        out = ctrl.solve(q, v, q, v, a)
        N = np.array(out.normal_force)
        f = np.array(out.tangential_force).reshape(len(N), d - 1)
        mn = min(mn, float((N - sc.min_normal_force).min()))
        ratio = np.linalg.norm(f, axis=1) / np.maximum(N, 1e-12)
        mf = min(mf, float((sc.friction_ratio - ratio).min()))
        tf = max(tf, float((np.abs(out.tau) / lim).max()))
    return {"margin_normal_N": mn, "margin_friction": mf, "torque_fraction": tf}


def run_cell(p: dict) -> dict:
    """One cell, deterministic. Raises only on an unexpected failure (the engine retries it once)."""
    t0 = time.perf_counter()
    row = {"index": p["index"], **p["cell"], **{k: None for k in METRICS}}
    row["message"] = ""
    with tempfile.TemporaryDirectory() as tmp:
        doc = p["doc"]
        for rel, text in p["files"].items():  # URDFs that are not from a package travel with the cell
            path = os.path.join(tmp, os.path.basename(rel))
            with open(path, "w") as fh:
                fh.write(text)
            for owner in (doc["robot"], doc["robot"].get("arm", {})):
                if isinstance(owner, dict) and owner.get("urdf") == rel:
                    owner["urdf"] = path
        try:
            sc = scenario.from_dict(doc, tmp, p["name"], p["name"])
        except (scenario.ScenarioError, ValueError) as e:
            row.update({"class": "invalid", "message": str(e), "wall_s": time.perf_counter() - t0})
            return row
    stance, plane, _, target = sc.build()
    try:
        if p["stage"] == "planner":
            minima, tried = pipeline.local_minima(sc, stance, plane, target)
            if not minima:
                raise pipeline.Rejected("planner", "no feasible q_f",
                                        {"violated": list(min(tried, key=lambda c: max(
                                            c["result"].residuals.values()))["result"].violated)})
            best = minima[0]["result"]
            z = np.zeros(sc.model.nv)
            row.update({"class": "feasible", "cost": float(best.cost),
                        **_margins(sc, stance, plane, [(best.q, z, z)])})
        else:
            prep = pipeline.prepare(sc)
            T = float(prep.scenario.trajectory_duration)
            states = [prep.trajectory.sample(float(t)) for t in np.linspace(0.0, T, timing.PATH_SAMPLES)]
            row.update({"cost": float(prep.plan.cost), "duration_s": T,
                        **_margins(prep.scenario, stance, plane, states)})
            if p["stage"] == "path_check":
                row["class"] = "feasible"
            else:
                if p["engine"] == "mujoco":
                    from . import mujoco_run
                    r = mujoco_run.run(sc)
                    mc = r.metrics["controller"]
                    peak, final = mc["plate_force_max_N"], mc["plate_force_final_N"]
                else:
                    r = pipeline.run(sc)
                    mc = r.metrics["controller"]
                    peak, final = mc["plane_force_max_N"], mc["plane_force_final_N"]
                row.update({"class": "passed" if r.passed else "failed_closed_loop", "plane_force_peak_N": peak,
                            "plane_force_final_N": final,
                            "message": "; ".join(c.name for c in r.claims if not c.passed)})
    except pipeline.Rejected as e:
        row["class"] = "infeasible" if e.stage == "planner" else "no_timing"
        row["binding"] = ",".join(e.details.get("violated") or e.details.get("binding_families") or [])
        row["message"] = e.reason
    row["wall_s"] = time.perf_counter() - t0
    return row


def columns(study: Study) -> List[str]:
    return ["index"] + [a.field for a in study.axes] + list(METRICS)


def read_rows(path: str, study: Study) -> List[dict]:
    """Rows of an existing results.csv; raises ValueError when it belongs to another study."""
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        if reader.fieldnames != columns(study):
            raise ValueError(f"{path} has columns {reader.fieldnames}, not this study's {columns(study)}; "
                             f"use another --out or drop --resume")
        rows = []
        for r in reader:
            r["index"] = int(r["index"])
            for k in ("cost", "margin_normal_N", "margin_friction", "torque_fraction", "duration_s",
                      "plane_force_peak_N", "plane_force_final_N", "wall_s"):
                r[k] = float(r[k]) if r[k] not in ("", "None") else None
            for a in study.axes:
                try:
                    r[a.field] = float(r[a.field])
                except ValueError:
                    pass
            rows.append(r)
    return rows


def error_row(study: Study, index: int, exc: BaseException) -> dict:
    row = {"index": index, **study.cells[index], **{k: None for k in METRICS}}
    row.update({"class": "error", "message": f"{type(exc).__name__}: {exc}"})
    return row


def run(study: Study, out: str, workers: Optional[int] = None, scheduler: Optional[str] = None,
        resume: bool = False, serial: bool = False, progress: Optional[Callable[[str, float], None]] = None,
        on_row: Optional[Callable[[dict], None]] = None) -> List[dict]:
    """Runs every cell not yet in out/results.csv (all of them unless `resume`), on a LocalCluster of `workers`
    processes (default: the machine's cores), on the cluster at `scheduler`, or `serial`ly in this process."""
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "results.csv")
    rows = read_rows(path, study) if resume and os.path.exists(path) else []
    done = {r["index"] for r in rows}
    pending = [i for i in range(len(study.cells)) if i not in done]
    fh = open(path, "a" if rows else "w", newline="")
    writer = csv.DictWriter(fh, fieldnames=columns(study))
    if not rows:
        writer.writeheader()
        fh.flush()
    total = len(study.cells)

    def record(row):
        writer.writerow({k: row.get(k) for k in columns(study)})
        fh.flush()  # on disk as it arrives: an interrupted sweep loses nothing it finished
        rows.append(row)
        if on_row:
            on_row(row)
        if progress:
            progress("cells", len(rows) / total)

    try:
        if serial:
            for i in pending:
                try:
                    record(run_cell(payload(study, i)))
                except Exception:  # noqa: BLE001 -- retried once, then recorded
                    try:
                        record(run_cell(payload(study, i)))
                    except Exception as e:  # noqa: BLE001
                        record(error_row(study, i, e))
        elif pending:
            _run_dask(study, pending, workers, scheduler, record)
    finally:
        fh.close()
    return sorted(rows, key=lambda r: r["index"])


def _run_dask(study, pending, workers, scheduler, record):
    def failed(i, exc):
        record(error_row(study, i, exc))

    dask_map(run_cell, {i: payload(study, i) for i in pending}, f"legstiff-{study.name}", record, failed, workers,
             scheduler)


def dask_map(fn, jobs: Dict[int, object], key: str, on_result, on_failure, workers=None, scheduler=None) -> None:
    """fn(job) for every job on Dask (a LocalCluster of `workers` single-threaded processes, or the cluster at
    `scheduler`), each result passed to on_result(result) as it arrives. A job that raises is retried once by Dask,
    then passed to on_failure(index, exception); a result lost with a worker before it arrived is computed again."""
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        attempt = {i: 0 for i in jobs}

        def submit(i):
            attempt[i] += 1
            return client.submit(fn, jobs[i], key=f"{key}-{i}-{attempt[i]}", retries=1, pure=False)

        futures = {submit(i): i for i in jobs}
        queue = as_completed(list(futures))
        for fut in queue:
            i = futures.pop(fut)
            try:
                result = fut.result()
            except Exception as e:  # noqa: BLE001
                if fut.status != "error" and attempt[i] < 3:
                    # Not the job's failure: its result was lost with a worker before it reached us. Again.
                    again = submit(i)
                    futures[again] = i
                    queue.add(again)
                    continue
                on_failure(i, e)
                continue
            on_result(result)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def makespan(cell_seconds: List[float], workers: int, overhead: float) -> float:
    """Wall time of the measured cells on `workers` workers (longest first, each to the least loaded worker), each
    cell costing `overhead` more on its worker for Dask's scheduling."""
    loads = [0.0] * workers
    for t in sorted(cell_seconds, reverse=True):
        i = loads.index(min(loads))
        loads[i] += t + overhead
    return max(loads) if loads else 0.0


def task_overhead(n: int = 200, workers: int = 2) -> float:
    """Dask's scheduling cost per task on this machine (s): n no-op tasks through a LocalCluster, timed."""
    from dask.distributed import Client, LocalCluster, wait

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        wait(client.map(lambda x: x, range(10), pure=False))
        t0 = time.perf_counter()
        wait(client.map(lambda x: x, range(n), pure=False))
        return (time.perf_counter() - t0) / n
