#!/usr/bin/env bash
# hostile_input_test.sh PICKPLACE WORKDIR CORPUS: bad input against the commands, as a table. Each
# row is a command, its exit status, words its stderr must hold, and the files it must leave
# unchanged (a file absent before stays absent). Every failure must be exactly one line on stderr,
# without a library's own chatter (libpng, OpenCV's assertion text, Ceres' log lines).
set -uo pipefail
pp=$1
work=$2
corpus=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0
rows=0

fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

fingerprint() {
  if [ -e "$1" ]; then
    if [ -d "$1" ]; then (cd "$1" && ls -A | sort | tr '\n' ' '); else md5sum <"$1"; fi
  else
    echo absent
  fi
}

# row STATUS PATTERN 'FILE...' CMD...: CMD exits with STATUS, its stderr matches the extended
# regular expression PATTERN, and each FILE (folders: their listing) is as it was before.
row() {
  local status=$1 pattern=$2 guards=$3
  shift 3
  rows=$((rows + 1))
  local -a before=()
  local f
  for f in $guards; do before+=("$(fingerprint "$f")"); done
  local err rc
  err=$(timeout 60 "$@" 2>&1 >/dev/null)
  rc=$?
  [ "$rc" -eq "$status" ] || fail "'$*' exited $rc, expected $status: $err"
  grep -Eq -- "$pattern" <<<"$err" || fail "'$*' stderr does not match '$pattern': $err"
  if [ "$status" -ne 0 ]; then
    local lines
    lines=$(printf '%s' "$err" | grep -c '')
    [ "$lines" -eq 1 ] || fail "'$*' printed $lines lines on stderr, expected one: $err"
    grep -q '^pickplace: ' <<<"$err" || fail "'$*' stderr does not start with 'pickplace: ': $err"
    grep -Eqi 'libpng|OpenCV\(|\(-215|WARNING: Logging|\[warning\]|\] \[warn' <<<"$err" &&
      fail "'$*' let a library's message through: $err"
  fi
  local i=0
  for f in $guards; do
    [ "$(fingerprint "$f")" == "${before[$i]}" ] || fail "'$*' changed $f"
    i=$((i + 1))
  done
}

# Inputs: a twin calibration set and a scene, a camera file, images made wrong in several ways.
"$pp" synth calibration --out calib --images 8 --seed 3 >/dev/null 2>&1 || fail "synth calibration"
"$pp" synth scene --out scene --images 1 --balls 6 --seed 2 >/dev/null 2>&1 || fail "synth scene"
"$pp" calibrate calib --model kb4 --out cam.yaml >/dev/null 2>&1 || fail "calibrate"
cp "$corpus"/*.png .
head -c 2000 scene/scene_0.png >half.png
head -c 40 scene/scene_0.png >header_only.png
printf 'not an image' >random.png
: >empty.png
sed 's/^\(  k1: \).*/\11e6/' cam.yaml >k1e6.yaml
sed 's/^\(  cx: \).*/\11e308/' cam.yaml >cx1e308.yaml
printf 'old\n' >k.yaml
printf 'old\n' >ov.png
mkdir -p plain drawn && cp calib/calibration_*.png plain/ && cp rgb_1x1.png plain/0.png
printf 'name: x\nname: y\n' >dup_robot.yaml
long=$(printf 'n%.0s' $(seq 1 235)).csv

# (1) Bounds checked before any work, the value and the bound named.
row 1 "more than 100 squares" "ov.png" "$pp" detect scene/scene_0.png --board 1000000x1000000@25mm
row 1 "more than 100 squares" "" "$pp" corners calib/calibration_0.png --board 3x10000@25mm
row 1 "--balls 100000" "s1" "$pp" synth scene --out s1 --balls 100000
row 1 "k1e6.yaml.*(folds back|no ray|project back|spans only)" "s2" "$pp" synth scene --out s2 --camera k1e6.yaml
row 1 "cx1e308.yaml.*optical axis" "s3" "$pp" synth scene --out s3 --camera cx1e308.yaml
row 2 "--threads.*outside \[1, 64\]" "k.yaml" "$pp" calibrate calib --out k.yaml --threads 100000
row 2 "--images.*outside" "s4" "$pp" synth calibration --out s4 --images 100000
row 2 "--supersampling.*outside" "s5" "$pp" synth scene --out s5 --supersampling 1000

# (2) No OpenCV assertion text; absurd blur refused by the parser.
row 2 "--blur-px.*outside \[0, 20\] px" "s6" "$pp" synth scene --out s6 --blur-px 1e308
row 2 "--blur-px.*outside" "s6" "$pp" synth scene --out s6 --blur-px 1e4
row 2 "--blur-px: nan is outside" "s6" "$pp" synth scene --out s6 --blur-px nan
row 2 "--blur-px: -1 is outside" "s6" "$pp" synth scene --out s6 --blur-px -1

# (3) A command with several outputs writes all or none: the old file survives a failed run.
row 1 "--report.*nodir" "k.yaml" "$pp" calibrate calib --out k.yaml --report nodir/r.json
row 1 "--opencv-yaml.*nodir" "k.yaml" "$pp" calibrate calib --model kb4 --out k.yaml \
  --opencv-yaml nodir/o.yaml
row 1 "--report.*nodir" "k.yaml" "$pp" register --camera cam.yaml --board-images calib \
  --cell scene/cell.yaml --out k.yaml --report nodir/r.json

# (4) No file left by a failed run; synth refuses a non-empty folder, --overwrite owns its files.
row 1 "--mask.*nodir" "ov.png" "$pp" detect scene/scene_0.png --overlay ov.png --mask nodir/m.png
row 1 "random.png" "drawn" "$pp" corners calib/calibration_0.png random.png --board 7x10@25mm \
  --draw drawn
row 1 "not empty" "scene/scene_0.png scene/dataset.yaml" "$pp" synth scene --out scene --seed 9
row 1 "holds no dataset.yaml" "plain" "$pp" synth calibration --out plain --images 1 --overwrite
cp -r calib calib8
row 0 "" "" "$pp" synth calibration --out calib8 --images 3 --seed 5 --overwrite
[ -e calib8/calibration_2.png ] || fail "synth --overwrite did not write calibration_2.png"
[ ! -e calib8/calibration_3.png ] || fail "synth --overwrite left the stale calibration_3.png"
grep -q "seed 5" calib8/dataset.yaml || fail "synth --overwrite kept the old manifest"
ls -a | grep -q '\.tmp' && fail "temporary files left behind: $(ls -a)"

# (5) The image size by majority: one odd image among eight good ones is skipped.
row 0 "" "" "$pp" calibrate plain --board 7x10@25mm+15mm --model kb4 --out plain_cam.yaml
[ -s plain_cam.yaml ] || fail "calibrate with one odd image wrote no camera"

# (6) Quality gates: a usable-looking fit of unusable data exits 3 with the reason.
row 3 "registration not usable: RMS.*max_rms_px" "cell_moving.yaml" "$pp" register \
  --camera cam.yaml --board-images calib --cell scene/cell.yaml --out cell_moving.yaml
row 3 "calibration not usable: RMS" "k.yaml" "$pp" calibrate calib --model kb4 --out k.yaml \
  --max-rms 0.0001

# (7) Exit codes: a file that is not a usable image is bad input (1) in every command.
row 1 "missing.png: file not found" "" "$pp" corners missing.png --board 7x10@25mm
row 1 "random.png: not an image" "" "$pp" corners random.png --board 7x10@25mm
row 1 "half.png: not a decodable image" "" "$pp" corners half.png --board 7x10@25mm
row 1 "half.png: not a decodable image" "" "$pp" detect half.png
row 1 "gray8_800x600.png: grayscale" "" "$pp" locate gray8_800x600.png --cell scene/cell.yaml
row 1 "gray16_800x600.png: grayscale" "" "$pp" detect gray16_800x600.png
row 1 "huge_header.png: the header states 100000x100000" "" "$pp" detect huge_header.png
row 1 "empty.png: empty file" "" "$pp" detect empty.png
row 3 "no ball found" "" "$pp" detect rgb_800x600.png --cell scene/cell.yaml
row 3 "no ball found" "" "$pp" locate rgb_800x600.png --cell scene/cell.yaml

# (8) Bad values refused with the flag or field named.
row 1 "dup_robot.yaml.*(duplicate|twice|more than once)" "" "$pp" fk 0 0 0 --robot dup_robot.yaml
row 2 "'' is not a" "" "$pp" fk "" 0 0
row 2 "--seed.*'-1' is negative" "s7" "$pp" synth scene --out s7 --seed -1
row 2 "--out.*the value is empty" "" "$pp" plan --from 0,0,0 --to 120,40,20 --out ""
row 1 "--rate must be in \[1, 10000\] Hz" "r.csv" "$pp" plan --from 0,0,0 --to 120,40,20 \
  --rate 1e-300 --out r.csv

# (9) One line on stderr for a failure: no libpng, no held warnings, no Ceres log lines.
row 1 "header_only.png" "" "$pp" detect header_only.png
row 1 "missing.png: file not found" "" "$pp" locate missing.png
row 3 "no .* board found" "" "$pp" corners rgb_800x600.png --board 7x10@25mm

# (10) Names: long output names, the parser's messages naming the flag, unknown subcommands.
row 0 "" "" "$pp" plan --from 0,0,0 --to 120,40,20 --out "$long"
[ -s "$long" ] || fail "plan did not write a file with a 235-character name"
row 2 "'-inf' is not a finite number" "" "$pp" fk 0 -inf 0
row 2 "'frobnicate' is not a subcommand" "" "$pp" frobnicate
row 2 "--out.*the value is empty" "" "$pp" synth scene --out ""
row 2 "--out.*the value is empty" "k.yaml" "$pp" calibrate calib --out ""

ls -a | grep -q '\.pickplace-' && fail "temporary files left behind: $(ls -a)"
if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed in $rows rows" >&2
  exit 1
fi
echo "all $rows hostile-input rows passed"
