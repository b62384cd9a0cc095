#!/usr/bin/env bash
# Crash safety (issue 5): SIGKILL anchord while it writes its history. After
# the restart, PRAGMA integrity_check is ok, at most the last second of
# samples is missing, and the daemon continues with the same anchors.
ANCHORD=$1; DATA=$2
. "$(dirname "$0")/lib.sh"
take="$DATA/trajectories/bimacs_zed/zed_derived_data/subject_2/task_1_k_cooking/take_0"
[ -d "$take" ] || skip "shared data absent: $take"
command -v sqlite3 >/dev/null || fail "sqlite3 is not installed (deploy/install-deps installs it)"
dir=$(mktemp -d); log="$dir/anchord.log"; db="$dir/anchord.db"
trap 'kill -9 $PID 2>/dev/null; rm -rf "$dir"' EXIT

# Real-time playback: sample times are wall times, so the kill time can be compared with them.
start_daemon "$log" --source "detections:$take" --loop --db "$db" --data-dir "$dir" --classifier none --actions none
sleep 3
[ "$(json_get "http://127.0.0.1:$PORT/api/v1/health" anchors)" -ge 3 ] || fail "no anchors after 3 s"
kill -9 "$PID"
killed_us=$(( $(date +%s%N) / 1000 ))
wait "$PID" 2>/dev/null

check=$(sqlite3 "$db" "PRAGMA integrity_check;")
[ "$check" = ok ] || fail "integrity_check says: $check"
last_us=$(sqlite3 "$db" "SELECT MAX(t) FROM positions;")
[ -n "$last_us" ] || fail "no samples were committed"
lost_ms=$(( (killed_us - last_us) / 1000 ))
echo "integrity ok; newest committed sample is $lost_ms ms older than the kill"
[ "$lost_ms" -le 1000 ] || fail "$lost_ms ms of samples were lost (limit 1000)"
samples=$(sqlite3 "$db" "SELECT COUNT(*) FROM positions;")
bowls=$(sqlite3 "$db" "SELECT COUNT(*) FROM anchors WHERE category = 'bowl';")

# The restarted daemon continues: the same bowl anchor, more samples.
start_daemon "$log.2" --source "detections:$take" --loop --db "$db" --data-dir "$dir" --classifier none --actions none
sleep 2
body=$(curl -s --max-time 10 "http://127.0.0.1:$PORT/api/v1/anchors")
anchors=$(jq -r '[.anchors[].anchor_id] | sort | join(",")' <<<"$body" 2>/dev/null)
echo "after restart: $anchors"
if ! grep -q "bowl-1" <<<"$anchors"; then
  grep -v "stats:" "$log.2" | head -n 40 >&2
  kill -0 "$PID" 2>/dev/null || echo "the restarted daemon has exited" >&2
  fail "bowl-1 did not survive the restart; /api/v1/anchors answered: ${body:0:500}"
fi
grep -q "bowl-2" <<<"$anchors" && fail "the bowl got a second anchor after the restart"
stop_daemon TERM
[ "$(sqlite3 "$db" "SELECT COUNT(*) FROM anchors WHERE category = 'bowl';")" = "$bowls" ] || fail "bowl anchors changed"
[ "$(sqlite3 "$db" "SELECT COUNT(*) FROM positions;")" -gt "$samples" ] || fail "no samples after the restart"
echo "1 passed, 0 failed"
