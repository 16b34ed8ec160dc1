#!/usr/bin/env bash
# The Quick start's main job, after the build: estimates the bundled sample
# log (batch: the whole log as one least-squares problem), prints the
# estimate's errors against the sample's ground truth, and draws the figures
# of both into sample_figures/.
set -euo pipefail
cd "$(dirname "$0")/.."
build/cradle estimate --model data/sample.yaml --log data/sample_log.csv \
  --out sample_estimate.csv --mode batch
build/cradle evaluate --truth data/sample_truth.csv --estimate sample_estimate.csv
build/cradle plot --model data/sample.yaml --truth data/sample_truth.csv \
  --estimate sample_estimate.csv --label batch --out sample_figures
