#!/usr/bin/env bash
# sort_udp_test.sh PICKPLACE WORKDIR: the sorting app end to end through the simulated arm served
# over UDP, as on a lab machine: `pickplace armsim` holds a small fixed scene, `pickplace sort`
# drives it over loopback and its twin camera asks it where the balls are. Every ball on the board
# must be sorted, and the arm's record must show no collision and no setpoint outside the limits.
set -uo pipefail
pp=$1
work=$2
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
seed=3
balls=3

"$pp" armsim --listen 127.0.0.1:0 --port-file port --record record.json \
  --balls "$balls" --scene-seed "$seed" >armsim.log 2>&1 &
sim=$!
trap 'kill "$sim" 2>/dev/null' EXIT
for _ in $(seq 1 200); do [ -s port ] && break; sleep 0.1; done
[ -s port ] || { echo "FAIL: armsim did not start: $(cat armsim.log)" >&2; exit 1; }
port=$(cat port)

"$pp" sort --arm "udp:127.0.0.1:$port" --seed "$seed" --balls "$balls" --summary summary.json \
  2>sort.log
rc=$?
kill -TERM "$sim"
wait "$sim"
trap - EXIT
[ "$rc" -eq 0 ] || { echo "FAIL: sort exited $rc: $(tail -5 sort.log)" >&2; exit 1; }
python3 - <<'PY' || exit 1
import json, sys
s = json.load(open("summary.json"))
r = json.load(open("record.json"))
t = s["totals"]
problems = []
if s["termination"] != "board empty": problems.append("termination " + s["termination"])
if t["sorted"] < 1 or t["sorted"] != t["balls"] - t["skipped"]:
    problems.append("totals %s" % t)
if t["failed"]: problems.append("%d failed" % t["failed"])
if r["collisions"]: problems.append("%d collisions" % r["collisions"])
if r["limit_violations"]: problems.append("%d setpoints outside the limits" % r["limit_violations"])
if not r["setpoints"]: problems.append("the arm received no setpoint")
if problems:
    print("FAIL: " + "; ".join(problems), file=sys.stderr)
    sys.exit(1)
print("sorted %d of %d balls over UDP in %.1f s of arm time" % (t["sorted"], t["balls"], t["duration_s"]))
PY
