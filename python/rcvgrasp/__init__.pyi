"""Type stubs of rcvgrasp (the runtime docstrings say what each argument means)."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

PRESETS: Tuple[str, ...]

_Path = Union[str, os.PathLike[str]]
_Array = npt.NDArray[Union[np.float32, np.float64]]

class Gripper:
    """A parallel-jaw gripper in metres (bounds pairs, width and the collision model)."""

    def __init__(self, *, name: str, min_opening_m: float, max_opening_m: float,
                 finger_width_m: float, finger_thickness_m: float, finger_depth_m: float,
                 palm_depth_m: float, palm_width_m: float,
                 finger_force_limit_n: float | None = None,
                 closing_speed_m_s: float | None = None) -> None: ...
    @staticmethod
    def preset(name: str) -> "Gripper": ...
    @staticmethod
    def load(path: _Path) -> "Gripper": ...
    @staticmethod
    def presets() -> List[str]: ...
    @property
    def name(self) -> str: ...
    @property
    def min_opening_m(self) -> float: ...
    @property
    def max_opening_m(self) -> float: ...
    @property
    def finger_width_m(self) -> float: ...
    @property
    def finger_thickness_m(self) -> float: ...
    @property
    def finger_depth_m(self) -> float: ...
    @property
    def palm_depth_m(self) -> float: ...
    @property
    def palm_width_m(self) -> float: ...

class Cloud:
    """A point cloud in metres."""

    points: npt.NDArray[np.float32]
    normals: Optional[npt.NDArray[np.float32]]
    viewpoints: npt.NDArray[np.float32]
    source: Optional[str]
    def __init__(self, points: _Array, normals: Optional[_Array] = None,
                 viewpoints: Optional[_Array] = None, source: Optional[str] = None) -> None: ...
    def __len__(self) -> int: ...

class Grasps:
    """K grasps, best first, in the input's frame."""

    scores: npt.NDArray[np.float32]  # (K,)
    poses: npt.NDArray[np.float32]  # (K, 4, 4)
    widths: npt.NDArray[np.float32]  # (K,)
    contacts: npt.NDArray[np.float32]  # (K, 2, 3)
    approach: npt.NDArray[np.float32]  # (K, 3)
    stats: Dict[str, Any]
    def __len__(self) -> int: ...
    @overload
    def __getitem__(self, key: int) -> Dict[str, Any]: ...
    @overload
    def __getitem__(self, key: Union[slice, Sequence[int], npt.NDArray[Any]]) -> "Grasps": ...
    def to_graspgroup(self) -> npt.NDArray[np.float32]: ...  # (K, 17)
    def to_json(self, indent: int = 2) -> str: ...

def load(path: _Path, *, units: str = "auto", mesh_samples: int = 100_000, seed: int = 0,
         intrinsics: Optional[_Path] = None, extrinsic: Optional[_Path] = None) -> Cloud: ...
def detect(points: Any, normals: Optional[_Array] = None,
           viewpoint: Optional[Union[_Array, Sequence[float]]] = None, *,
           gripper: Union[str, os.PathLike[str], Dict[str, Any], Gripper] = "piper",
           samples: int = 200, scorer: str = "model", model: str = "mechanics",
           weights: Optional[_Path] = None, seed: int = 0, threshold: float = 0.5,
           top: int = 10, pairing: str = "both", ranking: str = "friction-margin",
           sampling: str = "fps",
           patch_mode: str = "extent", all_pairs: bool = False, voxel_mm: float = 1.0,
           keep_outliers: bool = False, crop: Optional[Sequence[float]] = None,
           remove_plane_mm: Optional[float] = None,
           support_plane: Optional[Sequence[float]] = None,
           up: Optional[Sequence[float]] = None,
           mask: Optional[npt.NDArray[Any]] = None,
           intrinsics: Union[_Path, _Array, Sequence[Sequence[float]], None] = None,
           extrinsic: Union[_Path, _Array, Sequence[Sequence[float]], None] = None,
           frame: str = "input") -> Grasps: ...
