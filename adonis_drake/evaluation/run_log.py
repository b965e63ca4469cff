"""A run's log: what the evaluation reads, from this project's simulator or any other source.

It lives in the evaluation, not beside the simulator, so that a log from another simulator or from
motion capture is evaluated the same way without importing Drake's simulation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from adonis_drake.evaluation.contact import DEPTH_PREFIX, FORCE_PREFIX
from adonis_drake.model import HANDS, JOINT_NAMES

CONTACT_PREFIXES = (FORCE_PREFIX, DEPTH_PREFIX)

if TYPE_CHECKING:  # pandas takes ~0.25 s to import: building and running a diagram do not need it
    import pandas as pd


@dataclass
class RunLog:
    """What a run produced, one sample per plant step: the input of the evaluator."""

    time_s: np.ndarray  # (N,)
    q: np.ndarray  # (N, 20) rad, JOINT_NAMES order
    v: np.ndarray  # (N, 20) rad/s
    subtask: np.ndarray  # (N,) int, 0 before the first subtask
    p_W_palm: dict[str, np.ndarray]  # hand -> (N, 3) palm centre in world, m
    v_W_palm: dict[str, np.ndarray]  # hand -> (N, 3) palm centre velocity in world, m/s
    extra: dict[str, np.ndarray] = field(default_factory=dict)  # name -> (N, k) logged signals
    extra_columns: dict[str, list[str]] = field(default_factory=dict)
    controller: str = ""
    wall_time_s: float = 0.0

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float(self.time_s[-1] - self.time_s[0]) / self.wall_time_s if self.wall_time_s > 0 else float("nan")

    def to_frame(self) -> pd.DataFrame:
        """The run log's table (log.parquet): time_s, subtask, q_<joint>, v_<joint>, <hand>_palm_x/y/z, extras."""
        import pandas as pd

        data: dict[str, np.ndarray] = {"time_s": self.time_s, "subtask": self.subtask.astype(int)}
        for i, name in enumerate(JOINT_NAMES):
            data[f"q_{name}"] = self.q[:, i]
        for i, name in enumerate(JOINT_NAMES):
            data[f"v_{name}"] = self.v[:, i]
        for hand in HANDS:
            for k, axis in enumerate("xyz"):
                data[f"{hand}_palm_{axis}"] = self.p_W_palm[hand][:, k]
        for hand in HANDS:
            for k, axis in enumerate("xyz"):
                data[f"{hand}_palm_v{axis}"] = self.v_W_palm[hand][:, k]
        for key, values in self.extra.items():
            for k, column in enumerate(self.extra_columns[key]):
                data[column] = values[:, k]
        return pd.DataFrame(data)

    @classmethod
    def from_frame(cls, frame: pd.DataFrame, controller: str = "") -> RunLog:
        """A RunLog rebuilt from a saved log table."""

        def columns(names):
            return frame[names].to_numpy(dtype=float)

        contact = [c for c in frame.columns if c.startswith(CONTACT_PREFIXES)]  # the touches, where logged
        extra = {"contact": columns(contact)} if contact else {}
        return cls(time_s=frame["time_s"].to_numpy(dtype=float), q=columns([f"q_{n}" for n in JOINT_NAMES]),
                   v=columns([f"v_{n}" for n in JOINT_NAMES]), subtask=frame["subtask"].to_numpy().astype(int),
                   p_W_palm={h: columns([f"{h}_palm_{a}" for a in "xyz"]) for h in HANDS},
                   v_W_palm={h: columns([f"{h}_palm_v{a}" for a in "xyz"]) for h in HANDS},
                   extra=extra, extra_columns={"contact": contact} if contact else {}, controller=controller)
