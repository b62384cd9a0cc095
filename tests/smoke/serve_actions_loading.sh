#!/usr/bin/env bash
# A first start: the built-in action model is not cached, so serve trains it
# in the background while the daemon runs (one model per --tracker). Health
# and /actions say "loading", and SIGTERM still stops anchord within a
# second (the data set build stops at its next frame).
ANCHORD=$1
. "$(dirname "$0")/lib.sh"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
log=$dir/log
start_daemon "$log" --source sim --data-dir "$dir" --classifier none --db ""
sleep 2
health=$(curl -sf "http://127.0.0.1:$PORT/api/v1/health") || fail "no health"
jq -e '.action_model == "loading" and .source_state == "running"' <<<"$health" >/dev/null || fail "health: $health"
actions=$(curl -sf "http://127.0.0.1:$PORT/api/v1/actions") || fail "no actions"
jq -e '.model.state == "loading" and .live == [] and .finished == []' <<<"$actions" >/dev/null || fail "actions: $actions"
grep -q "action model: building the data set for $dir/models/builtin_actions-v4.json" "$log" ||
  fail "the log does not say the model is being built"
echo "ok: the action model is loading while the daemon serves"
stop_daemon TERM
[ ! -e "$dir/models/builtin_actions-v4.json" ] || fail "a stopped build left a model file"

# The model learns from the anchors' trajectories, which depend on the
# particle filter: --tracker single has its own model, and does not take the
# annealed filter's.
: > "$log"
start_daemon "$log" --source sim --data-dir "$dir" --classifier none --db "" --tracker single
sleep 2
grep -q "action model: building the data set for $dir/models/builtin_actions-v4-single.json" "$log" ||
  fail "--tracker single does not build its own model: $(grep 'action model' "$log")"
echo "ok: --tracker single builds its own action model"
stop_daemon TERM
[ ! -e "$dir/models/builtin_actions-v4-single.json" ] || fail "a stopped build left a model file"
