#!/usr/bin/env bash
# report_test.sh PICKPLACE WORKDIR twin|real
#   twin: a small twin run (calibrate with --html, register with the joint refinement, a planned and
#         an "executed" trajectory) plus the hand-written sort and track fixtures, made into one
#         page by `pickplace report`; every section's numbers are checked against its source
#         (report_check.py). The page is left in WORKDIR/run/report.html for the browser test.
#   real: the real dataset (PICKPLACE_REAL_DATA/rbe3001-2021-a) calibrated with --html, its
#         numbers checked, and rendered in Chromium when there is one. Exit 77 (skip) without it.
set -uo pipefail
pp=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
work=$2
mode=$3
here=$(cd "$(dirname "$0")" && pwd)
python=${PYTHON:-python3}
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}
# expect STATUS PATTERN CMD...: the command exits with STATUS and its output matches PATTERN.
expect() {
  local status=$1 pattern=$2
  shift 2
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  [ "$rc" -eq "$status" ] || fail "'$*' exited $rc, expected $status: $out"
  grep -Eq -- "$pattern" <<<"$out" || fail "'$*' output does not match '$pattern': $out"
}

rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1

if [ "$mode" = real ]; then
  data=${PICKPLACE_REAL_DATA:-}
  images="$data/rbe3001-2021-a/images"
  if [ -z "$data" ] || [ ! -d "$images" ]; then
    echo "SKIP: no real dataset (set PICKPLACE_REAL_DATA)"
    exit 77
  fi
  "$pp" calibrate "$images" --board 7x10@25mm --model scaramuzza --out camera.yaml \
    --report report.json --split odd-even --threads 2 --html report.html >calibrate.log 2>&1 ||
    fail "calibrate on the real images: $(tail -3 calibrate.log)"
  "$python" "$here/report_check.py" report.html --calibration report.json \
    --sections calibration || fail "the real dataset's report numbers"
  echo "real dataset report: $(wc -c <report.html) bytes"
  "$python" "$here/browser_check.py" report.html --expect-sections 1
  rc=$?
  [ "$rc" -eq 0 ] || [ "$rc" -eq 77 ] || fail "the real dataset's report in Chromium"
  [ "$failures" -eq 0 ] || exit 1
  echo "real dataset report checks passed"
  exit 0
fi

# The twin run, in run/ as a user would leave it.
mkdir -p run && cd run || exit 1
"$pp" synth calibration --out calib --images 10 --seed 5 >/dev/null 2>&1 || fail "synth calibration"
expect 0 "wrote camera.yaml, report.json, calibration.html" \
  "$pp" calibrate calib --model scaramuzza --out camera.yaml --report report.json \
  --split odd-even --threads 2 --html calibration.html
"$pp" synth scene --out board --images 2 --balls 0 --seed 4 >/dev/null 2>&1 || fail "synth board"
"$pp" synth scene --out grid --images 1 --grid --seed 1 >/dev/null 2>&1 || fail "synth grid"
"$pp" synth gripper --out gripper --images 3 --seed 1 >/dev/null 2>&1 || fail "synth gripper"
expect 0 "wrote cell.yaml, register.json" \
  "$pp" register --camera camera.yaml --board-images board --balls grid --balls gripper --refine \
  --calibration-report report.json --out cell.yaml --report register.json
expect 0 "wrote" "$pp" plan --from 85,0,-60 --to 100,50,30 --out traj.csv
# An executed trajectory: the measured angles lag the plan by one sample.
awk -F, 'NR == 1 { print $0 ",qm1,qm2,qm3"; next }
         { if (NR == 2) { p1 = $2; p2 = $3; p3 = $4 }
           print $0 "," p1 "," p2 "," p3; p1 = $2; p2 = $3; p3 = $4 }' traj.csv >traj_executed.csv
# The sort and track fixtures, with two twin photos as the sorting run's frames.
cp "$here/fixtures/sort_summary.json" "$here/fixtures/track_summary.json" \
  "$here/fixtures/track_log.csv" . || fail "copying the fixtures"
mkdir -p frames && cp board/scene_0.png frames/frame_000.png && cp grid/scene_0.png frames/frame_001.png
printf '{"format": "something-else", "version": 1}\n' >unrelated.json
cd .. || exit 1

expect 0 "6 sections" "$pp" report run --out run/report.html
"$python" "$here/report_check.py" run/report.html --calibration run/report.json \
  --registration run/register.json --trajectory run/traj.csv --trajectory run/traj_executed.csv \
  --sort run/sort_summary.json --track run/track_summary.json \
  --sections calibration,registration,motion,motion,sorting,tracking ||
  fail "the twin run's report numbers"
"$python" "$here/report_check.py" run/calibration.html --calibration run/report.json \
  --sections calibration || fail "calibrate --html's numbers"
# --json lists what went where; the unrelated JSON in the folder is skipped, not an error.
"$pp" --json report run --out run/report.html >report.json || fail "report --json"
grep -q '"skipped"' report.json && grep -q 'something-else' report.json ||
  fail "report --json does not list the skipped file: $(cat report.json)"

# Bad input: named, exit 1, nothing written.
expect 1 "unrelated.json: field 'format': unknown format 'something-else'" \
  "$pp" report run/unrelated.json --out bad.html
printf '{"format": "pickplace-sort-summary", "version": 9, "balls": []}\n' >future.json
expect 1 "future.json: field 'version'" "$pp" report future.json --out bad.html
printf '{"format": "pickplace-sort-summary", "version": 1, "balls": [{"color": "red", "outcome": "lost"}]}\n' >bad_sort.json
expect 1 "bad_sort.json: field 'balls\[0\].outcome'" "$pp" report bad_sort.json --out bad.html
mkdir -p empty
expect 1 "no report input" "$pp" report empty --out bad.html
[ ! -e bad.html ] || fail "a failed report left bad.html"

[ "$failures" -eq 0 ] || { echo "$failures check(s) failed" >&2; exit 1; }
echo "twin report checks passed ($(wc -c <run/report.html) bytes)"
