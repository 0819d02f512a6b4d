# Type stubs of the compiled module ceres_asker._core (python/src/core.cc).
# Private: use ceres_asker.least_squares.
from typing import Any, Callable, Dict, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
ceres_version: str

def solve(
    fun: Callable[[npt.NDArray[np.float64]], npt.NDArray[np.float64]],
    jac: Callable[[npt.NDArray[np.float64], npt.NDArray[np.float64]], npt.NDArray[np.float64]],
    x0: npt.NDArray[np.float64],
    f0: npt.NDArray[np.float64],
    lower: npt.NDArray[np.float64],
    upper: npt.NDArray[np.float64],
    loss: Union[str, Callable[[npt.NDArray[np.float64]], Any]],
    f_scale: float,
    method: str,
    max_iterations: int,
    max_time: float,
    ftol: float,
    xtol: float,
    gtol: float,
    verbose: int,
    num_threads: int,
    options: Dict[str, Any],
    callback: Optional[Callable[[Dict[str, Any]], Any]],
    sparsity: Optional[Dict[str, npt.NDArray[np.int32]]] = ...,
    j0: Optional[npt.NDArray[np.float64]] = ...,
) -> Dict[str, Any]: ...

def robust_cost(
    f: npt.NDArray[np.float64], loss: str, f_scale: float
) -> Tuple[float, npt.NDArray[np.float64]]: ...

# The problem families (bal.cc, colmap.cc, pose_graph.cc); private: use
# ceres_asker.bundle_adjust, read_colmap, optimize_pose_graph, ...
def read_bal(path: str) -> Dict[str, Any]: ...
def write_bal(path: str, cameras: Any, points: Any, camera_index: Any,
              point_index: Any, observations: Any) -> Dict[str, Any]: ...
def bundle_adjust(cameras: Any, points: Any, camera_index: Any, point_index: Any,
                  observations: Any, camera_model: str, method: str, loss: str,
                  tau: float, max_iterations: int, num_threads: int,
                  linear_solver: str, fix_intrinsics: bool,
                  function_tolerance: float, gnc_levels: int,
                  initial_weight_floor: float, reference: bool,
                  preconditioner: str = ..., step_linear_solver: str = ...,
                  final_irls_iterations: int = ..., initial_lambda: float = ...,
                  relative_damping_floor: float = ...,
                  progress: bool = ...,
                  callback: Any = ..., half_h: int = ...) -> Dict[str, Any]: ...
def synthetic_bal_scene(num_cameras: int, num_points: int,
                        observation_probability: float, pixel_noise: float,
                        outlier_fraction: float, outlier_magnitude: float,
                        min_outlier_offset: float, focal: float,
                        camera_rotation_perturbation: float,
                        camera_translation_perturbation: float,
                        point_perturbation: float, seed: int) -> Tuple[Any, Any, Any]: ...
def read_colmap(dir: str, format: str) -> Dict[str, Any]: ...
def write_colmap(dir: str, model: Dict[str, Any], format: str, overwrite: bool) -> None: ...
def write_synthetic_colmap_model(dir: str, format: str, num_points: int, seed: int) -> None: ...
def colmap_models_equal(a: str, b: str) -> bool: ...
def synthetic_colmap_model(num_points: int, pixel_noise: float, seed: int) -> Dict[str, Any]: ...
def colmap_bundle_adjust(model: Dict[str, Any], method: str, tau: float,
                         soft_l1_scale: float, max_iterations: int,
                         initial_scale: float, num_threads: int,
                         refine_focal_length: bool, refine_principal_point: bool,
                         refine_extra_params: bool, refine_extrinsics: bool,
                         fix_gauge: bool, progress: bool,
                         reference: bool,
                         filter_outliers: bool = ...,
                         callback: Any = ..., linear_solver: str = ...,
                         preconditioner: str = ...) -> Dict[str, Any]: ...
def corrupt_colmap_model(model: Dict[str, Any], outlier_fraction: float,
                         outlier_magnitude: float, min_outlier_offset: float,
                         rotation_perturbation: float,
                         translation_perturbation: float,
                         point_perturbation: float, seed: int) -> Tuple[Dict[str, Any], Any]: ...
def read_g2o(path: str) -> Dict[str, Any]: ...
def write_g2o(path: str, graph: Dict[str, Any], vertices: Any) -> None: ...
def chain_odometry(graph: Dict[str, Any]) -> npt.NDArray[np.float64]: ...
def optimize_pose_graph(graph: Dict[str, Any], initial: Any, method: str,
                        robust_edges: str, max_iterations: int, max_time: float,
                        num_threads: int, linear_solver: str,
                        initial_scale: float, reference: bool,
                        preconditioner: str = ..., step_linear_solver: str = ...,
                        max_linear_solver_iterations: int = ..., eta: float = ...,
                        dynamic_sparsity: bool = ...,
                        threshold_rule: str = ...,
                        callback: Any = ...,
                        sparse_linear_algebra_library: str = ...,
                        subset_max_index_gap: int = ...) -> Dict[str, Any]: ...
def synthetic_pose_graph(dimension: int, num_poses: int, seed: int,
                         outlier_fraction: float, outlier_model: str,
                         outlier_seed: int) -> Tuple[Dict[str, Any], Any]: ...
