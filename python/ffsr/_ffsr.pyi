"""Type stubs of the ffsr extension module (Rust, pyo3). Angles in degrees, lengths m."""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

FloatArray = npt.NDArray[np.float64]
PoseLike = Union[Sequence[float], Mapping[str, float], FloatArray]
StrPath = Union[str, "os.PathLike[str]"]

class PoseDict(TypedDict):
    attitude_deg: float
    x: float
    y: float

class PlanError(RuntimeError):
    """Planning could not start (a singular initial state), or a ``strict`` plan stopped."""

class Robot:
    """A planar free-floating space robot: a base and a chain of revolute links (kg, kg m², m).

    ``Robot(base={"mass", "inertia", "joint_offset"}, links=[{"mass", "inertia", "length",
    "com"}, ...], name=None)``; a link may have ``"angle_range_deg": [min, max]`` (the range of
    its joint angle, degrees). Invalid parameters raise ``ValueError`` naming the field, with
    the CLI's message.
    """

    def __init__(
        self,
        base: Mapping[str, float],
        links: Sequence[Mapping[str, Any]],
        name: Optional[str] = None,
    ) -> None: ...
    @staticmethod
    def paper() -> "Robot":
        """The paper's robot (Table 1, reconstructed)."""
    @staticmethod
    def from_toml(path_or_text: StrPath) -> "Robot":
        """A robot from a robot file path, a preset name (``"paper"``) or TOML text."""
    @property
    def name(self) -> Optional[str]: ...
    @property
    def dof(self) -> int:
        """Number of joints n."""
    @property
    def total_mass(self) -> float:
        """Total mass, kg."""
    @property
    def base(self) -> Dict[str, float]:
        """``{"mass", "inertia", "joint_offset"}``."""
    @property
    def links(self) -> List[Dict[str, Any]]:
        """``[{"mass", "inertia", "length", "com"}, ...]``, base outwards; ``"angle_range_deg":
        [min, max]`` on a link whose joint has a range."""
    @property
    def joint_ranges_deg(self) -> List[Optional[List[float]]]:
        """``[min, max]`` of each joint angle in degrees, ``None`` where unbounded."""
    def with_joint_ranges(
        self, ranges_deg: Sequence[Optional[Sequence[float]]]
    ) -> "Robot":
        """The robot with these joint ranges (one ``[min, max]`` in degrees or ``None`` per
        joint); ``ValueError`` like the robot file's ``link[j].angle_range_deg``."""
    @property
    def virtual_lengths(self) -> FloatArray:
        """Virtual-manipulator lengths b̂0, L̂1..L̂n, m, shape (n+1,)."""
    def eval(self, base_attitude_deg: float, joints_deg: Sequence[float] | FloatArray) -> "Eval":
        """Pose, generalized Jacobian, κ and momentum row of one configuration (degrees)."""
    def eval_many(
        self,
        base_attitude_deg: Union[float, Sequence[float], FloatArray],
        joints_deg: Union[Sequence[Sequence[float]], FloatArray],
    ) -> "EvalBatch":
        """``eval`` over m configurations: joints_deg (m, n), base_attitude_deg scalar or (m,)."""

class Eval:
    """One configuration's kinematics (``Robot.eval``)."""

    @property
    def base_attitude_deg(self) -> float: ...
    @property
    def joints_deg(self) -> FloatArray: ...
    @property
    def pose(self) -> PoseDict:
        """End-effector pose (degrees, m)."""
    @property
    def jacobian(self) -> FloatArray:
        """J_g, shape (3, n): rows φ_e [rad/s], x, y [m/s] per rad/s of each joint."""
    @property
    def det(self) -> Optional[float]:
        """det J_g (three-link robots; else None)."""
    @property
    def kappa(self) -> Optional[float]:
        """κ = |det J_g| (three-link robots; else None)."""
    @property
    def momentum_row(self) -> Dict[str, Any]:
        """``{"base": I_ω (float), "joints": I_θ (array (n,))}``, kg m²."""
    @property
    def virtual_lengths(self) -> FloatArray: ...
    @property
    def reduced_inertia(self) -> FloatArray:
        """H*(θ), shape (n, n), kg m²: the joint-space inertia under zero momentum."""

class EvalBatch:
    """``Robot.eval_many``'s result: numpy arrays with a leading axis of length m."""

    @property
    def pose(self) -> Dict[str, FloatArray]:
        """``{"attitude_deg", "x", "y"}``, each (m,)."""
    @property
    def jacobian(self) -> FloatArray:
        """Shape (m, 3, n)."""
    @property
    def det(self) -> Optional[FloatArray]:
        """Shape (m,) (three-link robots; else None)."""
    @property
    def kappa(self) -> Optional[FloatArray]:
        """Shape (m,) (three-link robots; else None)."""
    @property
    def momentum_row(self) -> Dict[str, FloatArray]:
        """``{"base": (m,), "joints": (m, n)}``."""
    @property
    def reduced_inertia(self) -> FloatArray:
        """H* of every state, shape (m, n, n), kg m² (computed on first access)."""
    def __len__(self) -> int: ...

class Plan:
    """``ffsr.plan``'s result."""

    @property
    def trajectory(self) -> Dict[str, npt.NDArray[Any]]:
        """numpy columns named like trajectory.csv's (``phase`` is a str array)."""
    @property
    def summary(self) -> Dict[str, Any]:
        """Equal to ``ffsr plan``'s summary.json."""
    @property
    def robot(self) -> Robot:
        """The scenario's robot."""
    @property
    def completed(self) -> bool:
        """Whether the plan reached the end of its path."""
    @property
    def stop_class(self) -> Optional[str]:
        """Why it stopped early (summary.json's ``stop_class``), else None."""
    @property
    def stop_reason(self) -> Optional[str]:
        """The library's message for an early stop, else None."""
    @property
    def reconfigurations(self) -> List[Dict[str, Any]]:
        """``summary["reconfigurations"]``."""
    @property
    def limit_violations(self) -> List[Dict[str, Any]]:
        """``summary["limit_violations"]``: every declared limit the plan does not keep."""
    def write(self, out_dir: StrPath) -> Dict[str, Any]:
        """Writes trajectory.csv, summary.json and the figures like ``ffsr plan --out``."""

class FrameDict(TypedDict):
    position: FloatArray
    orientation_wxyz: FloatArray

class SpatialRobot:
    """A free-floating spatial robot read from URDF. Joint values in ``joints_deg``:
    revolute joints in degrees, prismatic joints in metres (``joint_units``)."""

    @staticmethod
    def from_urdf(path_or_text: StrPath, ee_frame: Optional[str] = None) -> SpatialRobot:
        """A URDF file (str naming an existing file or without ``<``, or os.PathLike; at most
        4 MiB, a regular UTF-8 file) or URDF text (also at most 4 MiB); ``ee_frame`` a link name [the chain's last
        link]. Raises ValueError with the CLI's message."""
    @property
    def name(self) -> Optional[str]: ...
    @property
    def ee_frame(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def joint_kinds(self) -> List[str]:
        """``"revolute"`` or ``"prismatic"`` per joint."""
    @property
    def joint_units(self) -> List[str]:
        """``"deg"`` or ``"m"``: the unit of each joint in ``joints_deg``."""
    @property
    def body_names(self) -> List[str]: ...
    @property
    def masses(self) -> FloatArray:
        """Masses of the bodies B0 (base)..Bn, kg, fixed links welded in."""
    @property
    def total_mass(self) -> float: ...
    def eval(
        self,
        joints_deg: Union[Sequence[float], FloatArray],
        base_orientation_wxyz: Union[None, Sequence[float], FloatArray] = None,
    ) -> SpatialEval:
        """The values of ``ffsr eval --robot X.urdf`` (base orientation [1, 0, 0, 0])."""
    def eval_many(
        self,
        joints_deg: npt.ArrayLike,
        base_orientation_wxyz: Union[None, Sequence[float], npt.ArrayLike] = None,
    ) -> SpatialEvalBatch:
        """``eval`` of every row of ``joints_deg`` (m, n); orientations None, (4,) or (m, 4)."""
    def base_motion(
        self,
        t: npt.ArrayLike,
        q: npt.ArrayLike,
        qd: npt.ArrayLike,
        base_orientation_wxyz: Union[None, Sequence[float], FloatArray] = None,
        step: float = 0.005,
    ) -> Dict[str, Any]:
        """Like ``ffsr base-motion --format json`` (no ``files``), plus ``trajectory``: numpy
        columns named like base_motion.csv's. ``q``, ``qd`` (m, n) in degrees or metres (/s)."""

class SpatialEval:
    """``SpatialRobot.eval``'s result (read-only arrays built on first access)."""

    @property
    def joints_deg(self) -> FloatArray: ...
    @property
    def pose(self) -> FrameDict:
        """End effector: position (m), orientation_wxyz (w >= 0)."""
    @property
    def base_pose(self) -> FrameDict: ...
    @property
    def jacobian(self) -> FloatArray:
        """J_g, (6, n): rows ω then v, world axes: [ω_e; v_e] = J_g q̇."""
    @property
    def jacobian_base(self) -> FloatArray:
        """diag(R0ᵀ, R0ᵀ) J_g, (6, n)."""
    @property
    def kappa(self) -> float: ...
    @property
    def base_velocity_map(self) -> FloatArray:
        """B, (6, n): [ω0; ṗ0] = B q̇, world axes."""
    @property
    def com(self) -> FloatArray:
        """System centre of mass, m (zero up to rounding)."""

class SpatialEvalBatch:
    """``SpatialRobot.eval_many``'s result: arrays with a leading axis m."""

    @property
    def pose(self) -> FrameDict: ...
    @property
    def base_pose(self) -> FrameDict: ...
    @property
    def jacobian(self) -> FloatArray: ...
    @property
    def jacobian_base(self) -> FloatArray: ...
    @property
    def base_velocity_map(self) -> FloatArray: ...
    @property
    def kappa(self) -> FloatArray: ...
    @property
    def com(self) -> FloatArray: ...
    def __len__(self) -> int: ...

class SpatialPlan:
    """``ffsr.plan``'s result on a URDF scenario."""

    @property
    def trajectory(self) -> Dict[str, FloatArray]:
        """numpy columns named like trajectory.csv's (NaN where its cells are empty)."""
    @property
    def summary(self) -> Dict[str, Any]:
        """Equal to ``ffsr plan``'s summary.json."""
    @property
    def robot(self) -> SpatialRobot: ...
    @property
    def completed(self) -> bool: ...
    @property
    def stop_reason(self) -> Optional[str]: ...
    @property
    def limit_violations(self) -> Optional[List[Dict[str, Any]]]: ...
    def write(self, out_dir: StrPath) -> Dict[str, Any]:
        """Writes trajectory.csv, summary.json and the figures like ``ffsr plan --out``."""

def plan(
    scenario: Union[None, StrPath, Mapping[str, Any]] = None,
    method: Optional[str] = None,
    *,
    feedback_gain: Optional[float] = None,
    integrator: Optional[str] = None,
    step: Optional[float] = None,
    strict: bool = False,
) -> Union[Plan, SpatialPlan]:
    """Plans a scenario (built-in name, path, TOML text or dict) like ``ffsr plan``: a
    ``SpatialPlan`` for a URDF scenario (its ``robot`` a ``.urdf`` file), else a ``Plan``.

    A plan that stops early is returned (``completed`` False); ``strict=True`` raises
    ``PlanError`` with its stop reason instead."""

class Study:
    """``ffsr.study``'s result."""

    @property
    def summary(self) -> Dict[str, Any]:
        """Equal to ``ffsr study``'s summary.json."""
    @property
    def cases_csv(self) -> str:
        """The text of cases.csv (one row per case and method)."""
    @property
    def seed(self) -> int: ...
    @property
    def methods(self) -> List[str]: ...
    @property
    def family(self) -> Dict[str, Any]:
        """The robot (``None``: random robots) and path ranges, as summary.json's ``family``."""
    def case_scenario(self, index: int) -> str:
        """Case ``index`` as scenario TOML text (cases/NNNN.toml)."""
    def write(self, out_dir: StrPath) -> Dict[str, Any]:
        """Writes the folder like ``ffsr study --out``."""
    def __len__(self) -> int: ...
    @staticmethod
    def from_records(
        seed: int,
        methods: Union[str, Sequence[str]],
        records: Sequence[str],
        family_json: Optional[str] = None,
    ) -> Study:
        """The study from ``study_case`` records of cases 0..n-1 (any order)."""

def study(
    cases: int = 100,
    seed: int = 1,
    methods: Union[None, str, Sequence[str]] = None,
    threads: Optional[int] = None,
    family: Union[None, Dict[str, Any], StrPath] = None,
) -> Study:
    """The planners on random cases on a local thread pool, like ``ffsr study``
    (``ffsr.study`` adds ``executor=``)."""

def study_methods(cases: int, methods: Union[None, str, Sequence[str]] = None) -> List[str]:
    """The checked method names of a study of ``cases`` cases."""

def study_case(
    seed: int, index: int, methods: Union[str, Sequence[str]], family_json: Optional[str] = None
) -> str:
    """Case ``index`` of study ``seed`` with each method, as a text record (one executor task)."""

def study_family(family: Union[None, Dict[str, Any], StrPath] = None) -> str:
    """The family of ``ffsr.study(family=...)`` as text (JSON) for executor tasks."""

def singular_surface(robot: Robot, step_deg: float = 2.0) -> Dict[str, Any]:
    """The singular surface M(θ1, θ2) = 0: roots (k, 2) and branches, degrees."""

def ik(robot: Robot, pose: PoseLike, base_attitude_deg: float) -> Dict[str, Any]:
    """Joint angles of a pose at a base attitude, both elbow branches."""

def best_attitude(
    robot: Robot,
    pose: Optional[PoseLike] = None,
    current: Optional[Tuple[float, Sequence[float]]] = None,
    grid_step_deg: float = 1.0,
) -> Dict[str, Any]:
    """Base attitude and joints of a pose that maximise κ."""

def classify_pose(robot: Robot, pose: PoseLike) -> Dict[str, Any]:
    """Unreachable, unique base attitude (no quasi-self-motion) or quasi-self-motion."""

def mjcf(robot: Robot) -> str:
    """The robot as a MuJoCo MJCF model (free planar base, gravity and contacts off)."""

def urdf(robot: Robot) -> str:
    """The robot as URDF (planar base joint, the same inertials)."""
