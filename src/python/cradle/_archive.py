"""Estimates of whole archives of log files: one task per log, on a
concurrent.futures thread pool (estimate_file releases the GIL) or on the
workers of a dask.distributed Client. Each task calls estimate_file, which is
`cradle estimate` without the console, so every output file holds the tool's
bytes; a task that fails leaves no file and is reported by the log's name.
"""
import concurrent.futures
import hashlib
import json
import os
import stat
import warnings

from . import _cradle

OUTPUT_SUFFIX = "_estimate.csv"
MANIFEST_SUFFIX = ".manifest.json"
MANIFEST_FORMAT = 1


def estimate_output_path(log, out_dir):
    """The file estimate_files writes for log in out_dir: out_dir/STEM_estimate.csv, STEM
    being the log's file name without its last extension (runs/day1.csv ->
    out_dir/day1_estimate.csv)."""
    stem = os.path.splitext(os.path.basename(os.fspath(log)))[0]
    return os.path.join(os.fspath(out_dir), stem + OUTPUT_SUFFIX)


def estimate_manifest_path(output):
    """The manifest estimate_files writes beside an output file: OUTPUT.manifest.json
    (out_dir/day1_estimate.csv.manifest.json), which records what the output was made
    from."""
    return os.fspath(output) + MANIFEST_SUFFIX


def _is_regular_file(path):
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        return False


def _digest(path):
    """The SHA-256 of a regular file's bytes as hex, or None when it is not one or cannot
    be read (a FIFO is never opened: reading it would wait for a writer, or drain it)."""
    if not _is_regular_file(path):
        return None
    sha = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                sha.update(block)
    except OSError:
        return None
    return sha.hexdigest()


def _settings(mode, window, options):
    """What an output depends on besides the log's and the model file's bytes."""
    return {"cradle_version": _cradle.__version__, "mode": mode, "window": window,
            "options": options}


def _is_current(out, manifest, log, model, settings):
    """Whether out was made by this version from log's and model's present bytes with
    these settings, and is as it was written (its manifest says so)."""
    if not _is_regular_file(manifest):
        return False
    try:
        with open(manifest) as f:
            record = json.load(f)
    except (OSError, ValueError):
        return False
    if not isinstance(record, dict) or record.get("format") != MANIFEST_FORMAT:
        return False
    if any(record.get(key) != value for key, value in settings.items()):
        return False
    return (record.get("log_sha256") == _digest(log) is not None
            and record.get("model_sha256") == _digest(model) is not None
            and record.get("output_sha256") == _digest(out) is not None)


def _estimate_one(model, log, out, mode, window, options, skip_existing):
    """One log: (status, warnings), status being "written", "skipped" or the error's
    message. Runs on a pool thread or a Dask worker; never raises."""
    try:
        manifest = estimate_manifest_path(out)
        settings = _settings(mode, window, options)
        out_dir = os.path.dirname(out)
        if out_dir:
            os.makedirs(out_dir, exist_ok=True)
        # The tool's checks before anything is read: neither output may be an input, a
        # FIFO or a directory.
        _cradle._check_outputs([("model", model), ("log", log)],
                               [("out", out), ("manifest", manifest)])
        for what, path in (("log", log), ("model", model)):
            if os.path.exists(path) and not _is_regular_file(path):
                raise ValueError(f"{what} {path}: not a regular file; estimate_files hashes "
                                 "each log and the model for the manifest (estimate_file "
                                 "reads a FIFO)")
        if skip_existing and _is_current(out, manifest, log, model, settings):
            return "skipped", []
        log_before, model_before = _digest(log), _digest(model)
        # No manifest while the output is replaced: an interrupted run leaves an
        # output without one, which the next run makes again.
        if os.path.lexists(manifest):
            os.remove(manifest)
        found = _cradle.estimate_file(model, log, out, mode=mode, window=window,
                                      options=options)
        # Files that changed while they were read: no manifest, made again next time.
        if (log_before is not None and log_before == _digest(log)
                and model_before is not None and model_before == _digest(model)):
            record = {"format": MANIFEST_FORMAT, "log": log, "log_sha256": log_before,
                      "model": model, "model_sha256": model_before, **settings,
                      "output_sha256": _digest(out)}
            _cradle._write_file_atomically(manifest, json.dumps(record, indent=1) + "\n")
        return "written", list(found)
    except Exception as error:  # one bad log must not stop the others
        return _message(error), []


def _message(error):
    text = str(error)
    if isinstance(error, ValueError) and text:
        return text  # the library's "FILE:LINE: problem"
    return f"{type(error).__name__}: {text}" if text else type(error).__name__


def _plain_options(options):
    """options as the plain dict the tasks get and the manifests record (every
    estimator: key), checked here once; None: each model file's own."""
    if options is None:
        return None
    if not isinstance(options, _cradle.EstimatorOptions):
        options = _cradle.EstimatorOptions(**dict(options))
    return options.to_dict()


def estimate_files(logs, model, out_dir, mode="batch", window=None, client=None,
                   skip_existing=True, threads=None, options=None):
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
    if isinstance(logs, (str, bytes, os.PathLike)):
        raise TypeError("logs: expected a sequence of log file paths, got one path")
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise ValueError(f"out_dir {os.fspath(out_dir)}: not a directory")
    if not isinstance(model, (str, os.PathLike)):
        raise TypeError("model: expected the model file's path (each task loads it), got "
                        + type(model).__name__)
    if not isinstance(mode, str):
        raise TypeError("mode: expected a str, got " + type(mode).__name__)
    _cradle._check_usage(mode, window)
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):
        raise ValueError(f"threads: {threads!r} must be a whole number >= 1 (None: one per "
                         "core)")
    options = _plain_options(options)
    model = os.fspath(model)
    names = [os.fspath(log) for log in logs]
    inputs = [("model", model)] + [("log", name) for name in dict.fromkeys(names)]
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
        try:  # no output may be another log of the run, nor the model
            _cradle._check_outputs_are_not_inputs(inputs, [("out", out), ("manifest",
                                                           estimate_manifest_path(out))])
        except ValueError as error:
            summary[name] = f"{name}: {error}"
            continue
        first_with[out] = name
        tasks.append((name, out))

    arguments = [(model, name, out, mode, window, options, skip_existing)
                 for name, out in tasks]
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
