"""Maps of a sweep: per pair of swept axes, the class of each cell and its tightest margin, the binding family
marked, the base scenario's point drawn; report.md puts each map beside its numbers; results.parquet for tools."""
from __future__ import annotations

import itertools
import json
import os
from typing import Dict, List

import numpy as np

from .report import _plt, write_atomic
from .study import Study

CLASS_ORDER = ["error", "invalid", "infeasible", "no_timing", "failed_closed_loop", "feasible", "passed"]
CLASS_COLOURS = {"error": "#000000", "invalid": "#7f7f7f", "infeasible": "#d62728", "no_timing": "#ff7f0e",
                 "failed_closed_loop": "#9467bd", "feasible": "#2ca02c", "passed": "#1f77b4"}
FAMILY_MARK = {"friction": "F", "normal": "N", "torque": "T", "velocity": "V", "end_effector": "E",
               "orientation": "E", "stability": "S", "support": "S", "joint": "J", "equilibrium": "Q", "closure": "C"}


def tightest(row: dict, study_base: dict) -> float:
    """The smallest of the margins, each relative to its bound: (N - N_L)/N_L, (zeta - |f|/N)/zeta, 1 - |tau|/lim.
    NaN where the cell never reached a margin (infeasible, invalid, error)."""
    lim = study_base.get("limits", {})
    nl, zeta = lim.get("min_normal_force", 10.0), lim.get("friction_ratio", 0.2)
    parts = []
    if row.get("margin_normal_N") is not None:
        parts.append(row["margin_normal_N"] / max(nl, 1e-9))
    if row.get("margin_friction") is not None:
        parts.append(row["margin_friction"] / zeta)
    if row.get("torque_fraction") is not None:
        parts.append(1.0 - row["torque_fraction"])
    return float(min(parts)) if parts else float("nan")


def _mark(row) -> str:
    """Letters for the binding families (path check) or the planner's violated constraints."""
    out = []
    for name in (row.get("binding") or "").split(","):
        letter = next((v for k, v in FAMILY_MARK.items() if k in name), "?") if name else ""
        if letter and letter not in out:
            out.append(letter)
    return "".join(out)


def _numeric(values) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def maps(study: Study, rows: List[dict], out: str) -> List[dict]:
    """One figure per pair of axes (a line per axis when there is one); returns [{file, table}] for the report."""
    plt = _plt()
    axes = study.axes
    base = study.base_values()
    made = []
    pairs = list(itertools.combinations(range(len(axes)), 2)) if len(axes) > 1 else [(0, None)]
    for i, j in pairs:
        ax_i = axes[i]
        xs = sorted({r[ax_i.field] for r in rows}, key=lambda v: (str(type(v)), v))
        ys = sorted({r[axes[j].field] for r in rows}, key=lambda v: (str(type(v)), v)) if j is not None else [None]
        cls = np.full((len(ys), len(xs)), "", dtype=object)
        margin = np.full((len(ys), len(xs)), np.nan)
        marks = np.full((len(ys), len(xs)), "", dtype=object)
        for r in rows:
            a = xs.index(r[ax_i.field])
            b = ys.index(r[axes[j].field]) if j is not None else 0
            # Over the other axes, the worst class and the tightest margin at this point.
            rank = CLASS_ORDER.index(r["class"]) if r["class"] in CLASS_ORDER else 0
            if cls[b, a] == "" or rank < CLASS_ORDER.index(cls[b, a]):
                cls[b, a], marks[b, a] = r["class"], _mark(r)
            m = tightest(r, study.base)
            if not np.isnan(m):
                margin[b, a] = m if np.isnan(margin[b, a]) else min(margin[b, a], m)
        fig, (p1, p2) = plt.subplots(1, 2, figsize=(12, 4.8))
        rgb = np.array([[_rgb(CLASS_COLOURS.get(c, "#ffffff")) for c in row] for row in cls])
        p1.imshow(rgb, origin="lower", aspect="auto")
        for b in range(len(ys)):
            for a in range(len(xs)):
                if marks[b, a]:
                    p1.text(a, b, marks[b, a], ha="center", va="center", color="w", fontsize=8, weight="bold")
        im = p2.imshow(margin, origin="lower", aspect="auto", cmap="viridis")
        fig.colorbar(im, ax=p2, label="tightest margin (relative)")
        for p in (p1, p2):
            p.set_xticks(range(len(xs)), [_fmt(v) for v in xs], rotation=60, fontsize=7)
            p.set_xlabel(ax_i.field)
            if j is not None:
                p.set_yticks(range(len(ys)), [_fmt(v) for v in ys], fontsize=7)
                p.set_ylabel(axes[j].field)
            else:
                p.set_yticks([])
            bx = _position(base.get(ax_i.field), xs)
            by = _position(base.get(axes[j].field), ys) if j is not None else 0.0
            if bx is not None and by is not None:
                p.plot(bx, by, "*", ms=16, mfc="w", mec="k", label="base scenario")
        p1.set_title("class (letters: binding family)")
        p2.set_title("tightest margin")
        handles = [plt.Rectangle((0, 0), 1, 1, color=CLASS_COLOURS[c]) for c in CLASS_ORDER
                   if any(c == x for x in cls.ravel())]
        p1.legend(handles, [c for c in CLASS_ORDER if any(c == x for x in cls.ravel())], fontsize=7, loc="upper left",
                  bbox_to_anchor=(1.0, 1.0))
        name = f"map_{_slug(ax_i.field)}" + (f"__{_slug(axes[j].field)}" if j is not None else "") + ".png"
        fig.tight_layout()
        fig.savefig(os.path.join(out, name), dpi=110)
        plt.close(fig)
        header = f"| {axes[j].field if j is not None else ''} \\ {ax_i.field} | " + " | ".join(_fmt(v) for v in xs)
        table = [header + " |", "|---" * (len(xs) + 1) + "|"]
        for b in reversed(range(len(ys))):
            cells = [f"{cls[b, a]}{' ' + marks[b, a] if marks[b, a] else ''} ({margin[b, a]:.2f})"
                     if not np.isnan(margin[b, a]) else f"{cls[b, a]}{' ' + marks[b, a] if marks[b, a] else ''}"
                     for a in range(len(xs))]
            table.append(f"| {_fmt(ys[b]) if j is not None else ''} | " + " | ".join(cells) + " |")
        made.append({"file": name, "table": "\n".join(table)})
    return made


def write(study: Study, rows: List[dict], out: str, timing: Dict[str, float]) -> None:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq

        cols = {k: [r.get(k) for r in rows] for k in rows[0]} if rows else {}
        pq.write_table(pa.table({k: [None if v is None else (str(v) if k in ("binding", "message", "class")
                                                             else v) for v in vals]
                                 for k, vals in cols.items()}), os.path.join(out, "results.parquet"))
    except ImportError:
        pass
    made = maps(study, rows, out) if rows else []
    counts = {c: sum(r["class"] == c for r in rows) for c in CLASS_ORDER}
    lines = [f"# Sweep: {study.name}", "", f"Base scenario `{os.path.basename(study.base_path)}` -> stage "
             f"`{study.stage}` (engine `{study.engine}`), {len(rows)} cells over "
             + ", ".join(f"`{a.field}`" for a in study.axes) + ".", "",
             "| class | cells |", "|---|---|"] + [f"| {c} | {n} |" for c, n in counts.items() if n]
    lines += ["", "Timing: " + ", ".join(f"{k} {v:.3g}" for k, v in timing.items()), ""]
    lines += ["Letters mark what binds: F friction, N normal force, T torque limit, V velocity limit (path check); "
              "for an infeasible plan, what the planner violates, E the end-effector target, S the support "
              "polygon, J a joint limit, Q the equilibrium, C the foot closure (the solver stopped infeasible). In brackets, the tightest margin relative to its bound. The star is the "
              "base scenario.", ""]
    for m in made:
        lines += [f"![{m['file']}]({m['file']})", "", m["table"], ""]
    write_atomic(os.path.join(out, "report.md"), "\n".join(lines) + "\n")
    write_atomic(os.path.join(out, "summary.json"), json.dumps(
        {"study": study.name, "stage": study.stage, "engine": study.engine, "cells": len(study.cells),
         "done": len(rows), "classes": counts, "timing": timing}, indent=1))


def _rgb(h: str):
    return tuple(int(h[k:k + 2], 16) / 255 for k in (1, 3, 5))


def _fmt(v) -> str:
    return f"{v:.3g}" if isinstance(v, float) else str(v)


def _slug(s: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in s).strip("_")


def _position(value, ticks):
    """Where `value` falls on an axis of sorted ticks (fractional index), or None."""
    if value is None or not ticks or not _numeric(ticks) or not isinstance(value, (int, float)):
        return None
    return float(np.interp(value, ticks, range(len(ticks))))
