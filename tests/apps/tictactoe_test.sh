#!/usr/bin/env bash
# tictactoe_test.sh PICKPLACE WORKDIR: `pickplace tictactoe` end to end on the twin (the simulated
# arm in-process on its simulated clock). A perfect opponent draws; a scripted person who makes
# every mistake once (a piece before the robot's first move, two at once, one off the grid, one
# moved, a robot piece disturbed, a wrong colour, each put right) is noticed each time, in order,
# and the game still ends without the robot losing; in both the summary's final position is the
# twin's. Bad input exits 1 and writes nothing.
set -uo pipefail
pp=$1
work=$2
rm -rf "$work" && mkdir -p "$work/frames" && cd "$work" || exit 1
fail() { echo "FAIL: $*" >&2; exit 1; }

"$pp" tictactoe --opponent perfect --summary perfect.json 2>perfect.log
rc=$?
[ "$rc" -eq 0 ] || fail "perfect game exited $rc: $(tail -5 perfect.log)"

cat >mistakes.yaml <<'YAML'
steps:
  - [{put: 4}]
  - [{take: 4}]
  - [{put: 0}, {put: 8}]
  - [{take: 8}]
  - [{put: {square: [2, 5]}}]
  - [{take: {square: [2, 5]}}]
  - [{move: 0, to: 3}]
  - [{move: 3, to: 0}]
  - [{move: 4, to: 5}]
  - [{move: 5, to: 4}]
  - [{put: 6, color: green}]
  - [{take: 6}]
then: random
YAML
"$pp" tictactoe --first robot --opponent moves:mistakes.yaml --seed 2 --summary mistakes.json \
  --frames frames 2>mistakes.log
rc=$?
[ "$rc" -eq 0 ] || fail "scripted game exited $rc: $(tail -5 mistakes.log)"

python3 - <<'PY' || exit 1
import json, os, sys
problems = []
p = json.load(open("perfect.json"))
m = json.load(open("mistakes.json"))
for name, s in (("perfect", p), ("mistakes", m)):
    if s.get("format") != "pickplace-tictactoe-summary" or s.get("version") != 1:
        problems.append("%s: format %s version %s" % (name, s.get("format"), s.get("version")))
    if s["termination"] != "game over":
        problems.append("%s: termination %s (%s)" % (name, s["termination"], s["message"]))
    if s["final_position"] != s["twin_final_position"]:
        problems.append("%s: the game says %s, the twin holds %s"
                        % (name, s["final_position"], s["twin_final_position"]))
    whos = [mv["who"] for mv in s["moves"]]
    first = "robot" if s["first"] == "robot" else "person"
    other = "person" if first == "robot" else "robot"
    if whos != [first if i % 2 == 0 else other for i in range(len(whos))]:
        problems.append("%s: the moves do not alternate: %s" % (name, whos))
    if len(set(mv["cell"] for mv in s["moves"])) != len(s["moves"]):
        problems.append("%s: a cell was played twice" % name)
    if s["totals"]["moves"] != len(s["moves"]):
        problems.append("%s: totals %s" % (name, s["totals"]))
if p["result"] != "draw" or len(p["moves"]) != 9 or p["noticed"]:
    problems.append("perfect: %s after %d moves, %d noticed" % (p["result"], len(p["moves"]), len(p["noticed"])))
expected = ["not_your_turn", "two_pieces_at_once", "piece_off_grid", "piece_moved",
            "robot_piece_disturbed", "wrong_colour"]
seen = [n["problem"] for n in m["noticed"]]
if seen != expected:
    problems.append("mistakes: noticed %s, expected %s" % (seen, expected))
for n in m["noticed"]:
    if n["resolved_photo"] is None or n["resolved_photo"] <= n["photo"]:
        problems.append("mistakes: %s not put right" % n["problem"])
if m["result"] not in ("robot_wins", "draw"):
    problems.append("mistakes: result %s" % m["result"])
if len(m["hand"]) < 13:
    problems.append("mistakes: the hand did %d things" % len(m["hand"]))
if len(m["frames"]) != m["totals"]["photos"] or not all(os.path.isfile(f["file"]) for f in m["frames"]):
    problems.append("mistakes: %d frames for %d photos" % (len(m["frames"]), m["totals"]["photos"]))
if problems:
    print("FAIL: " + "; ".join(problems), file=sys.stderr)
    sys.exit(1)
print("perfect: %s in %d moves (%.1f s arm, %.2f s wall); mistakes: %s, noticed %s"
      % (p["result"], len(p["moves"]), p["totals"]["duration_s"], p["totals"]["wall_s"],
         m["result"], ", ".join(seen)))
PY

# Bad input: exit 1, one line, nothing written.
expect_error() {
  local what=$1
  shift
  "$pp" tictactoe "$@" --summary bad.json >bad.out 2>bad.err
  local rc=$?
  [ "$rc" -eq 1 ] || fail "$* exited $rc, expected 1"
  grep -q -- "$what" bad.err || fail "$*: stderr lacks '$what': $(cat bad.err)"
  [ ! -e bad.json ] || fail "$*: wrote a summary"
}
expect_error "--first nobody" --first nobody
expect_error "no_such.yaml" --opponent moves:no_such.yaml
expect_error "expected random, perfect" --opponent clever
expect_error "--arm sim" --arm udp:127.0.0.1:9
expect_error "not a folder" --frames no_such_folder
printf 'steps: [[{put: 9}]]\n' >bad_script.yaml
expect_error "steps\[0\]\[0\].put" --opponent moves:bad_script.yaml
echo "tictactoe command: ok"
