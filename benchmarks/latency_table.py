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
print('Command: `build/benchmarks/cradle_online_benchmark --benchmark_out=benchmarks/results/online_latency.json --benchmark_out_format=json`\n')
print('One `WindowEstimator::Update`, then `CalculateEstimate` of the newest sample with its 12x12 marginal covariance (the state has the angular accelerations since the motion-prior change); 2000 consecutive updates after the window has filled and 200 more; the percentiles are of single updates. *incremental*: the default update (kept factorization, fluid relinearization; the share of updates that took the incremental path is in the JSON). *full*: `estimator.incremental: false`, the window re-solved with at most 2 checked Gauss-Newton steps. Distribution per case (p50, p90, p99, max) in `online_latency.json`.\n')
print('| data | window | incremental p50 / p90 / p99 (µs) | full re-solve p50 / p90 / p99 (µs) |')
print('| --- | --- | --- | --- |')
def f(b): return f"{b['p50_us']:.0f} / {b['p90_us']:.0f} / {b['p99_us']:.0f}"
for (hz, w) in sorted(rows):
    r = rows[(hz, w)]
    label = '1 kHz' if hz == 1000 else f'{hz} Hz'
    print(f"| {label} | {w} | {f(r[1])} | {f(r[0])} |")
