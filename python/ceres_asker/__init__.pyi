# Type stubs of the package ceres_asker (the implementation: _least_squares.py).
import os
from typing import Any, Callable, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

__version__: str
ceres_version: str
LOSSES: Tuple[str, ...]
METHODS: Tuple[str, ...]

class OptimizeResult(Dict[str, Any]):
    x: np.ndarray
    cost: float
    fun: np.ndarray
    status: int
    success: bool
    usable: bool
    message: str
    nfev: int
    njev: int
    nit: int
    weights: np.ndarray
    scales: np.ndarray
    trace: "OptimizeResult"
    initial_cost: float
    method: str
    loss: str
    termination: str
    brief_report: str
    full_report: str
    time: float
    def __getattr__(self, name: str) -> Any: ...

def least_squares(
    fun: Callable[..., Any],
    x0: Union[float, Sequence[float], np.ndarray],
    jac: Union[str, Callable[..., Any], None] = ...,
    bounds: Any = ...,
    loss: Union[str, Callable[[np.ndarray], Any]] = ...,
    f_scale: float = ...,
    method: str = ...,
    max_iterations: int = ...,
    ftol: Optional[float] = ...,
    xtol: Optional[float] = ...,
    gtol: Optional[float] = ...,
    diff_step: Optional[float] = ...,
    max_time: Optional[float] = ...,
    verbose: int = ...,
    args: Sequence[Any] = ...,
    kwargs: Optional[Mapping[str, Any]] = ...,
    callback: Optional[Callable[[Dict[str, Any]], Any]] = ...,
    num_threads: int = ...,
    options: Optional[Mapping[str, Any]] = ...,
    jac_sparsity: Any = ...,
    max_nfev: Optional[int] = ...,
    x_scale: Any = ...,
    tr_solver: Optional[str] = ...,
    tr_options: Optional[Mapping[str, Any]] = ...,
    workers: Union[None, int, Callable[[Callable[[np.ndarray], Any], Sequence[np.ndarray]], Any]] = ...,
) -> OptimizeResult: ...

# --- problem families (_types.py, _bal.py, _colmap.py, _pose_graph.py) ---

BA_METHODS: Tuple[str, ...]
BA_LOSSES: Tuple[str, ...]
CAMERA_MODELS: Tuple[str, ...]
POSE_GRAPH_METHODS: Tuple[str, ...]
COLMAP_METHODS: Tuple[str, ...]
STEP_LINEAR_SOLVERS: Tuple[str, ...]
INVALID_POINT3D_ID: int

class Bunch(Dict[str, Any]):
    def __getattr__(self, name: str) -> Any: ...

class Summary(Bunch):
    def brief_report(self) -> str: ...  # type: ignore[override]
    def full_report(self) -> str: ...  # type: ignore[override]

_Path = Union[str, "os.PathLike[str]"]
_Observations = Tuple[Any, Any, Any]

def read_bal(path: _Path) -> Bunch: ...
def write_bal(path: _Path, cameras: Any, points: Any, observations: _Observations) -> None: ...
def bundle_adjust(
    cameras: Any,
    points: Any,
    observations: _Observations,
    camera_model: str = ...,
    method: str = ...,
    loss: str = ...,
    tau: float = ...,
    max_iterations: int = ...,
    num_threads: int = ...,
    linear_solver: str = ...,
    fix_intrinsics: bool = ...,
    function_tolerance: float = ...,
    gnc_levels: int = ...,
    initial_weight_floor: Optional[float] = ...,
    preconditioner: Optional[str] = ...,
    step_linear_solver: str = ...,
    final_irls_iterations: Optional[int] = ...,
    initial_lambda: Optional[float] = ...,
    relative_damping_floor: float = ...,
    verbose: bool = ...,
    callback: Optional[Callable[[Dict[str, Any]], Any]] = ...,
    half_h: Optional[bool] = ...,
) -> Bunch: ...
def synthetic_bal_scene(
    num_cameras: int = ...,
    num_points: int = ...,
    observation_probability: float = ...,
    pixel_noise: float = ...,
    outlier_fraction: float = ...,
    outlier_magnitude: float = ...,
    min_outlier_offset: float = ...,
    focal: float = ...,
    camera_rotation_perturbation: float = ...,
    camera_translation_perturbation: float = ...,
    point_perturbation: float = ...,
    seed: int = ...,
) -> Tuple[Bunch, Bunch, np.ndarray]: ...
def read_colmap(path: _Path, format: Optional[str] = ...) -> Bunch: ...
def write_colmap(path: _Path, model: Mapping[str, Any], format: str = ...,
                 overwrite: bool = ...) -> None: ...
def colmap_bundle_adjust(
    model: Mapping[str, Any],
    method: str = ...,
    tau: float = ...,
    max_iterations: int = ...,
    initial_scale: Optional[float] = ...,
    num_threads: int = ...,
    soft_l1_scale: float = ...,
    refine_focal_length: bool = ...,
    refine_principal_point: bool = ...,
    refine_extra_params: bool = ...,
    refine_extrinsics: bool = ...,
    fix_gauge: bool = ...,
    verbose: bool = ...,
    filter_outliers: bool = ...,
    callback: Optional[Callable[[Dict[str, Any]], Any]] = ...,
    linear_solver: str = ...,
    preconditioner: Optional[str] = ...,
) -> Bunch: ...
def synthetic_colmap_model(num_points: int = ..., pixel_noise: float = ...,
                           seed: int = ...) -> Bunch: ...
def corrupt_colmap_model(
    model: Mapping[str, Any],
    outlier_fraction: float = ...,
    outlier_magnitude: float = ...,
    min_outlier_offset: float = ...,
    rotation_perturbation: float = ...,
    translation_perturbation: float = ...,
    point_perturbation: float = ...,
    seed: int = ...,
) -> Tuple[Bunch, np.ndarray]: ...
def read_g2o(path: _Path) -> Bunch: ...
def write_g2o(path: _Path, graph: Mapping[str, Any], vertices: Optional[Any] = ...) -> None: ...
def chain_odometry(graph: Mapping[str, Any]) -> np.ndarray: ...
def optimize_pose_graph(
    graph: Mapping[str, Any],
    initial: Any = ...,
    method: str = ...,
    robust_edges: str = ...,
    max_iterations: int = ...,
    max_time: Optional[float] = ...,
    num_threads: int = ...,
    linear_solver: str = ...,
    initial_scale: float = ...,
    preconditioner: str = ...,
    step_linear_solver: str = ...,
    max_linear_solver_iterations: int = ...,
    eta: float = ...,
    dynamic_sparsity: bool = ...,
    threshold_rule: str = ...,
    callback: Optional[Callable[[Dict[str, Any]], Any]] = ...,
    sparse_linear_algebra_library: str = ...,
    subset_max_index_gap: int = ...,
) -> Bunch: ...
def synthetic_pose_graph(
    dimension: int = ...,
    num_poses: int = ...,
    seed: int = ...,
    outlier_fraction: float = ...,
    outlier_model: str = ...,
    outlier_seed: int = ...,
) -> Tuple[Bunch, np.ndarray]: ...
