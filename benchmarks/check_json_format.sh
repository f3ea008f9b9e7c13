#!/usr/bin/env bash
# Runs a Google Benchmark binary with --benchmark_format=json and fails unless its stdout is one
# JSON document with at least one benchmark run: a program's own text (a study, a comparison)
# belongs on stderr in that mode, so that `> results.json` can be read by tools.
# Usage: check_json_format.sh <binary> <benchmark_filter> [extra arguments...]
set -u
binary=$1
filter=$2
shift 2
out=$(mktemp)
err=$(mktemp)
trap 'rm -f "$out" "$err"' EXIT
"$binary" --benchmark_format=json --benchmark_min_time=0.01 "--benchmark_filter=$filter" "$@" \
  >"$out" 2>"$err"
status=$?
if [ "$status" -ne 0 ]; then
  echo "$binary exited with $status" >&2
  cat "$err" >&2
  exit 1
fi
python3 - "$out" "$binary" <<'PY'
import json, sys
path, binary = sys.argv[1], sys.argv[2]
text = open(path).read()
try:
    doc = json.loads(text)
except ValueError as e:
    sys.exit(f"{binary}: stdout is not one JSON document ({e}); it begins: {text[:200]!r}")
runs = doc.get("benchmarks", [])
if not runs:
    sys.exit(f"{binary}: the JSON holds no benchmark runs")
print(f"{binary}: {len(runs)} runs, stdout is JSON only")
PY
