"""The result of :func:`rcvgrasp.detect`: arrays over the K grasps, best first."""

from __future__ import annotations

import copy
import json
from typing import Any, Dict, Union

import numpy as np


class Grasps:
    """K grasps, best first, in the input's frame (metres).

    ``scores (K,)`` grasp probabilities (times the chance that friction holds, with the default
    ``ranking``: the README's output schema); ``poses (K,4,4)`` gripper frames (columns: approach x,
    closing axis y from contact 1 to contact 2, z = x cross y; translation midway between the
    jaws); ``widths (K,)`` jaw openings; ``contacts (K,2,3)`` the pair the scorer judged;
    ``approach (K,3)``; ``stats`` the pipeline's counts and per-stage timings.
    """

    def __init__(self, doc: Dict[str, Any], graspgroup: np.ndarray) -> None:
        self._doc = doc
        self._graspgroup = graspgroup
        g = doc["grasps"]
        f32 = np.float32
        self.scores = np.array([x["score"] for x in g], f32).reshape(-1)
        self.widths = np.array([x["width"] for x in g], f32).reshape(-1)
        self.approach = np.array([x["approach"] for x in g], f32).reshape(-1, 3)
        self.contacts = np.array([x["contacts"] for x in g], f32).reshape(-1, 2, 3)
        self.poses = np.zeros((len(g), 4, 4), f32)
        self.poses[:, 3, 3] = 1.0
        if g:
            self.poses[:, :3, :3] = np.array([x["rotation"] for x in g], f32)
            self.poses[:, :3, 3] = np.array([x["position"] for x in g], f32)
        self.stats: Dict[str, Any] = doc["stats"]

    @classmethod
    def _from_native(cls, doc: str, rows: bytes) -> "Grasps":
        group = np.frombuffer(rows, dtype=np.float32).reshape(-1, 17).copy()
        return cls(json.loads(doc), group)

    def __len__(self) -> int:
        return len(self.scores)

    def __getitem__(self, key: Union[int, slice, Any]) -> Union[Dict[str, Any], "Grasps"]:
        """An int gives one grasp as a dict (score, pose, width, contacts, approach); a slice,
        an index array or a boolean mask gives the selected grasps as a ``Grasps``."""
        if isinstance(key, (int, np.integer)):
            i = range(len(self))[key]  # IndexError past the end, negative from the end
            return {"score": float(self.scores[i]), "pose": self.poses[i].copy(),
                    "width": float(self.widths[i]), "contacts": self.contacts[i].copy(),
                    "approach": self.approach[i].copy()}
        picks = np.arange(len(self))[key]
        doc = copy.deepcopy(self._doc)
        doc["grasps"] = [self._doc["grasps"][int(i)] for i in np.atleast_1d(picks)]
        return Grasps(doc, self._graspgroup[np.atleast_1d(picks)])

    def to_graspgroup(self) -> np.ndarray:
        """``(K,17)`` float32 rows in graspnetAPI's GraspGroup layout (``detect --graspgroup``):
        score, width, height, depth, rotation (9, row-major), translation (3), object id -1.
        ``graspnetAPI.GraspGroup(grasps.to_graspgroup())`` reads it."""
        return self._graspgroup.copy()

    def to_json(self, indent: int = 2) -> str:
        """The ``detect --out`` document (schema ``rcvgrasp.grasps/1``, README)."""
        return json.dumps(self._doc, indent=indent, ensure_ascii=False)

    def __repr__(self) -> str:
        best = f", best score {self.scores[0]:.3f}" if len(self) else ""
        return f"Grasps({len(self)} grasps{best})"
