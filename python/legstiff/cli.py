"""The `legstiff` command: reproduce the paper, or run the same pipeline on any robot from a scenario file."""
from __future__ import annotations

import argparse
import os
import sys
import threading
import time

from . import _core, pipeline, report, scenario

EPILOG = """
commands:
  reproduce   the paper's planar example (docs/paper_example.md): plan q_f with (27), quartic trajectories over 0.6 s,
              2 s of RK4 simulation with the QP controller (26) at 200 Hz, then again with the baseline (24).
  run FILE    the same pipeline for the robot, stance, plane and task described in a TOML scenario file
              (see examples/paper.toml, examples/b1_z1_wall.toml and examples/anymal_ur5_wall.toml).
  campaign FILE --samples N
              random variants of the scenario (wall tilted up to 45 deg, force x0.25-2, stiffness x0.5-5, a slide
              up to 10 cm), each classed as rejected before running (statically infeasible, or no feasible
              timing), passed, or failed in closed loop; writes campaign.md and campaign.json.

--engine mujoco runs the closed loop in MuJoCo instead (the scene built from the model: point feet as small
frictional spheres, the plane as a spring-loaded frictionless plate), at the [mujoco] table's rate (1 kHz by
default), and checks the claims on MuJoCo's contact forces: plate force, foot slip, lift-off, |f_t|/N.

  sweep STUDY  a grid or random sample over a scenario's fields (legstiff/study.py), each cell run to its stage
              (planner, path check or simulation) on Dask: a LocalCluster, or --scheduler tcp://host:8786;
              results.csv streams as cells finish (--resume continues), then maps and report.md.

reproduce and run write figures (PNG), report.md and summary.json to --out, print one screen of pass/fail per
claim, and exit with 0 when every claim passes, 1 when a claim fails and 2 when the input is rejected, before
or inside the pipeline (the reason is printed on one line). campaign exits 0 when no accepted variant failed.
"""


class Progress:
    """A progress bar on stderr, shown only once a stage has run for more than a second."""

    def __init__(self, stream=sys.stderr, delay=1.0):
        self.stream, self.delay = stream, delay
        self.stage, self.start, self.shown = None, 0.0, False
        self.lock = threading.Lock()

    def __call__(self, stage, fraction):
        """fraction in [0, 1], or None while a stage runs without telling how far it is."""
        with self.lock:
            now = time.perf_counter()
            if stage != self.stage:
                if self.shown:
                    self.stream.write("\n")
                self.stage, self.start, self.shown = stage, now, False
            if now - self.start < self.delay:
                return
            width = 30
            if fraction is None:
                pos = int((now - self.start) * 10) % width
                bar = "." * pos + "#" + "." * (width - pos - 1)
                pct = "  ...  "
            else:
                filled = int(round(width * fraction))
                bar = "#" * filled + "." * (width - filled)
                pct = f"{100 * fraction:5.1f}% "
            self.stream.write(f"\r{stage:<24} [{bar}] {pct}{now - self.start:5.1f} s")
            self.stream.flush()
            self.shown = True

    def close(self):
        if self.shown:
            self.stream.write("\n")
            self.shown = False


def print_summary(r, out, stream=sys.stdout):
    width = max(len(c.name) for c in r.claims)
    stream.write(f"\nlegstiff {_core.__version__}: {r.scenario.name}\n")
    for c in r.claims:
        stream.write(f"  {'PASS' if c.passed else 'FAIL'}  {c.name:<{width}}  {c.value}\n")
    n_pass = sum(c.passed for c in r.claims)
    stream.write(f"\n{n_pass}/{len(r.claims)} claims pass. Figures, report.md and summary.json in {out}\n")


def execute(sc, out, quiet=False, engine="legstiff", video=False):
    prog = Progress() if not quiet else (lambda stage, fraction: None)
    if engine == "mujoco":
        try:
            from . import mujoco_run
        except ImportError as e:
            sys.stderr.write(f"legstiff: error: {e}\n")
            return 2
        runner, writer = mujoco_run.run, mujoco_run.write_report
    else:
        runner, writer = pipeline.run, report.write_report
    try:
        result = runner(sc, prog)
    except pipeline.Rejected as e:
        sys.stderr.write(f"legstiff: rejected before running ({e.stage}): {e.reason}\n")
        return 2
    finally:
        if not quiet:
            prog.close()
    writer(result, out)
    if video:
        from . import video as vid
        vid.write(result, out, sys.stderr)
    if not quiet:
        print_summary(result, out)
    return 0 if result.passed else 1


def run_campaign(args) -> int:
    import json

    from . import campaign

    try:
        sc = scenario.paper() if args.scenario == "paper" else scenario.load(args.scenario)
    except (scenario.ScenarioError, ValueError) as e:
        sys.stderr.write(f"legstiff: error: {e}\n")
        return 2
    if args.samples < 1:
        sys.stderr.write("legstiff: error: --samples must be >= 1\n")
        return 2
    out = args.out or os.path.join("legstiff-out", f"{sc.name}-campaign")
    os.makedirs(out, exist_ok=True)
    prog = Progress()
    try:
        rows = campaign.run(args.scenario, args.samples, args.seed, args.workers,
                            lambda f: prog("variants", f), args.engine,
                            {"foot_contact": args.foot_contact} if args.foot_contact else None, args.scheduler)
    finally:
        prog.close()
    text = campaign.table(rows)
    report.write_atomic(os.path.join(out, "campaign.json"), json.dumps(
        {"scenario": sc.name, "seed": args.seed, "samples": args.samples, "engine": args.engine, "variants": rows},
        indent=1))
    report.write_atomic(os.path.join(out, "campaign.md"),
                        f"# Campaign: {sc.name}, {args.samples} variants, seed {args.seed}\n\n{text}\n")
    sys.stdout.write(f"\nlegstiff campaign: {sc.name}, {args.samples} variants (seed {args.seed})\n\n{text}\n")
    bad = sum(r["class"] in ("failed_closed_loop", "error") for r in rows)
    return 0 if bad == 0 else 1


def _engine_options(p):
    p.add_argument("--engine", choices=["legstiff", "mujoco"], default="legstiff",
                   help="simulate in legstiff's own RK4 simulator (default) or closed-loop in MuJoCo "
                        "(pip install 'legstiff[mujoco]'); the scenario's [mujoco] table sets the latter")
    p.add_argument("--foot-contact", choices=["stiff", "default"], default=None,
                   help="MuJoCo foot contacts: 'stiff' (tens of um of sinking; legstiff.mujoco.FOOT_CONTACTS) "
                        "or MuJoCo's 'default' (soft, 0.5 to 2 mm); "
                        "overrides mujoco.foot_contact")
    p.add_argument("--video", action="store_true",
                   help="with --engine mujoco: render the run offscreen to run.mp4 (or run.gif), contact forces "
                        "drawn; skipped with a message where no OpenGL is available")


def run_sweep(args) -> int:
    from . import study as study_mod, sweep, sweep_report

    try:
        st = study_mod.load(args.study)
    except (scenario.ScenarioError, ValueError) as e:
        sys.stderr.write(f"legstiff: error: {e}\n")
        return 2
    out = args.out or os.path.join("legstiff-out", f"{st.name}-sweep")
    prog = Progress()
    t0 = time.perf_counter()
    try:
        rows = sweep.run(st, out, workers=args.workers, scheduler=args.scheduler, resume=args.resume,
                         serial=args.serial, progress=prog)
    except ValueError as e:
        prog.close()
        sys.stderr.write(f"legstiff: error: {e}\n")
        return 2
    finally:
        prog.close()
    wall = time.perf_counter() - t0
    cell_s = [r["wall_s"] for r in rows if r.get("wall_s")]
    timing = {"wall_s": wall, "cells_per_s": len(rows) / wall if wall > 0 else 0.0,
              "cell_s_mean": float(sum(cell_s) / len(cell_s)) if cell_s else 0.0}
    if args.estimate and cell_s:
        # A larger cluster, estimated from this run: the cells' measured times and Dask's cost per task here.
        overhead = sweep.task_overhead()
        t_est = sweep.makespan(cell_s, args.estimate, overhead)
        timing.update({"dask_overhead_per_task_s": overhead, f"estimated_wall_s_at_{args.estimate}_workers": t_est,
                       "overhead_fraction": overhead / timing["cell_s_mean"]})
    sweep_report.write(st, rows, out, timing)
    counts = {c: sum(r["class"] == c for r in rows) for c in sweep_report.CLASS_ORDER}
    sys.stdout.write(f"\nlegstiff sweep: {st.name}, {len(rows)}/{len(st.cells)} cells in {wall:.1f} s: "
                     + ", ".join(f"{c} {n}" for c, n in counts.items() if n) + f". Maps and report.md in {out}\n")
    return 0 if counts["error"] == 0 else 1


def main(argv=None):
    p = argparse.ArgumentParser(prog="legstiff", description="Whole-body stiffness control of legged manipulators.",
                                epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"legstiff {_core.__version__}")
    sub = p.add_subparsers(dest="command", metavar="{reproduce,run,campaign,sweep}")
    rp = sub.add_parser("reproduce", help="reproduce the paper's planar example, figures 5-11",
                        description="Reproduce the paper's planar example exactly as docs/paper_example.md specifies it.")
    rp.add_argument("--out", default="legstiff-out", help="output folder (default: %(default)s)")
    rp.add_argument("--quiet", action="store_true", help="no progress bar and no summary screen")
    _engine_options(rp)
    rr = sub.add_parser("run", help="run the pipeline on a scenario TOML file",
                        description="Run plan, simulation and claims for the scenario in FILE.")
    rr.add_argument("scenario", metavar="FILE", help="scenario TOML file; paths inside are relative to it")
    rr.add_argument("--out", default=None, help="output folder (default: legstiff-out/<scenario name>)")
    rr.add_argument("--quiet", action="store_true", help="no progress bar and no summary screen")
    _engine_options(rr)
    rc_ = sub.add_parser("campaign", help="random variants of a scenario, classed",
                         description="Run random variants of the scenario in FILE ('paper' for the paper's).")
    rc_.add_argument("scenario", metavar="FILE", help="scenario TOML file, or 'paper'")
    rc_.add_argument("--samples", type=int, default=100, help="number of variants (default: %(default)s)")
    rc_.add_argument("--seed", type=int, default=0, help="variants are drawn from (seed, index) (default: 0)")
    rc_.add_argument("--workers", type=int, default=None,
                     help="Dask LocalCluster processes (default: the machine's cores; 1: in this process)")
    rc_.add_argument("--scheduler", default=None, metavar="tcp://HOST:8786", help="join a running Dask cluster")
    rc_.add_argument("--out", default=None, help="output folder (default: legstiff-out/<scenario>-campaign)")
    rc_.add_argument("--engine", choices=["legstiff", "mujoco"], default="legstiff",
                     help="closed loop in legstiff's simulator (default) or in MuJoCo")
    rc_.add_argument("--foot-contact", choices=["stiff", "default"], default=None,
                     help="with --engine mujoco: the foot contacts (see run --help)")
    sw = sub.add_parser("sweep", help="a study: a grid or random sample over a scenario's fields, on Dask",
                        description="Run every cell of the study in STUDY (legstiff/study.py documents the file) "
                                    "on Dask, stream results to results.csv, then draw maps and report.md.")
    sw.add_argument("study", metavar="STUDY", help="study TOML file")
    sw.add_argument("--out", default=None, help="output folder (default: legstiff-out/<study>-sweep)")
    sw.add_argument("--workers", type=int, default=None, help="LocalCluster processes (default: the cores)")
    sw.add_argument("--scheduler", default=None, metavar="tcp://HOST:8786",
                    help="join a running Dask cluster instead of starting a LocalCluster")
    sw.add_argument("--resume", action="store_true", help="run only the cells not yet in results.csv")
    sw.add_argument("--serial", action="store_true", help="no Dask: every cell in this process, in order")
    sw.add_argument("--estimate", type=int, default=None, metavar="W",
                    help="also estimate the wall time on W workers, from the measured cell times and Dask's "
                         "measured scheduling cost per task")
    args = p.parse_args(argv)
    if args.command is None:
        p.print_help()
        return 2
    try:
        return _dispatch(args)
    except KeyboardInterrupt:
        # Outputs are written whole or not at all (write_atomic): what was written so far stays readable.
        sys.stderr.write("legstiff: interrupted\n")
        return 130


def _dispatch(args):
    if args.command == "campaign":
        return run_campaign(args)
    if args.command == "sweep":
        return run_sweep(args)
    try:
        if args.command == "reproduce":
            sc, out = scenario.paper(), args.out
        else:
            sc = scenario.load(args.scenario)
            out = args.out or os.path.join("legstiff-out", sc.name)
    except (scenario.ScenarioError, ValueError) as e:
        sys.stderr.write(f"legstiff: error: {e}\n")
        return 2
    if args.foot_contact:
        sc.mujoco["foot_contact"] = args.foot_contact
    if args.video and args.engine != "mujoco":
        sys.stderr.write("legstiff: error: --video needs --engine mujoco\n")
        return 2
    return execute(sc, out, args.quiet, args.engine, args.video)


if __name__ == "__main__":
    sys.exit(main())
