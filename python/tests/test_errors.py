"""Every bad array, option and file is a Python exception with the library's message."""

import numpy as np
import pytest

import rcvgrasp
from conftest import DEMO


def box(n=2000):
    return np.random.default_rng(0).uniform(-0.05, 0.05, (n, 3))


@pytest.mark.parametrize(
    "points,message",
    [
        (np.zeros((10, 2)), r"shape \(N, 3\)"),
        (np.zeros(30), r"shape \(N, 3\)"),
        (np.zeros((2, 3, 3)), r"shape \(N, 3\)"),
        (np.zeros((10, 3), np.int64), "float32 or float64"),
        (np.array([["a", "b", "c"]]), "float32 or float64"),
        (np.zeros((0, 3)), "empty"),
        (np.vstack([box(), [[np.nan, 0, 0]]]), "point 2000 has a non-finite"),
        (np.vstack([box(), [[0, np.inf, 0]]]).astype(np.float32), "point 2000 has a non-finite"),
        (np.full((5, 3), 1e300), "point 0 has a non-finite"),  # beyond float32
    ],
)
def test_bad_points(points, message):
    with pytest.raises(ValueError, match=message):
        rcvgrasp.detect(points)


def test_bad_normals_and_viewpoints():
    p = box()
    with pytest.raises(ValueError, match="1999 rows for 2000 points"):
        rcvgrasp.detect(p, np.ones((1999, 3)))
    n = np.ones((2000, 3))
    n[7] = np.nan
    with pytest.raises(ValueError, match="normal 7 has a non-finite"):
        rcvgrasp.detect(p, n)
    n[7] = 0
    with pytest.raises(ValueError, match="normal 7 is zero"):
        rcvgrasp.detect(p, n)
    with pytest.raises(ValueError, match="viewpoint must have shape"):
        rcvgrasp.detect(p, viewpoint=[0, 0])
    with pytest.raises(ValueError, match="viewpoint 0 has a non-finite"):
        rcvgrasp.detect(p, viewpoint=[0, np.nan, 0])


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"samples": 1}, "samples must be in 2..=2000"),
        ({"top": 0}, "top must be in 1..=1000"),
        ({"threshold": 2.0}, r"threshold must be in \[0, 1\]"),
        ({"voxel_mm": -1.0}, "voxel_mm"),
        ({"crop": [0, 0, 0, 1, 1]}, "crop needs 6 numbers"),
        ({"crop": [1, 0, 0, 0, 1, 1]}, "crop needs x0<x1"),
        ({"support_plane": [0, 0, 1]}, "support_plane needs 4 numbers"),
        ({"support_plane": [0, 0, 0, 1]}, "non-zero normal"),
        ({"up": [0, 0]}, "up needs 3 numbers"),
        ({"up": [0, 0, 0]}, "non-zero direction"),
        ({"pairing": "any"}, "unknown pairing `any`"),
        ({"ranking": "best"}, "unknown ranking `best`"),
        ({"sampling": "grid"}, "unknown sampling"),
        ({"patch_mode": "big"}, "unknown patch_mode"),
        ({"scorer": "oracle"}, "unknown scorer"),
        ({"model": "gpt"}, "unknown model"),
        ({"gripper": {"max_opening_m": 2.0}}, None),  # missing keys: TypeError below
    ],
)
def test_bad_options(kwargs, message):
    if message is None:
        with pytest.raises(TypeError):
            rcvgrasp.detect(box(), **kwargs)
        return
    with pytest.raises(ValueError, match=message):
        rcvgrasp.detect(box(), **kwargs)


def test_bad_grippers(tmp_path):
    piper = rcvgrasp.Gripper.preset("piper")
    with pytest.raises(ValueError, match="min_opening_m"):
        rcvgrasp.Gripper(name="x", min_opening_m=0.1, max_opening_m=0.05,
                         finger_width_m=0.02, finger_thickness_m=0.01, finger_depth_m=0.04,
                         palm_depth_m=0.03, palm_width_m=0.1)
    with pytest.raises(ValueError, match="unknown gripper preset `nope`"):
        rcvgrasp.Gripper.preset("nope")
    with pytest.raises(OSError, match="not a gripper preset"):
        rcvgrasp.detect(box(), gripper="nope")
    bad = tmp_path / "g.toml"
    bad.write_text("name = 3\n")
    with pytest.raises(OSError, match="bad gripper file"):
        rcvgrasp.detect(box(), gripper=bad)
    assert piper.max_opening_m == pytest.approx(0.08)


def test_too_little_surface_is_a_value_error():
    with pytest.raises(ValueError, match="points are left after preprocessing"):
        rcvgrasp.detect(box(20))


def test_load_errors(tmp_path):
    with pytest.raises(OSError, match="missing.ply"):
        rcvgrasp.load(tmp_path / "missing.ply")
    cut = tmp_path / "cut.ply"
    cut.write_bytes(DEMO.read_bytes()[:5000])
    with pytest.raises(OSError, match="cut.ply"):
        rcvgrasp.load(cut)
    with pytest.raises(ValueError, match="unknown units"):
        rcvgrasp.load(DEMO, units="inch")
    with pytest.raises(ValueError, match="mesh_samples"):
        rcvgrasp.load(DEMO, mesh_samples=10)


def test_load_formats(tmp_path):
    """The formats the CLI reads, through the same loaders: a `.npy` and a `.pcd` cloud."""
    pts = box(3000).astype(np.float32)
    np.save(tmp_path / "c.npy", pts)
    c = rcvgrasp.load(tmp_path / "c.npy", units="m")
    np.testing.assert_array_equal(c.points, pts)
    assert c.normals is None and c.viewpoints.shape == (0, 3)
    header = ("VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
              f"WIDTH {len(pts)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(pts)}\n"
              "DATA ascii\n")
    body = "".join(f"{x} {y} {z}\n" for x, y, z in pts.tolist())
    (tmp_path / "c.pcd").write_text(header + body)
    np.testing.assert_allclose(rcvgrasp.load(tmp_path / "c.pcd", units="m").points, pts,
                               rtol=1e-6)
    np.save(tmp_path / "mm.npy", pts * 1000)
    with pytest.warns(UserWarning, match="assuming millimetres"):
        mm = rcvgrasp.load(tmp_path / "mm.npy")
    np.testing.assert_allclose(mm.points, pts, rtol=1e-5)
