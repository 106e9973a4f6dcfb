"""`rcvgrasp.detect(mask=…)` gives what `rcvgrasp detect --mask` gives: contacts on the masked
object only, the rest of the view an obstacle."""

import json
import struct
import zlib

import numpy as np
import pytest

import rcvgrasp

W, H = 160, 120
K = np.array([[200.0, 0.0, 80.0], [0.0, 200.0, 60.0], [0.0, 0.0, 1.0]])


def without_timings(doc):
    doc = json.loads(json.dumps(doc))
    doc["stats"].pop("timings_ms")
    return doc


def write_png(path, labels):
    """An 8-bit greyscale PNG (the CLI's mask format), without an imaging library."""
    raw = b"".join(b"\x00" + row.astype(np.uint8).tobytes() for row in labels)

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", labels.shape[1], labels.shape[0], 8, 0, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw))
                     + chunk(b"IEND", b""))


@pytest.fixture
def scene(tmp_path):
    """A camera 0.6 m above a table with two 45 × 180 mm boxes, 40 and 50 mm tall; the mask
    labels the right one (which gets no grasp without it)."""
    v, u = np.mgrid[0:H, 0:W]
    depth = np.full((H, W), 0.6, np.float32)
    depth[(u >= 40) & (u < 55) & (v >= 30) & (v < 90)] = 0.55
    depth[(u >= 90) & (u < 105) & (v >= 30) & (v < 90)] = 0.56
    mask = ((u >= 88) & (u < 107) & (v >= 28) & (v < 92)).astype(np.uint8) * 7
    np.save(tmp_path / "depth.npy", depth)
    np.savetxt(tmp_path / "K.txt", K)
    write_png(tmp_path / "mask.png", mask)
    return tmp_path, mask


def test_equals_the_cli_and_grasps_only_the_masked_box(cli, scene):
    d, mask = scene
    out = d / "g.json"
    cli("detect", d / "depth.npy", "--intrinsics", d / "K.txt", "--remove-plane-mm", "5",
        "--mask", d / "mask.png", "--out", out)
    expected = json.loads(out.read_text())
    cloud = rcvgrasp.load(d / "depth.npy", intrinsics=d / "K.txt")
    got = rcvgrasp.detect(cloud, remove_plane_mm=5, mask=mask, intrinsics=d / "K.txt")
    assert len(got) > 0
    assert without_timings(json.loads(got.to_json())) == without_timings(expected)
    from_matrix = rcvgrasp.detect(cloud, remove_plane_mm=5, mask=mask, intrinsics=K)
    np.testing.assert_array_equal(from_matrix.poses, got.poses)
    # The right box is at x > 0 in the camera frame; without the mask every grasp is on the left.
    assert (got.poses[:, 0, 3] > 0.02).all(), got.poses[:, 0, 3]
    plain = rcvgrasp.detect(cloud, remove_plane_mm=5)
    assert (plain.poses[:, 0, 3] < -0.02).all(), plain.poses[:, 0, 3]
    labels = [c.get("mask_label") for c in expected["single_view"]["clusters"]]
    assert labels == [7, 0], labels


def test_bad_masks_are_refused(scene):
    d, mask = scene
    cloud = rcvgrasp.load(d / "depth.npy", intrinsics=d / "K.txt")
    cases = [
        (dict(mask=mask), "needs intrinsics"),
        (dict(mask=mask.astype(np.float32), intrinsics=K), "integer or bool"),
        (dict(mask=mask[0], intrinsics=K), "shape (H, W)"),
        (dict(mask=np.zeros_like(mask), intrinsics=K), "no object pixel"),
        (dict(mask=mask, intrinsics=K[:2]), "3×3"),
        (dict(intrinsics=K), "give mask= too"),
        (dict(mask=mask, intrinsics=K, extrinsic=np.eye(4) * 2), "extrinsic"),
    ]
    for kwargs, message in cases:
        with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
            rcvgrasp.detect(cloud, **kwargs)
