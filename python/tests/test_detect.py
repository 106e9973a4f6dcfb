"""`rcvgrasp.detect` gives what `rcvgrasp detect` gives, from a Cloud, arrays or an open3d-like
object, and `Grasps` exposes it in every promised form."""

import json
import threading
import time

import numpy as np
import pytest

import rcvgrasp
from conftest import DEMO


def without_timings(doc):
    doc = json.loads(json.dumps(doc))
    doc["stats"].pop("timings_ms")
    return doc


@pytest.mark.parametrize(
    "flags,kwargs",
    [
        ([], {}),
        (["--seed", "3", "--samples", "100", "--gripper", "franka", "--top", "5"],
         {"seed": 3, "samples": 100, "gripper": "franka", "top": 5}),
    ],
)
def test_equals_the_cli(cli, tmp_path, flags, kwargs):
    out, group = tmp_path / "g.json", tmp_path / "g.npy"
    cli("detect", DEMO, "--out", out, "--graspgroup", group, *flags)
    expected = json.loads(out.read_text())
    # The demo is a mesh: `--seed` also seeds its surface sampling.
    got = rcvgrasp.detect(rcvgrasp.load(DEMO, seed=kwargs.get("seed", 0)), **kwargs)
    assert len(got) > 0
    assert without_timings(json.loads(got.to_json())) == without_timings(expected)
    np.testing.assert_array_equal(got.to_graspgroup(), np.load(group))
    assert set(got.stats["timings_ms"]) == set(expected["stats"]["timings_ms"])


def test_arrays_and_open3d_like_objects_give_the_same_grasps(demo):
    from_cloud = rcvgrasp.detect(demo)
    from_arrays = rcvgrasp.detect(demo.points.astype(np.float64), demo.normals)

    class PointCloudLike:  # duck-types open3d.geometry.PointCloud
        def __init__(self, points, normals):
            self.points, self.normals = points, normals

        def has_normals(self):
            return True

    from_o3d = rcvgrasp.detect(PointCloudLike(list(demo.points), list(demo.normals)))
    for g in (from_arrays, from_o3d):
        np.testing.assert_array_equal(g.poses, from_cloud.poses)
        np.testing.assert_array_equal(g.scores, from_cloud.scores)
    assert json.loads(from_arrays.to_json())["inputs"] == ["<array>"]


def test_graspgroup_round_trip(demo):
    g = rcvgrasp.detect(demo, top=4)
    rows = g.to_graspgroup()
    assert rows.shape == (len(g), 17) and rows.dtype == np.float32
    np.testing.assert_array_equal(rows[:, 0], g.scores)
    np.testing.assert_array_equal(rows[:, 1], g.widths)
    assert np.all(rows[:, 2] == rcvgrasp.Gripper.preset("piper").finger_width_m)
    np.testing.assert_array_equal(rows[:, 4:13].reshape(-1, 3, 3), g.poses[:, :3, :3])
    np.testing.assert_array_equal(rows[:, 13:16], g.poses[:, :3, 3])
    assert np.all(rows[:, 16] == -1)
    # The poses are rigid: orthonormal rotations, the approach as their first column.
    r = g.poses[:, :3, :3]
    np.testing.assert_allclose(r @ r.transpose(0, 2, 1), np.broadcast_to(np.eye(3), r.shape),
                               atol=1e-5)
    np.testing.assert_allclose(r[:, :, 0], g.approach, atol=1e-6)
    assert g.contacts.shape == (len(g), 2, 3)
    assert np.all(np.diff(g.scores) <= 0), "best first"


def test_ranking_by_score_alone_reports_the_network_probability(demo):
    g = rcvgrasp.detect(demo, ranking="score")
    assert len(g) == 10 and np.all(np.diff(g.scores) <= 0), "best first"
    assert np.all(g.scores > 0.5), "above the threshold: the scorer's probability itself"


def test_indexing(demo):
    g = rcvgrasp.detect(demo, top=5)
    assert len(g) == 5
    first = g[0]
    assert first["score"] == g.scores[0]
    np.testing.assert_array_equal(first["pose"], g.poses[0])
    np.testing.assert_array_equal(g[-1]["pose"], g.poses[4])
    part = g[1:3]
    assert isinstance(part, rcvgrasp.Grasps) and len(part) == 2
    np.testing.assert_array_equal(part.to_graspgroup(), g.to_graspgroup()[1:3])
    assert len(json.loads(part.to_json())["grasps"]) == 2
    assert len(g[g.scores > g.scores[2]]) == 2
    with pytest.raises(IndexError):
        g[5]


def test_the_gil_is_released(demo):
    """Python keeps running beside a detection: no gap near a detection's length."""
    done, gaps = threading.Event(), []
    t = threading.Thread(target=lambda: (rcvgrasp.detect(demo), done.set()))
    start = time.perf_counter()
    t.start()
    last = time.perf_counter()
    while not done.is_set():
        time.sleep(0.001)
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
    t.join()
    took = time.perf_counter() - start
    assert took > 0.1, "detection too quick to tell"
    assert max(gaps) < took / 2, (max(gaps), took)


def test_grippers():
    assert rcvgrasp.PRESETS == ("piper", "franka", "robotiq-2f85")
    from conftest import ROOT

    assert rcvgrasp.Gripper.load(ROOT / "grippers" / "franka.toml") == rcvgrasp.Gripper.preset(
        "franka")
    piper = rcvgrasp.Gripper.preset("piper")
    keys = ["min_opening_m", "max_opening_m", "finger_width_m", "finger_thickness_m",
            "finger_depth_m", "palm_depth_m", "palm_width_m"]
    custom = {k: getattr(piper, k) for k in keys}
    custom["max_opening_m"] = 0.06
    g = rcvgrasp.detect(rcvgrasp.load(DEMO), gripper=custom, top=3)
    assert np.all(g.widths <= 0.06 + 1e-6)
    assert json.loads(g.to_json())["gripper"]["max_opening_m"] == pytest.approx(0.06)
