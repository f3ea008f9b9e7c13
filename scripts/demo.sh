#!/usr/bin/env bash
# Installs what is missing, builds, and runs the toolkit's main job on the digital twin: a
# calibration dataset, the intrinsic calibration, the camera-to-base registration with the joint
# refinement, then the sorting of a random 12-ball scene with the models just made, and one HTML
# page of the whole run. Prints where each result was written.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "${JOBS:-$(nproc)}" --target pickplace
pp=build/apps/pickplace/pickplace
out=$(mktemp -d "${TMPDIR:-/tmp}/pickplace_demo.XXXXXX")
echo "== pickplace $($pp --version): the run goes to $out"

echo "== 1. a calibration dataset of the lab lens on the twin (pickplace synth calibration)"
$pp synth calibration --out "$out/calibration" --images 16 --seed 2

echo "== 2. intrinsic calibration (pickplace calibrate)"
$pp calibrate "$out/calibration" --model scaramuzza --out "$out/camera.yaml" \
  --report "$out/calibration_report.json" --threads 2

echo "== 3. camera to robot base, with the joint refinement (pickplace register)"
$pp synth scene --out "$out/board" --images 3 --balls 0 --seed 4
$pp synth scene --out "$out/grid" --images 1 --grid --seed 1
$pp synth gripper --out "$out/gripper" --images 3 --seed 1
$pp register --camera "$out/camera.yaml" --board-images "$out/board" \
  --balls "$out/grid" --balls "$out/gripper" --refine \
  --calibration-report "$out/calibration_report.json" --out "$out/cell.yaml" \
  --report "$out/register_report.json"

echo "== 4. sorting a random 12-ball scene with those models (pickplace sort)"
mkdir -p "$out/frames"
$pp sort --cell "$out/cell.yaml" --balls 12 --seed 1 --summary "$out/sort_summary.json" \
  --frames "$out/frames"

echo "== 5. the run's report (pickplace report)"
$pp report "$out" --out "$out/report.html"

cat <<EOT
== written:
   camera model      $out/camera.yaml        (calibration report: calibration_report.json)
   work cell         $out/cell.yaml          (registration report: register_report.json)
   sorting summary   $out/sort_summary.json
   photos            $out/frames/            (each photo of the run with its detections)
   report            $out/report.html        (open it in a browser)
EOT
