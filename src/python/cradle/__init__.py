"""cradle: how a two-link object held in both arms lies and slips, estimated from the
contact angles of the arms' tactile skins. Results equal the cradle tool's.

The functions and classes are those of the extension ``cradle._cradle``;
``estimate_files`` (from ``cradle._archive``) estimates many log files at once
on a thread pool or a Dask cluster.
"""
from ._cradle import (
    FLAGS,
    FORCE_FLAGS,
    Columns,
    STATE_COLUMNS,
    EstimatorOptions,
    Model,
    WindowEstimator,
    __version__,
    estimate,
    estimate_file,
    evaluate,
    evaluate_forces,
    evaluate_slip_events,
    load_model,
    read_log,
    read_state,
    simulate,
    slip_events,
    write_forces,
    write_slip_events,
    write_state,
)
from ._archive import estimate_files, estimate_manifest_path, estimate_output_path

# Shown as cradle.Model and so on, where users find them.
for _class in (EstimatorOptions, Model, WindowEstimator):
    _class.__module__ = __name__
del _class

__all__ = [
    "FLAGS",
    "FORCE_FLAGS",
    "Columns",
    "STATE_COLUMNS",
    "EstimatorOptions",
    "Model",
    "WindowEstimator",
    "__version__",
    "estimate",
    "estimate_file",
    "estimate_files",
    "estimate_manifest_path",
    "estimate_output_path",
    "evaluate",
    "evaluate_forces",
    "evaluate_slip_events",
    "load_model",
    "read_log",
    "read_state",
    "simulate",
    "slip_events",
    "write_forces",
    "write_slip_events",
    "write_state",
]
