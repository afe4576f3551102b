"""Type stubs of the extension module ``imitgym._core`` (checked by ``mypy.stubtest``)."""

from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt
from typing import final

__all__ = [
    "Agent",
    "BEST_PAPER_AGENT",
    "Env",
    "REFERENCE_AGENTS",
    "VecEnv",
    "benchmark",
    "control_dt",
    "episode_seed",
    "load_robot",
    "load_scene",
    "merge_reports",
    "read_events",
    "read_gestures",
    "scene_files",
    "sub_seed",
    "table1",
    "table1_agents",
    "task_ids",
    "task_info",
    "__version__",
]

__version__: str
BEST_PAPER_AGENT: str
REFERENCE_AGENTS: List[str]

_Obs = Dict[str, npt.NDArray[np.float64]]
_Space = Tuple[Tuple[int, ...], npt.NDArray[np.float64], npt.NDArray[np.float64]]

@final
class Env:
    def __new__(
        cls,
        task: str,
        action_mode: str = "joint_position",
        cache: Optional[str] = None,
        imitator: Optional[str] = None,
        hands: Optional[Sequence[str]] = None,
        hand_offsets: Optional[Sequence[Sequence[float]]] = None,
        package_paths: Optional[Sequence[str]] = None,
        base: Optional[Sequence[float]] = None,
        counterbalanced: bool = False,
    ) -> Env: ...
    def task(self) -> Dict[str, Any]: ...
    @property
    def horizon(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def action_mode(self) -> str: ...
    @property
    def max_frame_size(self) -> Tuple[int, int]: ...
    def observation_space(self) -> List[Tuple[str, _Space]]: ...
    def action_space(self) -> _Space: ...
    def reset(
        self, seed: Optional[int] = None, layout: Optional[str] = None
    ) -> Tuple[_Obs, Dict[str, Any]]: ...
    def step(
        self, action: npt.NDArray[np.float64]
    ) -> Tuple[_Obs, float, bool, bool, Dict[str, Any]]: ...
    def render(
        self, camera: str, width: int, height: int, profile: str = "full"
    ) -> npt.NDArray[np.uint8]: ...
    def observe(self) -> _Obs: ...

@final
class VecEnv:
    def __new__(
        cls,
        task: str,
        num_envs: int,
        action_mode: str = "joint_position",
        threads: int = 0,
        cache: Optional[str] = None,
        imitator: Optional[str] = None,
        hands: Optional[Sequence[str]] = None,
        hand_offsets: Optional[Sequence[Sequence[float]]] = None,
        package_paths: Optional[Sequence[str]] = None,
        base: Optional[Sequence[float]] = None,
        counterbalanced: bool = False,
    ) -> VecEnv: ...
    @property
    def num_envs(self) -> int: ...
    def reset(
        self, seed: int, layout: Optional[str] = None
    ) -> Tuple[_Obs, List[Dict[str, Any]]]: ...
    def step(
        self, actions: npt.NDArray[np.float64]
    ) -> Tuple[
        _Obs,
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        List[Tuple[int, Dict[str, Any]]],
    ]: ...

@final
class Agent:
    def __new__(cls, name: str, trial: int = 0) -> Agent: ...
    @property
    def name(self) -> str: ...
    def observe(self, observed: Dict[str, Any]) -> None: ...
    def act(self, observation: Dict[str, npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]: ...
    def finish(self, reproduction: Dict[str, Any]) -> None: ...
    def report_json(self) -> str: ...

def task_ids() -> List[str]: ...
def control_dt() -> float: ...
def task_info(task: str) -> Dict[str, Any]: ...
def sub_seed(base: int, index: int, episode: int) -> int: ...
def episode_seed(seed: int, trial: int) -> int: ...
def table1_agents() -> List[str]: ...
def benchmark(
    agents: List[Tuple[str, Optional[Any]]],
    tasks: List[str],
    trials: int,
    seed: int = 0,
    first_trial: int = 0,
    workers: int = 0,
    layout: Optional[str] = None,
    progress: bool = False,
    imitator: Optional[str] = None,
    hands: Optional[Sequence[str]] = None,
    hand_offsets: Optional[Sequence[Sequence[float]]] = None,
    package_paths: Optional[Sequence[str]] = None,
    base: Optional[Sequence[float]] = None,
    counterbalanced: bool = False,
    action_mode: Optional[str] = None,
) -> str: ...
def merge_reports(parts: List[str], workers: int, wall_time_s: float) -> str: ...
def table1(report: str, agents: List[str]) -> Tuple[str, str]: ...
def scene_files() -> List[Tuple[str, str]]: ...
def read_events(path: str) -> List[Dict[str, npt.NDArray[Any]]]: ...
def read_gestures(path: str) -> List[Dict[str, Any]]: ...
def load_scene(path: str) -> Dict[str, Any]: ...
def load_robot(path: str, hands: List[str], package_paths: List[str] = ...) -> Dict[str, Any]: ...
