# Shared helpers for the smoke tests. Source it; $ANCHORD is the binary.
set -u
fail() { echo "FAIL: $*" >&2; exit 1; }
skip() { echo "SKIP: $*"; exit 77; }

# serve_on LOG COMMAND...: runs the command (an anchord serve), waits until it
# logs the address it serves on, and sets PID and PORT.
serve_on() {
  local log=$1; shift
  "$@" >"$log" 2>&1 &
  PID=$!
  # Up to 60 s: a fresh data folder trains the built-in classifier first
  # (about 10 s on an idle machine, three times that on a busy one).
  for _ in $(seq 600); do
    PORT=$(sed -n 's|.*serving http://[^:]*:\([0-9]*\)/.*|\1|p' "$log" | head -n1)
    [ -n "$PORT" ] && return 0
    kill -0 "$PID" 2>/dev/null || { cat "$log" >&2; fail "anchord exited before serving"; }
    sleep 0.1
  done
  cat "$log" >&2
  fail "anchord did not start serving within 60 s"
}

# start_daemon LOG ARGS...: starts anchord serve on a free loopback port,
# waits until it logs the port, and sets PID and PORT.
start_daemon() {
  local log=$1; shift
  # --conceptnet-offline: smoke tests talk to loopback only, never the public API.
  serve_on "$log" "$ANCHORD" serve --port 0 --conceptnet-offline "$@"
}

# stop_daemon SIGNAL: sends the signal and checks anchord exits 0 within 1 s.
stop_daemon() {
  local start=$(date +%s%N)
  kill -"$1" "$PID"
  for _ in $(seq 100); do
    if ! kill -0 "$PID" 2>/dev/null; then
      wait "$PID"; local rc=$?
      local ms=$(( ($(date +%s%N) - start) / 1000000 ))
      [ "$rc" -eq 0 ] || fail "anchord exited $rc after SIG$1"
      [ "$ms" -le 1000 ] || fail "anchord took $ms ms to stop on SIG$1 (limit 1000)"
      echo "stopped on SIG$1 in $ms ms"
      return 0
    fi
    sleep 0.02
  done
  kill -9 "$PID"
  fail "anchord did not stop within 2 s of SIG$1"
}

# json_get URL FIELD: prints one top-level field of a JSON response.
json_get() {
  curl -sf "$1" | jq -r ".$2"
}
