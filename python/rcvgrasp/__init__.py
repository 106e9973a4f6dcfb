"""rcvgrasp: zero-shot parallel-jaw grasps from local surface patches, numpy in, grasps out.

The detection runs in Rust (the same library call as ``rcvgrasp detect``), with the trained
weights built in and the GIL released, so several Python threads can detect at once.

>>> import rcvgrasp
>>> cloud = rcvgrasp.load("assets/demo/006_mustard_bottle.ply")
>>> grasps = rcvgrasp.detect(cloud, gripper="piper")
>>> grasps.poses[0]  # the best grasp, a 4x4 pose in the cloud's frame
"""

from __future__ import annotations

import os
import warnings
from typing import Any, Dict, Optional, Sequence, Union

import numpy as np

from . import _native
from ._grasps import Grasps
from ._native import Gripper

__all__ = ["Cloud", "Grasps", "Gripper", "detect", "load", "PRESETS"]

#: The built-in gripper presets.
PRESETS = tuple(Gripper.presets())


class Cloud:
    """A point cloud in metres: ``points (N,3)``, ``normals (N,3)`` or ``None`` and the sensor
    origins ``viewpoints (V,3)`` (normals are oriented toward the nearest one)."""

    def __init__(self, points: np.ndarray, normals: Optional[np.ndarray] = None,
                 viewpoints: Optional[np.ndarray] = None, source: Optional[str] = None) -> None:
        self.points = points
        self.normals = normals
        self.viewpoints = np.zeros((0, 3), np.float32) if viewpoints is None else viewpoints
        #: The file it was loaded from (the JSON's ``inputs``), or ``None``.
        self.source = source

    def __len__(self) -> int:
        return len(self.points)

    def __repr__(self) -> str:
        return (f"Cloud({len(self.points)} points, normals={self.normals is not None}, "
                f"{len(self.viewpoints)} viewpoints)")


def _rows(bytes_: bytes) -> np.ndarray:
    return np.frombuffer(bytes_, dtype=np.float32).reshape(-1, 3).copy()


def load(path: Union[str, os.PathLike], *, units: str = "auto", mesh_samples: int = 100_000,
         seed: int = 0, intrinsics: Union[str, os.PathLike, None] = None,
         extrinsic: Union[str, os.PathLike, None] = None) -> Cloud:
    """Loads a cloud, mesh or depth image as ``rcvgrasp detect PATH`` does.

    Formats: ``.ply .pcd .obj .stl .npy`` (meshes are surface-sampled with ``mesh_samples``
    points, seeded); with ``intrinsics`` (3x3 text or ``.intr``), ``.png`` 16-bit depth in mm
    and ``.npy`` H x W depth in metres. ``units`` is ``"m"``, ``"mm"`` or ``"auto"`` (mm when the
    bounding box is more than 5 units across, with a warning). ``extrinsic``: a 4x4
    sensor-to-target text file. Raises ``OSError`` for a missing, unreadable or malformed file.
    """
    points, normals, viewpoints, notes = _native.load(
        os.fspath(path), units, mesh_samples, seed,
        None if intrinsics is None else os.fspath(intrinsics),
        None if extrinsic is None else os.fspath(extrinsic))
    for note in notes:
        warnings.warn(note, stacklevel=2)
    return Cloud(_rows(points), None if normals is None else _rows(normals), _rows(viewpoints),
                 os.fspath(path))


def _array(name: str, a: Any, rows: Optional[int] = None) -> bytes:
    """``a`` as float32 bytes after checking it is a float32/float64 ``(N,3)`` array."""
    if not isinstance(a, np.ndarray):
        a = np.asarray(a)  # an open3d Vector3dVector or nested lists
    if a.dtype not in (np.float32, np.float64):
        raise ValueError(f"{name} must be a float32 or float64 array, got dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {a.shape}")
    if rows is not None and a.shape[0] != rows:
        raise ValueError(f"{name} has {a.shape[0]} rows for {rows} points")
    with np.errstate(over="ignore"):  # beyond float32 becomes inf, refused with its row
        return np.ascontiguousarray(a, dtype=np.float32).tobytes()


def _cloud_parts(points: Any, normals: Any):
    """Arrays from an array, a :class:`Cloud` or anything with ``.points``/``.normals`` (such
    as an ``open3d.geometry.PointCloud``, read without importing open3d)."""
    viewpoints, name = None, None
    if hasattr(points, "points") and not isinstance(points, np.ndarray):
        source = points
        name = getattr(source, "source", None)
        points = np.asarray(source.points)
        if normals is None:
            has = getattr(source, "has_normals", None)
            n = getattr(source, "normals", None)
            if n is not None and (has() if callable(has) else True):
                n = np.asarray(n)
                normals = n if len(n) else None
        vp = getattr(source, "viewpoints", None)
        if vp is not None and len(vp):
            viewpoints = np.asarray(vp)
    return points, normals, viewpoints, name


def _gripper(g: Union[str, os.PathLike, Dict[str, Any], Gripper]) -> Gripper:
    if isinstance(g, Gripper):
        return g
    if isinstance(g, dict):
        return Gripper(**{"name": "custom", **g})
    if isinstance(g, str) and g in PRESETS:
        return Gripper.preset(g)
    if isinstance(g, (str, os.PathLike)):
        return Gripper.load(os.fspath(g))
    raise TypeError(f"gripper must be a preset name, a TOML path, a dict or a Gripper, got {g!r}")


def detect(points: Any, normals: Optional[np.ndarray] = None,
           viewpoint: Optional[Union[np.ndarray, Sequence[float]]] = None, *,
           gripper: Union[str, os.PathLike, Dict[str, Any], Gripper] = "piper",
           samples: int = 200, scorer: str = "model", model: str = "mechanics",
           weights: Union[str, os.PathLike, None] = None, seed: int = 0,
           threshold: float = 0.5, top: int = 10, pairing: str = "both",
           ranking: str = "friction-margin", sampling: str = "fps",
           patch_mode: str = "extent", all_pairs: bool = False,
           voxel_mm: float = 1.0, keep_outliers: bool = False,
           crop: Optional[Sequence[float]] = None, remove_plane_mm: Optional[float] = None,
           support_plane: Optional[Sequence[float]] = None,
           up: Optional[Sequence[float]] = None,
           mask: Optional[np.ndarray] = None,
           intrinsics: Union[str, os.PathLike, np.ndarray, Sequence[Sequence[float]], None] = None,
           extrinsic: Union[str, os.PathLike, np.ndarray, Sequence[Sequence[float]], None] = None,
           frame: str = "input") -> Grasps:
    """Ranked, collision-checked grasps on a cloud, as ``rcvgrasp detect`` finds them.

    ``points``: an ``(N,3)`` float32/float64 array in metres, a :class:`Cloud`, or an
    ``open3d.geometry.PointCloud``. ``normals``: ``(N,3)``, outward (estimated when absent).
    ``viewpoint``: the sensor origin ``(3,)`` or several ``(V,3)``; it orients normals and the
    approach. The keywords are ``detect``'s flags (same defaults): ``gripper`` a preset
    (``"piper"``, ``"franka"``, ``"robotiq-2f85"``), a TOML path, a dict of its keys or a
    :class:`Gripper`; ``scorer`` ``"model"`` or ``"analytic"``; ``model`` ``"mechanics"`` or
    ``"thesis"``; ``ranking`` ``"friction-margin"`` (scores weighted by the chance that
    friction holds) or ``"score"``; the preprocessing ``voxel_mm``, ``keep_outliers``, ``crop`` (x0, y0, z0, x1,
    y1, z1 in metres), ``remove_plane_mm`` and ``support_plane`` (a, b, c, d of the known table
    plane a x + b y + c z + d = 0 in metres, used instead of finding it) or ``up`` (x, y, z: the
    direction against gravity, from an IMU or the camera mount: the table is then found among
    horizontal planes only, or put under the scene when none is seen). ``mask``: the object
    mask of the one depth image the cloud came from (``--mask``): an ``(H,W)`` integer or bool
    array, 0 = background, another value per object; contacts go to its objects only, the rest
    stays an obstacle. It needs ``intrinsics`` (the camera's 3×3 K, or its file as
    :func:`load` reads it) and, when the cloud was moved by one, the same ``extrinsic``
    (camera → cloud frame, 4×4 or its file). Raises ``ValueError`` for a bad array (shape,
    dtype, NaN/inf, empty) or option, ``OSError`` for an unreadable gripper or weights file.
    """
    points, normals, viewpoints, name = _cloud_parts(points, normals)
    pts = _array("points", points)
    n_points = len(pts) // 12
    nrm = None if normals is None else _array("normals", normals, n_points)
    if viewpoint is not None:
        v = viewpoint if isinstance(viewpoint, np.ndarray) else np.asarray(viewpoint, float)
        viewpoints = v.reshape(1, -1) if v.ndim == 1 else v
    vps = b"" if viewpoints is None else _array("viewpoint", viewpoints)
    if crop is not None:
        crop = [float(x) for x in crop]
        if len(crop) != 6:
            raise ValueError(f"crop needs 6 numbers (x0, y0, z0, x1, y1, z1), got {len(crop)}")
    if support_plane is not None:
        support_plane = [float(x) for x in support_plane]
        if len(support_plane) != 4:
            raise ValueError(
                f"support_plane needs 4 numbers (a, b, c, d), got {len(support_plane)}")
    if up is not None:
        up = [float(x) for x in up]
        if len(up) != 3:
            raise ValueError(f"up needs 3 numbers (x, y, z), got {len(up)}")
    camera = _mask_camera(mask, intrinsics, extrinsic)
    doc, rows = _native.detect(
        pts, nrm, vps, _gripper(gripper), scorer=scorer, model=model,
        weights=None if weights is None else os.fspath(weights), samples=samples, seed=seed,
        threshold=threshold, top=top, pairing=pairing, ranking=ranking, sampling=sampling,
        patch_mode=patch_mode, all_pairs=all_pairs, voxel_mm=voxel_mm,
        keep_outliers=keep_outliers, crop=crop, remove_plane_mm=remove_plane_mm,
        support_plane=support_plane, up=up, frame=frame,
        inputs=[name if isinstance(name, str) else "<array>"], **camera)
    return Grasps._from_native(doc, rows)


def _mask_camera(mask: Any, intrinsics: Any, extrinsic: Any) -> Dict[str, Any]:
    """The native ``detect``'s mask keywords: the labels as uint16 bytes with their shape, and
    the camera as files or matrices."""
    if mask is None:
        if intrinsics is not None or extrinsic is not None:
            raise ValueError("intrinsics and extrinsic belong to a mask: give mask= too")
        return {}
    m = np.asarray(mask)
    if m.ndim == 3 and m.shape[2] == 1:
        m = m[:, :, 0]
    if m.ndim != 2:
        raise ValueError(f"mask must have shape (H, W), got {m.shape}")
    if not (m.dtype == bool or np.issubdtype(m.dtype, np.integer)):
        raise ValueError(f"mask must be an integer or bool array, got dtype {m.dtype}")
    if m.size and (m.min() < 0 or m.max() > 65535):
        raise ValueError("mask labels must be in 0..=65535")
    if intrinsics is None:
        raise ValueError("mask needs intrinsics: the depth camera's K (a 3×3 array or its file)")
    out: Dict[str, Any] = {
        "mask": np.ascontiguousarray(m, dtype=np.uint16).tobytes(),
        "mask_shape": m.shape,
    }
    for key, value, shape in (("intrinsics", intrinsics, (3, 3)), ("extrinsic", extrinsic, (4, 4))):
        if value is None:
            continue
        if isinstance(value, (str, os.PathLike)):
            out[key + "_file"] = os.fspath(value)
            continue
        a = np.asarray(value, dtype=np.float64)
        if a.shape != shape:
            raise ValueError(f"{key} must be a {shape[0]}×{shape[1]} matrix, got shape {a.shape}")
        out[key] = a.tolist()
    return out
