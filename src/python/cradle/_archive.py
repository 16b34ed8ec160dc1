"""Estimates of whole archives of log files: one task per log, on a
concurrent.futures thread pool (estimate_file releases the GIL) or on the
workers of a dask.distributed Client. Each task calls estimate_file, which is
`cradle estimate` without the console, so every output file holds the tool's
bytes; a task that fails leaves no file and is reported by the log's name.
"""
import concurrent.futures
import os
import warnings

from . import _cradle

MODES = ("batch", "fixed-lag", "online", "direct")
OUTPUT_SUFFIX = "_estimate.csv"


def estimate_output_path(log, out_dir):
    """The file estimate_files writes for log in out_dir: out_dir/STEM_estimate.csv, STEM
    being the log's file name without its last extension (runs/day1.csv ->
    out_dir/day1_estimate.csv)."""
    stem = os.path.splitext(os.path.basename(os.fspath(log)))[0]
    return os.path.join(os.fspath(out_dir), stem + OUTPUT_SUFFIX)


def _estimate_one(model, log, out, mode, window, skip_existing):
    """One log: (status, warnings), status being "written", "skipped" or the error's
    message. Runs on a pool thread or a Dask worker; never raises."""
    try:
        if skip_existing and os.path.exists(out):
            return "skipped", []
        out_dir = os.path.dirname(out)
        if out_dir:
            os.makedirs(out_dir, exist_ok=True)
        found = _cradle.estimate_file(model, log, out, mode=mode, window=window)
        return "written", list(found)
    except Exception as error:  # one bad log must not stop the others
        return _message(error), []


def _message(error):
    text = str(error)
    if isinstance(error, ValueError) and text:
        return text  # the library's "FILE:LINE: problem"
    return f"{type(error).__name__}: {text}" if text else type(error).__name__


def estimate_files(logs, model, out_dir, mode="batch", window=None, client=None,
                   skip_existing=True, threads=None):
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
    if isinstance(logs, (str, bytes, os.PathLike)):
        raise TypeError("logs: expected a sequence of log file paths, got one path")
    if not isinstance(model, (str, os.PathLike)):
        raise TypeError("model: expected the model file's path (each task loads it), got "
                        + type(model).__name__)
    if mode not in MODES:
        raise ValueError(f"mode '{mode}': expected batch, fixed-lag, online or direct")
    if window is not None and mode not in ("online", "fixed-lag"):
        raise ValueError(f"window applies to mode online and fixed-lag, not {mode}")
    model = os.fspath(model)
    names = [os.fspath(log) for log in logs]
    summary = {}
    tasks = []  # (name, output)
    first_with = {}
    seen = set()
    for name in names:
        if name in seen:
            continue  # listed twice: estimated once
        seen.add(name)
        out = estimate_output_path(name, out_dir)
        if out in first_with:
            summary[name] = f"{name}: its output {out} is that of {first_with[out]} as well"
            continue
        first_with[out] = name
        tasks.append((name, out))

    arguments = [(model, name, out, mode, window, skip_existing) for name, out in tasks]
    if client is not None:
        results = _run_on_client(client, arguments)
    else:
        results = _run_on_threads(arguments, threads)

    for (name, _), (status, found) in zip(tasks, results):
        summary[name] = status
        for warning in found:
            warnings.warn(warning, RuntimeWarning, stacklevel=2)
    return {name: summary[name] for name in dict.fromkeys(names)}


def _run_on_threads(arguments, threads):
    if not arguments:
        return []
    workers = threads or os.cpu_count() or 1
    with concurrent.futures.ThreadPoolExecutor(max_workers=min(workers, len(arguments))) as pool:
        futures = [pool.submit(_estimate_one, *a) for a in arguments]
        return [future.result() for future in futures]


def _run_on_client(client, arguments):
    if not arguments:
        return []
    columns = [list(column) for column in zip(*arguments)]
    futures = client.map(_estimate_one, *columns, pure=False)
    results = []
    try:
        for future in futures:
            try:
                results.append(future.result())
            except Exception as error:  # the task did not run: a lost worker, no cradle there
                results.append((_message(error), []))
    finally:
        client.cancel(futures)
    return results
