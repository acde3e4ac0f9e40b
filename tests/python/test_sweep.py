"""Sweeps on Dask: the same cells give the same rows serially and on a 2-worker LocalCluster, a worker killed
mid-sweep loses and duplicates nothing, an interrupted sweep resumes, and a failing cell is retried once."""
import csv
import os

import pytest

pytest.importorskip("distributed")

from legstiff import study as study_mod  # noqa: E402
from legstiff import sweep  # noqa: E402
from legstiff.scenario import ScenarioError  # noqa: E402

EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples")


def write_study(tmp_path, body, name="s.toml"):
    path = tmp_path / name
    path.write_text(f'[study]\nscenario = "{os.path.join(EXAMPLES, "paper.toml")}"\n' + body)
    return str(path)


GRID = 'stage = "path_check"\n[grid]\n"task.press_force" = {from = 4, to = 12, steps = 4}\n' \
       '"limits.friction_ratio" = {values = [0.15, 0.2, 0.3]}\n'


def rows_of(out):
    with open(os.path.join(out, "results.csv")) as fh:
        rows = list(csv.DictReader(fh))
    return {int(r["index"]): {k: v for k, v in r.items() if k != "wall_s"} for r in rows}, len(rows)


def test_local_cluster_gives_the_serial_rows(tmp_path):
    st = study_mod.load(write_study(tmp_path, GRID))
    assert len(st.cells) == 12
    sweep.run(st, str(tmp_path / "serial"), serial=True)
    sweep.run(st, str(tmp_path / "dask"), workers=2)
    serial, n1 = rows_of(str(tmp_path / "serial"))
    dask, n2 = rows_of(str(tmp_path / "dask"))
    assert n1 == n2 == 12 and serial == dask
    # The grid reaches more than one class, so that the comparison covers more than one path of a cell.
    assert len({r["class"] for r in serial.values()}) >= 2


def test_a_worker_killed_mid_sweep_loses_and_duplicates_no_cell(tmp_path):
    from dask.distributed import Client, LocalCluster

    st = study_mod.load(write_study(tmp_path, GRID))
    killed = []
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as admin:
        def kill_one(row):
            if killed:
                return
            victim = sorted(admin.scheduler_info()["workers"])[0]
            try:
                admin.run(lambda: os._exit(1), workers=[victim])
            except Exception:  # noqa: BLE001 -- the worker dies before it can answer
                pass
            killed.append((victim, len(st.cells) - 1))  # cells left when it died

        sweep.run(st, str(tmp_path / "out"), scheduler=cluster.scheduler_address, on_row=kill_one)
    assert killed and killed[0][1] > 0, "the worker must die while cells remain"
    got, n = rows_of(str(tmp_path / "out"))
    assert n == len(st.cells) and sorted(got) == list(range(len(st.cells)))
    sweep.run(st, str(tmp_path / "serial"), serial=True)
    serial = rows_of(str(tmp_path / "serial"))[0]
    assert got == serial, {i: (got[i], serial[i]) for i in got if got[i] != serial[i]}


def test_interrupted_sweep_resumes_where_it_stopped(tmp_path):
    st = study_mod.load(write_study(tmp_path, GRID))
    out = str(tmp_path / "out")

    def stop_after_five(row, seen=[]):
        seen.append(row)
        if len(seen) == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep.run(st, out, serial=True, on_row=stop_after_five)
    assert rows_of(out)[1] == 5
    ran = []
    sweep.run(st, out, serial=True, resume=True, on_row=ran.append)
    assert len(ran) == 7
    got, n = rows_of(out)
    assert n == 12 and sorted(got) == list(range(12))


def test_a_failing_cell_is_retried_once_then_recorded(tmp_path, monkeypatch):
    st = study_mod.load(write_study(tmp_path, GRID))
    real, calls = sweep.run_cell, {}

    def flaky(p):
        calls[p["index"]] = calls.get(p["index"], 0) + 1
        if p["index"] == 2 and calls[2] == 1:
            raise RuntimeError("transient")
        if p["index"] == 3:
            raise RuntimeError("always")
        return real(p)

    monkeypatch.setattr(sweep, "run_cell", flaky)
    rows = sweep.run(st, str(tmp_path / "out"), serial=True)
    assert calls[2] == 2 and rows[2]["class"] != "error"
    assert calls[3] == 2 and rows[3]["class"] == "error" and "always" in rows[3]["message"]
    assert len(rows) == 12


def test_report_and_maps_are_written(tmp_path):
    from legstiff import cli

    rc = cli.main(["sweep", write_study(tmp_path, GRID), "--serial", "--out", str(tmp_path / "o")])
    assert rc == 0
    for f in ["results.csv", "results.parquet", "report.md", "summary.json",
              "map_task_press_force__limits_friction_ratio.png"]:
        assert (tmp_path / "o" / f).exists(), f


@pytest.mark.parametrize("body, field", [
    ('[grid]\n"task.press_force" = {from = 1, to = 2}\n', "grid.task.press_force"),
    ('[grid]\n"limits.friction_ratio" = {values = [-1.0]}\n', "limits.friction_ratio"),
    ('stage = "everything"\n[grid]\n"task.press_force" = {values = [5.0]}\n', "study.stage"),
    ('[grid]\n"robot.q0[99]" = {values = [0.1]}\n', "robot.q0[99]"),
])
def test_bad_study_files_name_the_field(tmp_path, body, field):
    with pytest.raises(ScenarioError, match=field.replace("[", r"\[").replace("]", r"\]")):
        study_mod.load(write_study(tmp_path, body))


def test_a_grid_over_one_joint_of_a_q0_table(tmp_path):
    """robot.q0.<joint> sweeps one joint of a q0 given by name; robot.q0[i] on it is refused, naming the form."""
    from legstiff import scenario

    base = os.path.join(EXAMPLES, "hyq_panda_wall.toml")
    path = tmp_path / "q.toml"
    path.write_text(f'[study]\nscenario = "{base}"\nstage = "path_check"\n'
                    '[grid]\n"robot.q0.panda_joint1" = {values = [-0.1, 0.2]}\n')
    st = study_mod.load(str(path))
    assert len(st.cells) == 2
    joint = next(b for b in scenario.load(base).model.bodies if b.joint_name == "panda_joint1")
    for cell, want in zip(st.cells, [-0.1, 0.2]):
        doc = study_mod.apply(st.base, cell, {a.field: a for a in st.axes}, str(path))
        assert scenario.from_dict(doc, source="cell").q0[joint.idx_q] == want
    path.write_text(f'[study]\nscenario = "{base}"\n[grid]\n"robot.q0[3]" = {{values = [0.1]}}\n')
    with pytest.raises(ScenarioError, match=r"robot\.q0\[3\]: the base scenario gives robot\.q0 as a table: "
                                            r"sweep robot\.q0\.<joint>"):
        study_mod.load(str(path))


def test_makespan_schedules_longest_first_with_the_overhead():
    # 4 cells on 2 workers: {5, 1} and {3, 2} + 0.5 overhead each: 7.0 on the busier worker.
    assert sweep.makespan([1.0, 2.0, 3.0, 5.0], 2, 0.5) == pytest.approx(7.0)
    assert sweep.makespan([1.0] * 64, 64, 0.01) == pytest.approx(1.01)
