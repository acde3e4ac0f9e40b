"""legstiff campaign: variants are deterministic, within the stated ranges, and each lands in exactly one class."""
import math
import os

import numpy as np

from legstiff import campaign, cli, scenario

EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples")
B1 = os.path.join(EXAMPLES, "b1_z1_wall.toml")


def test_variants_are_deterministic_and_in_range():
    sc = scenario.load(B1)
    n0 = np.asarray(sc.plane_normal) / np.linalg.norm(sc.plane_normal)
    for i in range(50):
        v, p = campaign.variant(sc, 3, i)
        w, q = campaign.variant(sc, 3, i)
        assert p == q and np.array_equal(v.plane_normal, w.plane_normal)
        n = np.asarray(v.plane_normal)
        assert abs(np.linalg.norm(n) - 1) < 1e-12
        assert math.degrees(math.acos(np.clip(n @ n0, -1, 1))) <= 45 + 1e-9
        assert abs(v.slide @ n) < 1e-12 and np.linalg.norm(v.slide) <= 0.1 + 1e-12  # in the new plane
        assert 0.25 * sc.press_force <= v.press_force <= 2 * sc.press_force + 1e-9
        assert 0.5 * sc.stiffness <= v.stiffness <= 5 * sc.stiffness
    assert campaign.variant(sc, 3, 0)[1] != campaign.variant(sc, 4, 0)[1]


def test_campaign_classes_every_variant(tmp_path):
    rc = cli.main(["campaign", B1, "--samples", "4", "--workers", "2", "--out", str(tmp_path)])
    import json
    rows = json.load(open(tmp_path / "campaign.json"))["variants"]
    assert [r["index"] for r in rows] == [0, 1, 2, 3]
    assert all(r["class"] in campaign.CLASSES for r in rows)
    bad = [r for r in rows if r["class"] in ("failed_closed_loop", "error")]
    assert rc == (1 if bad else 0)
    assert not bad, bad
    for r in rows:
        if r["class"] == "passed":
            assert r["plane_force_max_N"] <= 1.05 * r["force_N"]
    assert "| passed |" in open(tmp_path / "campaign.md").read()


def test_paper_campaign_variants_stay_planar():
    sc = scenario.paper()
    v, p = campaign.variant(sc, 0, 5)
    assert abs(v.plane_normal[2]) < 1e-12 and abs(v.slide[2]) < 1e-12 and abs(p["normal"][2]) < 1e-12
    assert abs(v.slide @ v.plane_normal) < 1e-12  # the slide lies in the tilted plane
    v.build()  # the pipeline's first step takes it


def test_campaign_on_a_dask_cluster_equals_the_serial_run():
    strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]  # noqa: E731
    serial = campaign.run("paper", 4, seed=1, workers=1)
    dask = campaign.run("paper", 4, seed=1, workers=2)
    assert strip(serial) == strip(dask)
    assert len(serial) == 4
    # Equal rows are only worth something if the variants ran: none may be a pipeline error.
    assert not [r["reason"] for r in serial if r["class"] == "error"]
