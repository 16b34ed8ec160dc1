"""cradle: how a two-link object held in both arms lies and slips, estimated from the
contact angles of the arms' tactile skins. Results equal the cradle tool's."""
from os import PathLike
from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Mode = Literal["batch", "fixed-lag", "online", "direct"]
_Columns = Dict[str, npt.NDArray[Any]]  # float64 columns; flags uint32
_Row = Dict[str, float]  # t, the state columns, their _std columns; flags an int
_Metrics = Dict[str, Dict[str, float]]  # count, non_finite, rmse, mean_nees, ...

__version__: str
FLAGS: Dict[str, int]
FORCE_FLAGS: Dict[str, int]
STATE_COLUMNS: List[str]

class Model:
    """A model file: arm and link geometry, sensor noise, estimator settings (read-only; see load_model)"""
    @property
    def arm_radius(self) -> float: ...
    @property
    def arm_offset(self) -> Tuple[float, float]: ...
    @property
    def link_lengths(self) -> Tuple[float, float]: ...
    @property
    def theta_std(self) -> float: ...
    @property
    def taxel_pitch(self) -> float: ...
    @property
    def min_abs_sin(self) -> float: ...
    @property
    def arm_radius_std(self) -> float: ...
    @property
    def arm_offset_std(self) -> Tuple[float, float]: ...
    @property
    def theta_bias_std(self) -> float: ...
    @property
    def estimator(self) -> Dict[str, Any]: ...
    @property
    def has_object(self) -> bool: ...
    @property
    def slip_speed_threshold(self) -> float: ...

def load_model(path: str) -> Model:
    """Loads a model (or scenario) YAML file. A bad file raises ValueError 'FILE:LINE: problem'."""

def read_log(path: str) -> _Columns:
    """Reads a tactile log (CSV): a dict of numpy arrays t, theta1, theta2 (NaN: no reading) and, when the file has them, x_rl, y_rl."""

def read_state(path: str) -> _Columns:
    """Reads a state file (a truth or an estimate): a dict of numpy arrays, one per column."""

def write_state(path: str, estimate: Mapping[str, npt.ArrayLike]) -> None:
    """Writes a state file (a dict of arrays as estimate() or read_state() returns: t, the state columns, optionally all their _std columns and flags) as the cradle tool writes it, atomically: a failed write leaves no file."""

def estimate_file(model: str, log: str, out: str, *, mode: _Mode = "batch",
                  window: Optional[int] = None) -> List[str]:
    """Estimates one log file into a state file, as `cradle estimate --model MODEL --log LOG --out OUT --mode MODE [--window N]` does: the same bytes, written atomically (a failure leaves no file and raises ValueError with the tool's message). Returns the warnings the tool would print (a list of str). Releases the GIL while it runs."""

def estimate(model: Model, t: npt.ArrayLike, theta1: npt.ArrayLike, theta2: npt.ArrayLike, *,
             mode: _Mode = "batch", window: Optional[int] = None,
             x_rl: Optional[npt.ArrayLike] = None,
             y_rl: Optional[npt.ArrayLike] = None, forces: bool = False) -> _Columns:
    """Estimates every row of a log given as arrays (NaN: no reading), as `cradle estimate --mode MODE [--window N]` does: mode is batch, fixed-lag, online or direct; window overrides the model's estimator.window_size; x_rl, y_rl (both or neither) are the arm offset per row (NaN: keep the last). Returns a dict of numpy arrays: t, the state columns, their _std columns and flags. What the tool prints as warnings (a reading std far from the model's, batch joins beyond their tolerance) is issued as RuntimeWarning. forces=True (the model needs an 'object:' section) adds the columns of `cradle estimate --forces` with the same names (N1, N1_std, ..., mu2_required_std, p_slip1, p_slip2 when the object gives friction; inf: a contact that would open, NaN: a singular row) and their flags as force_flags."""

def slip_events(estimate: Mapping[str, npt.ArrayLike], *, threshold: Optional[float] = None,
                model: Optional[Model] = None) -> List[Dict[str, Any]]:
    """The slip episodes of an estimate dict (with its _std columns), as `cradle estimate --events` writes them for the offline modes: a list of dicts, one per episode in the order they closed, with keys contact (1, 2), start, end, duration (s), peak_slip_rate, peak_slip_rate_std (m/s), distance, distance_std (m), distance_std_is_bound, peak_probability, open_at_end. threshold (m/s): the slip speed; None: the model's slip_speed_threshold when model is given, else 0.01."""

class WindowEstimator:
    """The online estimator, one sample at a time. One per thread."""
    def __init__(self, model: Model, window: Optional[int] = None) -> None: ...
    def update(self, t: float, theta1: float, theta2: float, x_rl: float = ...,
               y_rl: float = ...) -> _Row:
        """Adds one sample (NaN: no reading; arm offset NaN: keep the last) and returns the newest sample's estimate as a dict (the keys of estimate()). A rejected sample raises ValueError and leaves the estimator as it was."""
    def estimate(self, i: Optional[int] = None) -> _Row:
        """The newest sample's estimate, or with i that of window sample i (0: the oldest), smoothed by the whole window."""
    @property
    def window_samples(self) -> int: ...
    @property
    def initialized(self) -> bool: ...
    def summary(self) -> Dict[str, Any]:
        """What the last update's solve did."""
    def reset(self) -> None:
        """Forgets every sample."""

def simulate(scenario: str, seed: Optional[int] = None) -> Tuple[_Columns, _Columns]:
    """Simulates a scenario file as `cradle simulate` does (seed: the scenario's if None). Returns (truth, log), dicts of numpy arrays."""

def evaluate(truth: Mapping[str, npt.ArrayLike],
             estimate: Mapping[str, npt.ArrayLike]) -> Dict[str, _Metrics]:
    """Errors of an estimate against a truth, as `cradle evaluate --json`: {'groups': {name: metrics}, 'columns': {name: metrics}}, metrics being count, non_finite, rmse, mean_nees, coverage_2sigma, consistency_count (NaN where the estimate has no _std columns)."""

def evaluate_forces(truth: Union[str, "PathLike[str]"],
                    estimate: Union[str, "PathLike[str]"]) -> Dict[str, Any]:
    """Scores a force file against the true one (file paths), as `cradle evaluate --forces-truth TRUTH --forces ESTIMATE --json` does under 'forces': {'rows': int, 'skipped': {'singular', 'opening', 'non_finite'}, 'groups': {name: metrics}, 'columns': {name: metrics}} (groups N, F, mu_required, forces; columns N1, N2, F1, F2, mu1_required, mu2_required). A bad file raises ValueError 'FILE:LINE: problem'."""

def evaluate_slip_events(truth: Union[str, "PathLike[str]"],
                         estimate: Union[str, "PathLike[str]"], log_duration: float, *,
                         min_duration: float = 0.2) -> Dict[str, Any]:
    """Scores a slip-event file against the true one (file paths), as `cradle evaluate --events-truth TRUTH --events ESTIMATE --json` does under 'events': a dict with hits, hit_rate, false_episodes, false_per_minute, onset_delay_median_s, onset_delay_max_s, merged_onsets, distance_rmse_m, ... and the per-hit lists onset_delays_s and distance_errors_m. log_duration (s): what the false-episode rate is over (the tool takes the truth's span); min_duration (s): the true episodes scored."""

def estimate_output_path(log: Union[str, "PathLike[str]"],
                         out_dir: Union[str, "PathLike[str]"]) -> str:
    """The file estimate_files writes for log in out_dir: out_dir/STEM_estimate.csv, STEM
    being the log's file name without its last extension (runs/day1.csv ->
    out_dir/day1_estimate.csv)."""

def estimate_files(logs: Sequence[Union[str, "PathLike[str]"]],
                   model: Union[str, "PathLike[str]"],
                   out_dir: Union[str, "PathLike[str]"],
                   mode: _Mode = "batch",
                   window: Optional[int] = None,
                   client: Optional[Any] = None,
                   skip_existing: bool = True,
                   threads: Optional[int] = None) -> Dict[str, str]:
    """Estimates every log file in logs with the model file model, one task per log, and
    writes each estimate to estimate_output_path(log, out_dir) (out_dir/STEM_estimate.csv),
    byte for byte what `cradle estimate --model MODEL --log LOG --out OUT --mode MODE
    [--window N]` writes, atomically (a failed log leaves no file). With client (a
    dask.distributed Client, local or a cluster's) the tasks run on its workers, which
    need cradle installed and must see model, the logs and out_dir at the same paths;
    otherwise on a thread pool of threads threads (default: one per core). With
    skip_existing, a log whose output file exists is not estimated again. Returns a dict
    log -> "written", "skipped" or the error's message (the log's other problems never
    raise); the tool's warnings are issued as RuntimeWarning."""
