#!/usr/bin/env bash
# anchord serve on PCL's real 3-frame sequence reports 3 frames at 640x480 on
# /api/v1/health, logs a stats line each second, and stops within 1 s.
ANCHORD=$1; DATA=$2
. "$(dirname "$0")/lib.sh"
[ -d "$DATA/pcd/grabber_sequence" ] || skip "shared data absent: $DATA/pcd/grabber_sequence"
log=$(mktemp); trap 'rm -f "$log"; kill -9 $PID 2>/dev/null' EXIT

start_daemon "$log" --source "pcd:$DATA/pcd/grabber_sequence" --data-dir "$(mktemp -d)" --classifier none --actions none
url="http://127.0.0.1:$PORT/api/v1/health"
for _ in $(seq 50); do
  [ "$(json_get "$url" source_state)" = ended ] && break
  sleep 0.1
done
[ "$(json_get "$url" status)" = ok ] || fail "status is not ok"
[ "$(json_get "$url" frames_received)" = 3 ] || fail "frames_received is not 3: $(curl -s "$url")"
[ "$(json_get "$url" frame_width)x$(json_get "$url" frame_height)" = 640x480 ] || fail "frame size is not 640x480"
echo "ok: health $(curl -s "$url")"
sleep 1.2
grep -q "stats: frames=3 .*size=640x480" "$log" || { cat "$log"; fail "no stats line"; }
echo "ok: stats line logged"
stop_daemon TERM
echo "1 passed, 0 failed"
