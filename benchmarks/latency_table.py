#!/usr/bin/env python3
"""online_latency.md from cradle_online_benchmark's JSON output:

    python3 benchmarks/latency_table.py benchmarks/results/online_latency.json \
        > benchmarks/results/online_latency.md
"""
import json, sys, re, os
d = json.load(open(sys.argv[1]))
rows = {}
for b in d['benchmarks']:
    m = re.search(r'window:(\d+)/rate_hz:(\d+)/incremental:(\d)', b['name'])
    if not m: continue
    w, hz, inc = int(m.group(1)), int(m.group(2)), int(m.group(3))
    rows.setdefault((hz, w), {})[inc] = b
ctx = d['context']
print('# Online update latency\n')
load = ctx.get('load_avg', [])
print(f"Machine: {ctx['num_cpus']} cores ({ctx['mhz_per_cpu']} MHz), Linux, otherwise idle (load average {load[0]:.1f} at the start). Build type: Release (cradle); the Google Benchmark library is Debian's.\n" if load else f"Machine: {ctx['num_cpus']} cores\n")
print(f"Commit: {ctx.get('cradle_commit', 'unknown')}\n")
print('Command: `build/benchmarks/cradle_online_benchmark --benchmark_filter=BM_OnlineUpdate --benchmark_out=benchmarks/results/online_latency.json --benchmark_out_format=json`\n')
print('One `WindowEstimator::Update`, then `CalculateEstimate` of the newest sample with its 12x12 marginal covariance; 2000 consecutive updates after the window has filled and 200 more, timed in the thread\'s CPU time and replayed 5 times by fresh estimators: per update the least of the 5 (its own cost; what other processes took from one replay does not recur in all), and the percentiles are of those. *incremental*: the default update (kept factorization, fluid relinearization of at most the newest `max_relinearized_depth` = 20 samples; the share of updates that took the incremental path, and that reached the depth, are in the JSON). *full*: `estimator.incremental: false`, the window re-solved with at most 2 checked Gauss-Newton steps. *vs converged*: the incremental newest row against a window re-solved to convergence (20 steps) at every update, its worst column in that row\'s sigmas, the largest over the 2000 updates. *p99/p50*, *max/p50*: the incremental update\'s tail against its median.\n')
print('| data | window | incremental p50 / p90 / p99 / max (µs) | p99/p50, max/p50 | full re-solve p50 / p90 / p99 (µs) | vs converged, max (σ) |')
print('| --- | --- | --- | --- | --- | --- |')
def f(b): return f"{b['p50_us']:.0f} / {b['p90_us']:.0f} / {b['p99_us']:.0f}"
for (hz, w) in sorted(rows):
    r = rows[(hz, w)]
    i = r[1]
    label = '1 kHz' if hz == 1000 else f'{hz} Hz'
    tail = f"{i['p99_us'] / i['p50_us']:.1f}, {i['max_us'] / i['p50_us']:.1f}"
    print(f"| {label} | {w} | {f(i)} / {i['max_us']:.0f} | {tail} | {f(r[0])} | {i['vs_converged_max_sigma']:.3f} |")
