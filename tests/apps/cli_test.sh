#!/usr/bin/env bash
# cli_test.sh PICKPLACE WORKDIR: runs the program as a user would and checks what it promises:
# exit status 0 / 1 (bad input, one line naming the culprit) / 3 (valid request, no result), no
# output file after a failure, byte-identical datasets for one seed, and a twin round trip.
set -uo pipefail
pp=$1
work=$2
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0

fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# expect STATUS PATTERN CMD...: the command exits with STATUS and its stdout+stderr match PATTERN.
expect() {
  local status=$1 pattern=$2
  shift 2
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  [ "$rc" -eq "$status" ] || fail "'$*' exited $rc, expected $status: $out"
  grep -Eq -- "$pattern" <<<"$out" || fail "'$*' output does not match '$pattern': $out"
}

# Version and help.
expect 0 "^[0-9]+\.[0-9]+\.[0-9]+" "$pp" --version
expect 0 "calibrate" "$pp" --help

# Kinematics: the home pose, an unreachable target (exit 3), malformed input (exit 1).
expect 0 '"tool_mm": \[' "$pp" --json fk 0 0 0
out=$("$pp" --json fk 0 0 0 | tr -d ' \n')
grep -q '"tool_mm":\[100.0,0.0,195.0\]' <<<"$out" || fail "fk 0 0 0 is not (100, 0, 195): $out"
expect 3 "out of reach" "$pp" ik 0 0 400
printf 'robot: {name: x}\n' >bad_robot.yaml
expect 1 "bad_robot.yaml" "$pp" fk 0 0 0 --robot bad_robot.yaml

# Planning: a path written as CSV; no path (exit 3); NaN named (exit 1), no file left behind.
expect 0 "wrote" "$pp" plan --from 0,0,0 --to 120,40,20 --out traj.csv
head -1 traj.csv | grep -qx 't,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3' || fail "traj.csv header"
[ "$(wc -l <traj.csv)" -gt 10 ] || fail "traj.csv has too few rows"
expect 3 "unreachable" "$pp" plan --from 0,0,0 --to 0,0,400 --out none.csv
expect 1 "'nan'" "$pp" plan --from 0,0,nan --to 120,40,20 --out none.csv
[ ! -e none.csv ] || fail "a failed plan left none.csv"

# The twin: one seed gives the same bytes; detect and locate find the balls it rendered.
expect 0 "1 images" "$pp" synth scene --out sceneA --images 1 --balls 6 --seed 7
expect 0 "1 images" "$pp" synth scene --out sceneB --images 1 --balls 6 --seed 7
cmp -s sceneA/scene_0.png sceneB/scene_0.png || fail "synth scene is not deterministic"
cmp -s sceneA/dataset.yaml sceneB/dataset.yaml || fail "synth manifest is not deterministic"
"$pp" --json detect sceneA/scene_0.png --cell sceneA/cell.yaml --overlay overlay.png >detect.json
[ $? -eq 0 ] || fail "detect on a twin scene failed"
found=$(grep -c '"color"' detect.json)
[ "$found" -ge 3 ] || fail "detect found $found balls in a 6-ball twin scene"
[ -s overlay.png ] || fail "detect --overlay wrote nothing"
expect 0 "base \[" "$pp" locate sceneA/scene_0.png --cell sceneA/cell.yaml

# Colour classes learned from labelled balls: bad labels are named (exit 1, no file written).
cat >labels.yaml <<'YAML'
format: pickplace-real-balls
version: 1
frames:
  - file: scene_0.png
    balls:
      - {color: red, center_px: [900, 300]}
YAML
expect 1 "labels.yaml.*frames\[0\]\.balls\[0\].*outside" "$pp" colors learn sceneA/scene_0.png --labels labels.yaml --out learned.yaml
cat >labels_nocolor.yaml <<'YAML'
format: pickplace-real-balls
version: 1
colors: [{name: red}, {name: teal}]
frames:
  - file: scene_0.png
    balls:
      - {color: red, center_px: [100, 100]}
YAML
expect 1 "labels_nocolor.yaml.*colors\[1\].*'teal' has no ball" "$pp" colors learn sceneA/scene_0.png --labels labels_nocolor.yaml --out learned.yaml
expect 1 "no images" "$pp" colors learn --labels labels.yaml --out learned.yaml
expect 1 "other.png" "$pp" colors learn other.png --labels labels.yaml --out learned.yaml
[ ! -e learned.yaml ] || fail "a failed colors learn left learned.yaml"
# On the real frames (when ../shared/datasets is there): learn, then detect with what was learned.
real=${PICKPLACE_REAL_DATA:-$(dirname "$0")/../../../shared/datasets}/real-balls
if [ -f "$real/truth.yaml" ]; then
  expect 0 "wrote learned.yaml" "$pp" colors learn "$real"/*.png --labels "$real/truth.yaml" --out learned.yaml
  grep -q "name: green" learned.yaml || fail "learned.yaml has no green class"
  out=$("$pp" --json detect "$real/team18_four_balls_800x600.png" --colors learned.yaml 2>/dev/null)
  for c in red orange yellow green; do
    grep -q "\"color\": \"$c\"" <<<"$out" || fail "detect with learned colours misses $c: $out"
  done
  # A frame whose board is not found: balls have region unknown and stderr says why.
  expect 0 "board 7x10@25mm not found" "$pp" detect "$real/terracris_balls_off_board_1920x1080.png"
  expect 0 "off_board" "$pp" detect "$real/terracris_balls_off_board_1920x1080.png" --board 10x4@30mm
fi

# Bad images and files: named, exit 1, nothing written.
expect 1 "missing.png" "$pp" detect missing.png
printf 'not a png' >corrupt.png
expect 1 "corrupt.png" "$pp" detect corrupt.png
mkdir -p empty
expect 1 "no images" "$pp" calibrate empty --board 7x10@25mm --out cam.yaml
expect 1 "board" "$pp" calibrate empty --board 7x10 --out cam.yaml
[ ! -e cam.yaml ] || fail "a failed calibrate left cam.yaml"

# Calibration on a small twin dataset: a model and a report, atomically written.
expect 0 "1[0-9]* images|images" "$pp" synth calibration --out calib --images 8 --seed 3
expect 0 "wrote cam.yaml" "$pp" calibrate calib --model kb4 --out cam.yaml --report report.json
grep -q '"mean_error_px"' report.json || fail "report.json lacks mean_error_px"
grep -q 'model: kb4' cam.yaml || fail "cam.yaml is not a kb4 camera file"
ls -a | grep -q '\.tmp' && fail "temporary files left behind: $(ls -a)"

# The arm: the simulated one in-process, then served over UDP by armsim (a free port, its record).
expect 0 "position" "$pp" arm status --arm sim
expect 0 "succeeded" "$pp" arm move 30,20,-10 --arm sim
expect 1 "J3 target 80.00 deg is outside" "$pp" arm move 0,0,80
expect 1 "3 comma-separated" "$pp" arm move 1,2
expect 1 "'bogus'" "$pp" arm status --arm bogus
expect 0 "succeeded" "$pp" arm gripper close
expect 0 "tracking error RMS" "$pp" plan --from 0,0,0 --to 120,40,20 --execute
"$pp" armsim --listen 127.0.0.1:0 --port-file armsim.port --record armsim.json >armsim.log 2>&1 &
armsim_pid=$!
for _ in $(seq 100); do [ -s armsim.port ] && break; sleep 0.1; done
port=$(cat armsim.port 2>/dev/null)
if [ -n "$port" ]; then
  expect 0 "udp 127.0.0.1:$port" "$pp" arm status --arm "udp:127.0.0.1:$port"
  expect 0 "execution +succeeded" "$pp" plan --from 0,0,0 --to 120,40,20 --execute \
    --arm "udp:127.0.0.1:$port"
else
  fail "armsim did not report its port: $(cat armsim.log)"
fi
kill -TERM "$armsim_pid" 2>/dev/null
wait "$armsim_pid" || fail "armsim exited with $?: $(cat armsim.log)"
grep -q '"limit_violations": 0' armsim.json || fail "armsim.json: $(head -c 300 armsim.json)"
expect 1 "does not answer|fails|did not answer" "$pp" arm home --arm "udp:127.0.0.1:${port:-9}"

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "all command-line checks passed"
