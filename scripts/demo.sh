#!/usr/bin/env bash
# Installs what is missing, builds, and runs the toolkit's main job on the digital twin.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "${JOBS:-$(nproc)}" --target pickplace
pp=build/apps/pickplace/pickplace

echo "== pickplace $($pp --version)"

echo "== arm kinematics: pickplace fk Q1 Q2 Q3 [deg], pickplace ik X Y Z [mm]"
$pp fk 0 0 0
$pp fk 30 45 -20
$pp ik 150 -40 60
$pp ik 0 0 250 --current 30 0 0
$pp ik 100 0 195 --all
# Out of reach is an expected failure: the reason, and exit status 3.
$pp ik 0 0 400 || echo "(exit status $? as expected)"

echo "== digital twin: synthetic datasets with exact truth (pickplace synth)"
twin_dir=$(mktemp -d)
$pp synth calibration --out "$twin_dir/calibration" --images 4 --seed 1
$pp synth scene --out "$twin_dir/scene" --images 2 --balls 12 --seed 1
$pp synth scene --out "$twin_dir/grid" --images 1 --grid --seed 1
$pp synth gripper --out "$twin_dir/gripper" --images 3 --seed 1
echo "   datasets in $twin_dir (dataset.yaml holds the truth, cell.yaml the true work cell)"

echo "== intrinsic calibration (pickplace calibrate): a twin dataset of the lab lens"
$pp synth calibration --out "$twin_dir/calib16" --images 16 --seed 2
$pp calibrate "$twin_dir/calib16" --model scaramuzza --out "$twin_dir/camera.yaml" \
  --report "$twin_dir/report.json" --split odd-even --threads 2
echo "   camera in $twin_dir/camera.yaml, report in $twin_dir/report.json"

echo "== registration and joint refinement (pickplace register), then pickplace locate"
$pp synth scene --out "$twin_dir/board" --images 3 --balls 0 --seed 4
$pp register --camera "$twin_dir/camera.yaml" --board-images "$twin_dir/board" \
  --balls "$twin_dir/grid" --balls "$twin_dir/gripper" --refine \
  --calibration-report "$twin_dir/report.json" --out "$twin_dir/cell.yaml" \
  --report "$twin_dir/register.json"
$pp locate "$twin_dir/scene/scene_0.png" --cell "$twin_dir/cell.yaml"
echo "   work cell in $twin_dir/cell.yaml, report in $twin_dir/register.json"

echo "== motion planning in the lab cell (pickplace plan): OMPL, then NLopt smoothing"
$pp plan --from 85,0,-60 --to 100,50,30 --out "$twin_dir/traj.csv"
$pp plan --from 60,30,0 --to q:-60,30,0 --planner both --interpolation spline
# No path is an expected failure: the reason, and exit status 3.
$pp plan --from 0,0,0 --to 0,0,400 || echo "(exit status $? as expected)"
echo "   trajectory (t, q, qd, qdd at 200 Hz) in $twin_dir/traj.csv"

echo "== ball detection (pickplace detect): a twin scene, its balls, an overlay and the mask"
$pp synth scene --out "$twin_dir/detect" --images 1 --balls 12 --seed 3
$pp detect "$twin_dir/detect/scene_0.png" --cell "$twin_dir/detect/cell.yaml" \
  --overlay "$twin_dir/detect_overlay.png" --mask "$twin_dir/detect_mask.png"
echo "   overlay in $twin_dir/detect_overlay.png, mask in $twin_dir/detect_mask.png"

echo "== the run's report (pickplace report): one self-contained HTML page, docs/REPORT.md"
$pp report "$twin_dir" --out "$twin_dir/report.html"
echo "   open $twin_dir/report.html in a browser"
