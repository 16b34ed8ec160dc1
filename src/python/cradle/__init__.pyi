"""cradle: how a two-link object held in both arms lies and slips, estimated from the
contact angles of the arms' tactile skins. Results equal the cradle tool's."""
from os import PathLike
from typing import (Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union,
                    overload)

import numpy as np
import numpy.typing as npt

_Mode = Literal["batch", "fixed-lag", "online", "direct"]
class Columns(Dict[str, npt.NDArray[Any]]):
    """A dict of numpy arrays, one per column (a log, a state file, an estimate), which shows itself as its length and column names."""

_Columns = Columns  # float64 columns; flags uint32
_Row = Dict[str, float]  # t, the state columns, their _std columns; flags an int
_Metrics = Dict[str, Dict[str, float]]  # count, non_finite, rmse, mean_nees, ...

__version__: str
FLAGS: Dict[str, int]
FORCE_FLAGS: Dict[str, int]
STATE_COLUMNS: List[str]

_OptionValue = Union[int, float, bool, str]

class EstimatorOptions:
    """The estimator settings: a model file's estimator: section, one attribute per key (window_size, motion_psd, ..., motion_model, incremental, estimate_theta_std). EstimatorOptions(**keys) starts from the defaults; a value the estimators refuse raises ValueError with the library's message (and is not kept), one of the wrong type TypeError. Also a mapping: options['window_size'], keys(), to_dict()."""
    def __init__(self, **keys: _OptionValue) -> None: ...
    window_size: int
    motion_psd: float
    initial_motion_psd: float
    link_motion_psd: float
    huber_width: float
    stuck_seconds: float
    position_constraint_std: float
    velocity_constraint_std: float
    slip_increment_std: float
    initial_rate_std: float
    initial_angle_std: float
    max_iterations: int
    max_iterations_per_update: int
    function_tolerance: float
    step_tolerance: float
    relinearize_threshold: float
    relinearize_skip: int
    max_relinearized_depth: int
    theta_std_warning_factor: float
    initial_acceleration_std: float
    batch_segment_samples: int
    batch_threads: int
    incremental: bool
    motion_model: Literal["auto", "constant-velocity", "constant-acceleration", "leave-one-out"]
    estimate_theta_std: bool
    def to_dict(self) -> Dict[str, _OptionValue]:
        """Every key and its value, as a plain dict."""
    def keys(self) -> List[str]:
        """The keys, in the order a model file lists them."""
    def __getitem__(self, key: str) -> _OptionValue: ...
    def __setitem__(self, key: str, value: _OptionValue) -> None: ...

_Options = Union[EstimatorOptions, Mapping[str, _OptionValue]]

class Model:
    """A model file: arm and link geometry, sensor noise, estimator settings (see load_model; the estimator settings can be changed)"""
    @property
    def arm_radius(self) -> float: ...
    @property
    def arm_offset(self) -> Tuple[float, float]: ...
    @property
    def link_lengths(self) -> Tuple[float, ...]:
        """The links' lengths (m): (a1, a2) for the paper's object, one per link for an object of N links."""
    @property
    def contacts(self) -> List[Dict[str, Any]]:
        """An object of N links' arms, one dict per contact in the log's column order: link (counted from 1), side, radius, offset, theta_std (its skin's stated std) and the calibration tolerances radius_std, offset_std, theta_bias_std; empty for the paper's object."""
    @property
    def theta_std(self) -> float: ...
    @property
    def skin_theta_std(self) -> Tuple[float, ...]:
        """Each skin's stated reading std (rad), one per arm: its own where the model gives one (sensor.arm_theta_std, a contact's theta_std), else theta_std."""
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
    def estimator(self) -> EstimatorOptions:
        """The model file's estimator: section, an EstimatorOptions that this model's estimates use: model.estimator.window_size = 20 changes it, model.estimator = EstimatorOptions(...) (or a dict) replaces it."""
    @estimator.setter
    def estimator(self, options: _Options) -> None: ...
    @property
    def has_object(self) -> bool: ...
    @property
    def slip_speed_threshold(self) -> float: ...

def load_model(path: str) -> Model:
    """Loads a model (or scenario) YAML file. A bad file raises ValueError 'FILE:LINE: problem'."""

def read_log(path: str, *, contacts: int = 2) -> _Columns:
    """Reads a tactile log (CSV): a dict of numpy arrays t, theta1, theta2 (NaN: no reading) and, when the file has them, x_rl, y_rl; with contacts=3 or 4 (an object on that many arms) theta3 and theta4 as well."""

def read_state(path: str) -> _Columns:
    """Reads a state file (a truth or an estimate): a dict of numpy arrays, one per column."""

def write_state(path: str, estimate: Mapping[str, npt.ArrayLike]) -> None:
    """Writes a state file (a dict of arrays as estimate() or read_state() returns: t, the state columns, optionally all their _std columns and flags) as the cradle tool writes it, atomically: a failed write leaves no file."""

def estimate_file(model: str, log: str, out: str, *, mode: _Mode = "batch",
                  window: Optional[int] = None,
                  options: Optional[_Options] = None) -> List[str]:
    """Estimates one log file into a state file, as `cradle estimate --model MODEL --log LOG --out OUT --mode MODE [--window N]` does: the same bytes, written atomically (a failure leaves no file and raises ValueError with the tool's message). Returns the warnings the tool would print (a list of str). Releases the GIL while it runs. options (an EstimatorOptions or a dict of estimator: keys) replaces the model file's estimator settings and window then sets window_size; a window with mode batch or direct raises ValueError, as the tool's usage error. A model of N links on M arms ('contacts:') reads the log's M theta columns and writes its layout's state file, as the tool does."""

def estimate(model: Model, t: npt.ArrayLike, theta1: npt.ArrayLike, theta2: npt.ArrayLike, *,
             mode: _Mode = "batch", window: Optional[int] = None,
             x_rl: Optional[npt.ArrayLike] = None,
             y_rl: Optional[npt.ArrayLike] = None, forces: bool = False,
             options: Optional[_Options] = None, theta3: Optional[npt.ArrayLike] = None,
             theta4: Optional[npt.ArrayLike] = None) -> _Columns:
    """Estimates every row of a log given as arrays (NaN: no reading), as `cradle estimate --mode MODE [--window N]` does: mode is batch, fixed-lag, online or direct; window overrides the model's estimator.window_size; x_rl, y_rl (both or neither) are the arm offset per row (NaN: keep the last). Returns a dict of numpy arrays: t, the state columns, their _std columns and flags. What the tool prints as warnings (a reading std far from the model's, batch joins beyond their tolerance) is issued as RuntimeWarning. forces=True (the model needs an 'object:' section) adds the columns of `cradle estimate --forces` with the same names (N1, N1_std, ..., mu2_required_std, p_slip1, p_slip2 when the object gives friction; inf: a contact that would open, NaN: a singular row) and their flags as force_flags. options (an EstimatorOptions or a dict of estimator: keys) replaces the model's estimator settings and window then sets window_size; a window with mode batch or direct raises ValueError, as the tool's usage error. A model of N links on M arms ('contacts:') takes theta3 (and theta4) for its arms beyond two and returns its layout's columns (joint{j}_x, joint{j}_y, phi{j}, each with _std), as `cradle estimate` writes them; forces=True takes a window mode on the person's layout (the forces of its two contacted links, the hanging links' weights as loads); on other layouts, in every mode, it adds the columns of their force file of M arms (N1..NM, F1..FM, mu1_required..muM_required, mu_least, mu_least_std; force_flags), as `cradle estimate --forces` writes it."""

def slip_events(estimate: Mapping[str, npt.ArrayLike], *, threshold: Optional[float] = None,
                model: Optional[Model] = None) -> List[Dict[str, Any]]:
    """The slip episodes of an estimate dict (with its _std columns), as `cradle estimate --events` writes them for the offline modes: a list of dicts, one per episode in the order they closed, with keys contact (1, 2), start, end, duration (s), peak_slip_rate, peak_slip_rate_std (m/s), distance, distance_std (m), distance_std_is_bound, peak_probability, open_at_end. threshold (m/s): the slip speed; None: the model's slip_speed_threshold when model is given, else 0.01."""

class WindowEstimator:
    """The online estimator, one sample at a time. One per thread."""
    def __init__(self, model: Model, window: Optional[int] = None, *,
                 options: Optional[_Options] = None, forces: bool = False,
                 events: bool = False) -> None:
        """forces=True (the model needs an 'object:' section) adds to each row of update() the columns of `cradle estimate --mode online --forces` (N1, ..., force_flags); events=True runs that mode's causal slip detector on each row (episodes(), finish()). A model of N links on M arms ('contacts:') gives its layout's columns, as `cradle estimate --mode online` writes them (update() takes theta3, theta4 for arms beyond two), and the newest sample's estimate only (estimate(i) and estimate_at raise ValueError); where its contacted part is not the paper's object (data/person.yaml's is), summary() has no costs, bounds, readings or restarts (ValueError before the first update) and one entry per skin in its motion prior's tuples, forces=True adds the columns of the force file of M arms (N1..NM, ..., mu_least, mu_least_std, force_flags) and events=True is refused on more than two arms."""
    def episodes(self) -> List[Dict[str, Any]]:
        """The slip episodes closed so far (events=True), as slip_events() gives them: what `cradle estimate --mode online --events` has written by this row."""
    def finish(self) -> List[Dict[str, Any]]:
        """At the end of a log: closes the episodes still open (open_at_end) and returns every episode, the whole of `cradle estimate --mode online --events`'s file."""
    def update(self, t: float, theta1: float, theta2: float, x_rl: float = ...,
               y_rl: float = ..., theta3: float = ..., theta4: float = ...) -> _Row:
        """Adds one sample (NaN: no reading; arm offset NaN: keep the last; theta3, theta4 the readings of arms 3 and 4 of an object on that many) and returns the newest sample's estimate as a dict (the keys of estimate()). A rejected sample raises ValueError and leaves the estimator as it was."""
    def estimate(self, i: Optional[int] = None) -> _Row:
        """The newest sample's estimate, or with i that of window sample i (0: the oldest), smoothed by the whole window."""
    def estimate_at(self, t: float, tolerance: float = ...) -> _Row:
        """The estimate of the window sample nearest to time t (s) within tolerance (s; default 1e-6, so a time computed as k * dt finds its sample), smoothed by the whole window. KeyError when no window sample is that close (it has left the window); ValueError for a negative tolerance."""
    @property
    def window_samples(self) -> int: ...
    @property
    def initialized(self) -> bool: ...
    def summary(self) -> Dict[str, Any]:
        """What the last update's solve did."""
    def reset(self) -> None:
        """Forgets every sample."""

_Path = Union[str, "PathLike[str]"]
_Episode = Dict[str, Any]  # contact, start, end, duration, ..., open_at_end

@overload
def simulate(scenario: str, seed: Optional[int] = None, *,
             forces: Literal[False] = False) -> Tuple[_Columns, _Columns]: ...
@overload
def simulate(scenario: str, seed: Optional[int] = None, *,
             forces: Literal[True]) -> Tuple[_Columns, _Columns, _Columns, Optional[List[_Episode]]]: ...
@overload
def simulate(scenario: str, seed: Optional[int] = None, *, forces: bool = False
             ) -> Union[Tuple[_Columns, _Columns],
                        Tuple[_Columns, _Columns, _Columns, Optional[List[_Episode]]]]:
    """Simulates a scenario file as `cradle simulate` does (seed: the scenario's if None). Returns
    (truth, log), dicts of numpy arrays. forces=True (the scenario needs an 'object:' section)
    returns (truth, log, true_forces, true_episodes) as `cradle simulate --forces-truth
    --events-truth` writes them: true_forces a dict of t and the force columns of estimate(...,
    forces=True) (every _std 0) with force_flags, true_episodes a list of episode dicts as
    slip_events() returns. A scenario of N links on M arms ('contacts:') returns its layout's
    truth columns and a log of t, theta1..thetaM; with forces=True, true_forces holds the force
    file of M arms' columns for a layout other than the person's, and true_episodes is None on
    more than two arms (slip episodes are of two contacts)."""

def write_forces(path: str, columns: Mapping[str, npt.ArrayLike]) -> None:
    """Writes a force file as `cradle estimate --forces` (or `cradle simulate --forces-truth`)
    writes it, byte for byte, atomically (a failed write leaves no file), through the output
    checks of write_state. columns: a dict with t, the force columns (N1, N1_std, ...,
    mu2_required_std, and p_slip1, p_slip2 both or neither) and force_flags, as estimate(...,
    forces=True) or simulate(..., forces=True) return; other keys are ignored. Columns with
    mu_least (an object on M arms: N1..NM, F1..FM, mu1_required..muM_required, mu_least,
    mu_least_std, force_flags) write the force file of M arms."""

def write_slip_events(path: str, episodes: Sequence[Mapping[str, Any]]) -> None:
    """Writes a slip-event file as `cradle estimate --events` (or `cradle simulate --events-truth`)
    writes it, byte for byte, atomically, through the output checks of write_state. episodes: a
    list of episode dicts as slip_events(), WindowEstimator.finish() or simulate(...,
    forces=True) return."""

def evaluate(truth: Mapping[str, npt.ArrayLike],
             estimate: Mapping[str, npt.ArrayLike]) -> Dict[str, _Metrics]:
    """Errors of an estimate against a truth, as `cradle evaluate --json`: {'groups': {name: metrics}, 'columns': {name: metrics}}, metrics being count, non_finite, rmse, mean_nees, coverage_2sigma, consistency_count (NaN where the estimate has no _std columns)."""

def evaluate_forces(truth: Union[_Path, Mapping[str, npt.ArrayLike]],
                    estimate: Union[_Path, Mapping[str, npt.ArrayLike]]) -> Dict[str, Any]:
    """Scores estimated forces against the true ones, as `cradle evaluate --forces-truth TRUTH
    --forces ESTIMATE --json` does under 'forces': {'rows': int, 'skipped': {'singular',
    'opening', 'non_finite'}, 'groups': {name: metrics}, 'columns': {name: metrics}} (groups N,
    F, mu_required, forces; columns N1, N2, F1, F2, mu1_required, mu2_required). Each of truth
    and estimate is a force file's path or force columns (a dict as simulate(..., forces=True)
    or estimate(..., forces=True) return). A bad file raises ValueError 'FILE:LINE: problem'."""

def evaluate_slip_events(truth: Union[_Path, Sequence[Mapping[str, Any]]],
                         estimate: Union[_Path, Sequence[Mapping[str, Any]]],
                         log_duration: Optional[float] = None, *,
                         truth_state: Optional[Union[_Path, Mapping[str, npt.ArrayLike]]] = None,
                         min_duration: float = 0.2) -> Dict[str, Any]:
    """Scores estimated slip episodes against the true ones, as `cradle evaluate --events-truth
    TRUTH --events ESTIMATE --json` does under 'events': a dict with hits, hit_rate,
    false_episodes, false_per_minute, onset_delay_median_s, onset_delay_max_s, merged_onsets,
    distance_rmse_m, ... and the per-hit lists onset_delays_s and distance_errors_m. Each of
    truth and estimate is a slip-event file's path or a list of episode dicts (slip_events(),
    simulate(..., forces=True)). The false-episode rate is per minute of log_duration (s), or,
    as the tool takes it, of the time span of truth_state (the state truth: its path or columns,
    last t - first t); give one of the two. min_duration (s): the true episodes longer than it
    are scored (--min-episode-duration)."""

def estimate_output_path(log: Union[str, "PathLike[str]"],
                         out_dir: Union[str, "PathLike[str]"]) -> str:
    """The file estimate_files writes for log in out_dir: out_dir/STEM_estimate.csv, STEM
    being the log's file name without its last extension (runs/day1.csv ->
    out_dir/day1_estimate.csv)."""

def estimate_manifest_path(output: Union[str, "PathLike[str]"]) -> str:
    """The manifest estimate_files writes beside an output file: OUTPUT.manifest.json
    (out_dir/day1_estimate.csv.manifest.json), which records what the output was made
    from."""

def estimate_files(logs: Sequence[Union[str, "PathLike[str]"]],
                   model: Union[str, "PathLike[str]"],
                   out_dir: Union[str, "PathLike[str]"],
                   mode: _Mode = "batch",
                   window: Optional[int] = None,
                   client: Optional[Any] = None,
                   skip_existing: bool = True,
                   threads: Optional[int] = None,
                   options: Optional[_Options] = None) -> Dict[str, str]:
    """Estimates every log file in logs with the model file model, one task per log, and
    writes each estimate to estimate_output_path(log, out_dir) (out_dir/STEM_estimate.csv),
    byte for byte what `cradle estimate --model MODEL --log LOG --out OUT --mode MODE
    [--window N]` writes, atomically (a failed log leaves no file), and beside it a
    manifest (estimate_manifest_path) recording the SHA-256 of the log, the model file
    and the output, mode, window, options and the cradle version. options (an
    EstimatorOptions or a dict of estimator: keys) replaces the model file's estimator:
    section. With client (a dask.distributed Client, local or a cluster's) the tasks
    run on its workers, which need cradle installed and must see model, the logs and
    out_dir at the same paths; otherwise on a thread pool of threads threads (default:
    one per core). With skip_existing, a log whose output's manifest matches the log's and the
    model's present bytes, these settings and the output itself is not estimated again;
    any other is. An output that would be one of the logs or the model is refused.
    Returns a dict log -> "written", "skipped" or the error's message (the log's other
    problems never raise); the tool's warnings are issued as RuntimeWarning."""
