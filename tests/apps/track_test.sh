#!/usr/bin/env bash
# track_test.sh PICKPLACE WORKDIR: `pickplace track` briefly on the twin (the simulated arm
# in-process on its simulated clock): the ball on a seeded circle is reached within a second and
# followed within 5 mm; the summary and the log are in the formats docs/REPORT.md gives, agree
# with each other, and `pickplace report` reads them without a disagreement; bad input exits 1
# and writes nothing.
set -uo pipefail
pp=$1
work=$2
rm -rf "$work" && mkdir -p "$work/out" && cd "$work" || exit 1
fail() { echo "FAIL: $*" >&2; exit 1; }

"$pp" track --motion circle --speed-mm-s 50 --seed 3 --duration-s 1.6 \
  --log out/track_log.csv --summary out/track_summary.json 2>track.log
rc=$?
[ "$rc" -eq 0 ] || fail "track exited $rc: $(tail -5 track.log)"
grep -q "^track: ball seen at" track.log || fail "no progress on stderr: $(head -3 track.log)"

python3 - <<'PY' || exit 1
import csv, json, math
problems = []
s = json.load(open("out/track_summary.json"))
if s.get("format") != "pickplace-track-summary" or s.get("version") != 1:
    problems.append("format %s version %s" % (s.get("format"), s.get("version")))
for key, want in (("motion", "circle"), ("seed", 3), ("backend", "twin"), ("rate_hz", 30.0),
                  ("latency_ms", 50.0), ("termination", "completed"), ("log", "track_log.csv")):
    if s.get(key) != want:
        problems.append("%s is %r, not %r" % (key, s.get(key), want))
if s["time_to_reach_s"] is None or not 0.0 <= s["time_to_reach_s"] <= 1.0:
    problems.append("time_to_reach_s %s" % s["time_to_reach_s"])
if not s["max_error_mm"] <= 5.0 or not 0.0 < s["rms_error_mm"] <= s["max_error_mm"]:
    problems.append("errors after the reach: RMS %s max %s" % (s["rms_error_mm"], s["max_error_mm"]))
if not 0.0 < s["compute_ms"]["median"] <= s["compute_ms"]["max"]:
    problems.append("compute_ms %s" % s["compute_ms"])
rows = list(csv.DictReader(open("out/track_log.csv")))
header = open("out/track_log.csv").readline().strip()
want = ("t_s,detected,detected_x_mm,detected_y_mm,detected_z_mm,filtered_x_mm,filtered_y_mm,"
        "filtered_z_mm,predicted_x_mm,predicted_y_mm,predicted_z_mm,ee_x_mm,ee_y_mm,ee_z_mm,"
        "error_mm,compute_ms")
if header != want:
    problems.append("log header %s" % header)
if len(rows) != s["frames"]:
    problems.append("%d log rows, the summary says %d frames" % (len(rows), s["frames"]))
# 30 Hz frames whose image (50 ms later) arrives within the run.
if s["frames"] != int((1.6 - 0.05) * 30 + 1e-9) + 1:
    problems.append("frames %d" % s["frames"])
after = [float(r["error_mm"]) for r in rows if float(r["t_s"]) >= s["reached_s"] - 1e-3]
if not after:
    problems.append("no log rows from the reach on")
else:
    rms = math.sqrt(sum(e * e for e in after) / len(after))
    if abs(rms - s["rms_error_mm"]) > 1e-3 or abs(max(after) - s["max_error_mm"]) > 1e-3:
        problems.append("the log's RMS %.4f / max %.4f are not the summary's %.4f / %.4f"
                        % (rms, max(after), s["rms_error_mm"], s["max_error_mm"]))
first = rows[0]
if first["detected"] != "1" or abs(float(first["t_s"])) > 1e-9:
    problems.append("the first frame does not show the ball: %s" % first)
if problems:
    print("FAIL:\n  " + "\n  ".join(problems))
    raise SystemExit(1)
PY

"$pp" report out/track_summary.json --out report.html 2>report.log
rc=$?
[ "$rc" -eq 0 ] || fail "report exited $rc: $(tail -3 report.log)"
grep -q "Tracking run" report.html || fail "the report has no tracking section"
if grep -q "is not the log" report.html; then fail "the report finds the summary and log disagree"; fi

# Bad input: exit 1, one line naming the flag, nothing written.
for bad in "--speed-mm-s 150" "--motion zigzag" "--latency-ms -1" "--strategy fastest"; do
  # shellcheck disable=SC2086
  "$pp" track $bad --summary bad.json --log bad.csv 2>bad.log
  rc=$?
  [ "$rc" -eq 1 ] || fail "'track $bad' exited $rc"
  flag=${bad%% *}
  grep -q -- "$flag" bad.log || fail "'track $bad' does not name $flag: $(cat bad.log)"
  [ ! -e bad.json ] && [ ! -e bad.csv ] || fail "'track $bad' wrote an output"
done
echo "track: all checks passed"
