#!/usr/bin/env bash
# Prints a SHA-256 digest of every estimate a build makes of a fixed set of
# inputs: both bundled logs in every mode, a 60 s, 1 kHz log online and
# batch, and the accuracy benchmark's table (its timing column left out).
# A change meant to keep every output byte-identical runs this on the build
# before and the build after and compares the two listings:
#
#   benchmarks/output_digests.sh build-before > before.txt
#   benchmarks/output_digests.sh build-after > after.txt
#   diff before.txt after.txt && echo identical
#
# Takes about two minutes (--quick: the bundled logs only, a few seconds).
set -euo pipefail
build=${1:?usage: output_digests.sh BUILD_DIR [--quick]}
quick=${2:-}
here=$(cd "$(dirname "$0")/.." && pwd)
tool="$build/cradle"
[[ -x $tool ]] || { echo "output_digests.sh: no tool at $tool" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

digest() { sha256sum "$1" | cut -d' ' -f1; }

for sample in sample sample_async; do
  for mode in batch fixed-lag online direct; do
    "$tool" estimate --model "$here/data/$sample.yaml" --log "$here/data/${sample}_log.csv" \
      --out "$work/est.csv" --mode "$mode" --quiet
    echo "$sample $mode $(digest "$work/est.csv")"
  done
done
[[ $quick == --quick ]] && exit 0

# The bundled sample's motion at 1 kHz for 60 s.
sed -e 's/^  duration: .*/  duration: 60.0/' -e 's/{rate: 100}/{rate: 1000}/' \
  "$here/data/sample.yaml" > "$work/long.yaml"
"$tool" simulate --scenario "$work/long.yaml" --truth "$work/long_truth.csv" --log "$work/long_log.csv"
echo "long-1kHz log $(digest "$work/long_log.csv")"
for mode in online batch; do
  "$tool" estimate --model "$work/long.yaml" --log "$work/long_log.csv" --out "$work/est.csv" \
    --mode "$mode" --quiet
  echo "long-1kHz $mode $(digest "$work/est.csv")"
done

"$build/benchmarks/cradle_accuracy_benchmark" --out "$work/accuracy" > /dev/null
# Everything but the comment lines (machine, command) and the seconds column.
python3 - "$work/accuracy/accuracy.csv" "$work/accuracy.csv" <<'PY'
import csv, sys
rows = [r for r in csv.reader(l for l in open(sys.argv[1], encoding="utf-8") if not l.startswith("#"))]
drop = rows[0].index("seconds")
with open(sys.argv[2], "w", newline="", encoding="utf-8") as out:
    csv.writer(out).writerows([c for i, c in enumerate(r) if i != drop] for r in rows)
PY
echo "accuracy-benchmark $(digest "$work/accuracy.csv")"
