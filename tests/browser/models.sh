#!/usr/bin/env bash
# ctest browser_models: makes sure the build tree caches the built-in
# classifier (DIR/models), which anchord otherwise trains at each first start
# (about 30 s) before it serves; the browser test copies it into its fresh
# data folder, so that its daemon serves at once. Starts anchord on that
# folder once: with the classifier cached it serves at once and is stopped.
set -u
ANCHORD=$1 DIR=$2
. "$(dirname "$0")/../smoke/lib.sh"
CHROMIUM=${ANCHORD_TEST_CHROMIUM:-/usr/bin/chromium}
[ -x "$CHROMIUM" ] || skip "$CHROMIUM is absent: Debian's chromium package could not be installed (see deploy/install-deps); the browser test skips"
mkdir -p "$DIR"
log=$DIR/models.log
start=$(date +%s)
"$ANCHORD" serve --port 0 --conceptnet-offline --source sim --actions none --db "" --data-dir "$DIR" >"$log" 2>&1 &
PID=$!
trap 'kill $PID 2>/dev/null' EXIT
for _ in $(seq 2400); do
  grep -q 'serving http://' "$log" && break
  kill -0 "$PID" 2>/dev/null || { cat "$log" >&2; fail "anchord exited before serving"; }
  sleep 0.1
done
grep -q 'serving http://' "$log" || { cat "$log" >&2; fail "anchord did not serve within 240 s"; }
stop_daemon TERM
ls "$DIR"/models/builtin_classifier-*.json >/dev/null 2>&1 || fail "no classifier in $DIR/models: $(cat "$log")"
grep -q 'training the built-in classifier' "$log" && echo "trained the classifier in $(( $(date +%s) - start )) s" || echo "classifier already cached"
ls "$DIR"/models
