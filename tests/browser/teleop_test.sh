#!/usr/bin/env bash
# The teleop page end to end: starts `headstart teleop` on a free port, drives one turn-based
# episode in headless Chromium (teleop_test.mjs), stops the server with SIGTERM, then checks
# DEMO_DIR/demos.h5 with h5py (the actions pressed, in order, the goals the page counted) and
# re-simulates the episode from its key with `headstart replay demos.h5 --episode 0` (every row
# bit for bit). Then a second session appends an episode to the same file (numbering goes on), a
# third is killed (kill -9) in the middle of an episode and loses only that one, and one with
# another config is refused (exit 2, the file untouched).
#   teleop_test.sh NODE HEADSTART SOURCE_DIR WORK_DIR
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
node=$1 headstart=$2 source=$3 work=$4
config="$source/tests/configs/teleop.ini"
rm -rf "$work"
mkdir -p "$work"
demos="$work/demos"
server_pid=""
cleanup() { if [ -n "$server_pid" ]; then kill "$server_pid" 2>/dev/null || true; fi; }
trap cleanup EXIT

start_server() {  # start_server LOG ARGS...: sets server_pid and url
  local log=$1
  shift
  "$headstart" teleop "$config" --set "run.assets=$source/assets" --out "$demos" --port 0 "$@" \
    >"$log.out" 2>"$log.err" &
  server_pid=$!
  url=""
  for _ in $(seq 1 100); do  # at most 10 s
    url=$(head -n 1 "$log.out" 2>/dev/null || true)
    if [[ $url == http://127.0.0.1:*/ ]]; then return 0; fi
    if ! kill -0 "$server_pid" 2>/dev/null; then break; fi
    sleep 0.1
  done
  echo "FAIL the server did not print its URL"; cat "$log.err"; exit 1
}
stop_server() {  # SIGTERM stops it cleanly: exit 0
  kill -TERM "$server_pid"
  local rc=0
  wait "$server_pid" || rc=$?
  server_pid=""
  if [ "$rc" -ne 0 ]; then echo "FAIL the server exited $rc after SIGTERM"; exit 1; fi
  echo "ok   SIGTERM stops the server (exit 0)"
}

start_server "$work/first"
"$node" "$here/teleop_test.mjs" "$url" --keys w,r,a,d,s --screenshot "$work/teleop.png" | tee "$work/page.txt"
stop_server
pressed=$(sed -n 's/^actions: //p' "$work/page.txt")
goals=$(sed -n 's/^goals: //p' "$work/page.txt")

# demos.h5 as any reader sees it: the pressed actions in order, the key that reproduces the start,
# the goals the page counted.
/usr/bin/python3 - "$demos/demos.h5" "$pressed" "$goals" <<'PY'
import sys, h5py
path, pressed, goals = sys.argv[1], sys.argv[2].split(","), int(sys.argv[3])
with h5py.File(path, "r") as f:
    actions = f.attrs["actions"].split("\n")
    assert f.attrs["format"] == "headstart-demos", f.attrs["format"]
    assert f.attrs["source"] == "teleop"
    episodes = sorted(f["episodes"])
    assert episodes == ["000000"], episodes
    e = f["episodes/000000"]
    names = [actions[a] for a in e["action"][()]]
    assert names == pressed, (names, pressed)
    assert e.attrs["pacing"] == "turn"
    assert (e.attrs["run_seed"], e.attrs["seed_index"], e.attrs["episode"]) == (5, 0, 0)
    assert e["observation"].shape == (len(pressed), 4)
    assert list(e["truncated"][()]) == [0] * (len(pressed) - 1) + [1]
    assert int(e.attrs["goals"]) == goals, (int(e.attrs["goals"]), goals)
print("ok   demos.h5 holds the episode with the actions pressed, in order: " + ",".join(names))
PY

# The recorded actions, re-run from the recorded key, give the recorded states and rewards.
"$headstart" replay "$demos/demos.h5" --episode 0 --out "$work/episode0.html" | tee "$work/replay.txt"
grep -q "every observation, state, reward and end equals demos.h5" "$work/replay.txt"
echo "ok   re-simulating the recorded actions reproduces the episode"

# Continued later into the same file: numbering goes on and the episode is appended; a server
# killed (kill -9) in the middle of an episode loses only that episode and the next session
# continues the file.
start_server "$work/second"
grep -q "episode 1 next" "$work/second.err" && grep -q "(1 there)" "$work/second.err"
"$node" "$here/teleop_test.mjs" "$url" --keys d,w,w,r,s | tee "$work/page2.txt"
stop_server
/usr/bin/python3 - "$demos/demos.h5" "$(sed -n 's/^actions: //p' "$work/page2.txt")" <<'PY'
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    actions = f.attrs["actions"].split("\n")
    assert sorted(f["episodes"]) == ["000000", "000001"], sorted(f["episodes"])
    e = f["episodes/000001"]
    assert e.attrs["episode"] == 1, e.attrs["episode"]
    names = [actions[a] for a in e["action"][()]]
    assert names == sys.argv[2].split(","), (names, sys.argv[2])
print("ok   a second session appends episode 1 to the file: " + ",".join(names))
PY
"$headstart" replay "$demos/demos.h5" --episode 1 --out "$work/episode1.html" | tee "$work/replay1.txt"
grep -q "every observation, state, reward and end equals demos.h5" "$work/replay1.txt"
echo "ok   the continued episode re-simulates from its key"
start_server "$work/third"
"$node" "$here/teleop_test.mjs" "$url" --keys w,a --partial | tee "$work/page3.txt"
sum=$(sha256sum "$demos/demos.h5")
kill -KILL "$server_pid"
wait "$server_pid" || true
server_pid=""
[ "$(sha256sum "$demos/demos.h5")" == "$sum" ]
start_server "$work/fourth"
grep -q "episode 2 next" "$work/fourth.err" && grep -q "(2 there)" "$work/fourth.err"
echo "ok   kill -9 mid-episode leaves the file as it was; the next session continues at episode 2"
stop_server

# Real time: the held key acts on the clock (a file of its own). Episodes of 4 s (8 decisions)
# leave the page time to let go of the key before the end even on a loaded machine.
demos_turn=$demos
demos="$work/realtime"
start_server "$work/realtime" --pacing realtime --set dribble.episode_seconds=4
"$node" "$here/teleop_test.mjs" "$url" --hold r | tee "$work/realtime.txt"
stop_server
/usr/bin/python3 - "$demos/demos.h5" "$(sed -n 's/^actions: //p' "$work/realtime.txt")" <<'PY'
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    actions = f.attrs["actions"].split("\n")
    e = f["episodes/000000"]
    names = [actions[a] for a in e["action"][()]]
    assert e.attrs["pacing"] == "realtime"
    assert names == sys.argv[2].split(","), (names, sys.argv[2])
print("ok   the real-time episode is in its demos.h5: " + ",".join(names))
PY
"$headstart" replay "$demos/demos.h5" --episode 0 --out "$work/realtime0.html" >/dev/null
echo "ok   the real-time episode re-simulates from its key"
demos=$demos_turn

# Another config is refused before anything is served; the file is unchanged.
sum=$(sha256sum "$demos/demos.h5")
rc=0
"$headstart" teleop "$config" --set "run.assets=$source/assets" --set dribble.episode_seconds=3 \
  --out "$demos" --port 0 >"$work/other.out" 2>"$work/other.err" || rc=$?
if [ "$rc" -ne 2 ]; then echo "FAIL another config: exit $rc, not 2"; cat "$work/other.err"; exit 1; fi
grep -q "dribble.episode_seconds" "$work/other.err"
[ "$(sha256sum "$demos/demos.h5")" == "$sum" ]
echo "ok   another config exits 2 naming the key, demos.h5 unchanged"
# Keys no dribble world reads (another task's, the run's name, the learners' alpha) may differ: the
# session serves.
rc=0
# Stopped by SIGHUP (a closed terminal), which ends it as SIGTERM does: exit 0.
timeout --preserve-status -s HUP 3 "$headstart" teleop "$config" --set "run.assets=$source/assets" \
  --set head.agents=uniform --set run.name=later --set dribble.alpha=0.3 \
  --set dribble.eval_episodes=7 --out "$demos" --port 0 \
  >"$work/other_task.out" 2>"$work/other_task.err" || rc=$?
if [ "$rc" -ne 0 ]; then echo "FAIL another task's keys: exit $rc, not 0"; cat "$work/other_task.err"; exit 1; fi
grep -q "^http://127.0.0.1:" "$work/other_task.out"
[ "$(sha256sum "$demos/demos.h5")" == "$sum" ]
echo "ok   another task's keys and the learners' may differ: the session serves, demos.h5 unchanged"
