#!/usr/bin/env bash
# Issue "The service", end to end with the curl scripts of clients/curl: the
# real anchord on the simulated kitchen (stir, then pour, endless), with a
# token. It waits for anchors, labels the first stir and the first pour with
# sentences, trains a model on those two episodes, and asks which anchor is
# being stirred in a later round, through the example planner too; checks
# that no recognised pair went on across a change of scenario; then checks
# the error shapes the scripts get back, and that the daemon still serves.
# The same steps by hand are in README.md, API.
ANCHORD=$1
SHARED=${2:-}
PLANNER=${3:-}
. "$(dirname "$0")/lib.sh"
CURL_DIR="$(cd "$(dirname "$0")/../../clients/curl" && pwd)"
dir=$(mktemp -d)
trap 'kill $PID 2>/dev/null; rm -rf "$dir"' EXIT
log=$dir/log
export ANCHORD_TOKEN=integration-secret
step() { echo "== $*"; }
api() { "$CURL_DIR/$1" "${@:2}"; }

# With the shared ConceptNet extract the stir answer carries its edges.
kb=""
if [ -n "$SHARED" ] && [ -d "$SHARED/conceptnet/kitchen_robot_kg_requests_output" ]; then
  "$ANCHORD" conceptnet import "$SHARED/conceptnet/kitchen_robot_kg_requests_output" --db "$dir/anchord.db" >/dev/null ||
    fail "conceptnet import failed"
  kb=yes
fi

step "start anchord on sim:stir,pour with a token, no action model yet"
start_daemon "$log" --source sim:stir,pour --data-dir "$dir" --db "$dir/anchord.db" --actions none --token "$ANCHORD_TOKEN"
export ANCHORD_URL="http://127.0.0.1:$PORT"

step "wait for anchors"
for _ in $(seq 300); do
  n=$(api anchors.sh | jq '[.anchors[] | select(.state == "active")] | length') || fail "anchors failed"
  [ "$n" -ge 2 ] && break
  sleep 0.1
done
[ "$n" -ge 2 ] || fail "fewer than 2 active anchors after 30 s"
api health.sh | jq -e '.action_model == "none" and .source_state == "running"' >/dev/null || fail "health: $(api health.sh)"

# The sim plays stir (seed 1), then pour (seed 1), then the next round, back
# to back from the first frame, whose stamp is the first acquire's.
# The history writes events behind the live anchor space: wait for the first.
for _ in $(seq 100); do
  t0=$(api events.sh "kind=acquire&limit=1" | jq '.events[0].t') || fail "events failed"
  [ "$t0" != null ] && break
  sleep 0.1
done
[ "$t0" != null ] || fail "no acquire event in the history 10 s after the anchors"
stir=$("$ANCHORD" simulate --scenario stir --seed 1 --truth-only)
pour=$("$ANCHORD" simulate --scenario pour --seed 1 --truth-only)
stir_end=$(jq -n --argjson t0 "$t0" --argjson s "$stir" '$t0 + $s.duration')
round_end=$(jq -n --argjson e "$stir_end" --argjson p "$pour" '$e + $p.duration')
window() {  # window START_OF_SCENARIO TRUTH -> "from to": the hold, half a second either side
  jq -rn --argjson s "$1" --argjson t "$2" '"\($s + $t.hold_window.start - 0.5) \($s + $t.hold_window.end + 0.5)"'
}
read -r stir_from stir_to <<<"$(window "$t0" "$stir")"
read -r pour_from pour_to <<<"$(window "$stir_end" "$pour")"

step "wait until the first round has played"
for _ in $(seq 600); do
  last=$(api health.sh | jq '.last_frame_stamp')
  jq -en --argjson l "$last" --argjson e "$round_end" '$l > $e + 1' >/dev/null && break
  sleep 0.1
done
jq -en --argjson l "$last" --argjson e "$round_end" '$l > $e + 1' >/dev/null || fail "the first round did not end in 60 s"

step "a write without the token is refused"
out=$(ANCHORD_TOKEN="" api sentence.sh "I am stirring the soup bowl with the wooden spoon" "$stir_from" "$stir_to" 2>&1)
[ $? -eq 22 ] || fail "a sentence without the token was accepted: $out"
jq -e '.error.code == 401 and .error.status == "UNAUTHENTICATED"' <<<"$out" >/dev/null || fail "no 401: $out"

step "label the first stir and the first pour"
ep1=$(api sentence.sh "I am stirring the soup bowl with the wooden spoon" "$stir_from" "$stir_to") || fail "stir sentence: $ep1"
jq -e '.action == "stir" and ([.anchors[].category] | index("wooden_spoon") != null and index("soup_bowl") != null)' \
  <<<"$ep1" >/dev/null || fail "stir episode: $ep1"
ep2=$(api sentence.sh "I am pouring the beer bottle into the coffee mug" "$pour_from" "$pour_to") || fail "pour sentence: $ep2"
jq -e '.action == "pour"' <<<"$ep2" >/dev/null || fail "pour episode: $ep2"
api episodes.sh | jq -e '.episodes | length == 2' >/dev/null || fail "episodes: $(api episodes.sh)"
api episode.sh "$(jq '.episode_id' <<<"$ep1")" | jq -e '.action == "stir"' >/dev/null || fail "episode 1"

step "an unknown verb is a 422 naming the word"
out=$(api sentence.sh "I am juggling the lemon" "$stir_from" "$stir_to" 2>&1)
[ $? -eq 22 ] && jq -e '.error.code == 422 and (.error.details.words | tostring | contains("juggling"))' <<<"$out" >/dev/null ||
  fail "unknown verb: $out"

step "train on the two labelled episodes"
job=$(api train.sh '{"kind": "lstm", "builtin_data": false}') || fail "train: $job"
id=$(jq '.job_id' <<<"$job")
done_job=$(api job.sh "$id" --wait 120) || fail "job: $done_job"
jq -e '.state == "succeeded" and .labelled_episodes == 2 and .builtin_episodes == 0 and .model == "trained-\(.job_id)"' \
  <<<"$done_job" >/dev/null || fail "job did not succeed: $done_job"
api models.sh | jq -e --arg m "trained-$id" '.active.name == $m and .active.state == "ready" and ([.models[].name] | index($m) != null)' \
  >/dev/null || fail "models: $(api models.sh)"

step "ask which anchor is being stirred, in a later round's stir"
# Ask during the circling of the first stir round that starts after the new
# model took over (rounds are seeds 2, 3, ...), so that the model reads the
# spoon's pair from its start, as it learnt it (under load the job can end in
# any part of a round; before jobs trained with late starts, a pair the model
# took over during the stir's approach read pour in 5 of 6 runs, 2026-12-24).
# The model has two episodes to learn from, so it may misread one round, and
# perception may misread one too (stir seed 2's white sleeve was anchored as
# two soup bowls, the pair recognised as stirring, until the classifier knew
# how high a cluster floats; then no anchor of the pair affords stirring):
# ask in up to two stir rounds, and fail when neither names the stir's objects
# (the bowl or the spoon, or as the pair's partner; recognition may pair the
# moved bowl with a cup beside it) with, given the ConceptNet extract, an
# anchor whose evidence carries edges that it affords stirring.
stirred() {
  jq -e '.action == "stir" and ((.category == "soup_bowl" or .category == "wooden_spoon") or
         (.with | test("^(soup-bowl|wooden-spoon)-[0-9]+$")))' <<<"$1" >/dev/null || return 1
  [ -n "$kb" ] || return 0
  q=$(api query.sh stir) || fail "query: $q"
  jq -e '[.anchors[] | .evidence.affordance // empty | select(.affords and (.edges | length) > 0)] | length > 0' <<<"$q" \
    >/dev/null || { echo "round $seed: no ConceptNet evidence in the stir answer: $q"; return 1; }
}
start=$round_end
cuts=$(jq -n --argjson a "$stir_end" --argjson b "$round_end" '[$a, $b]')  # where a scenario begins
asked=0
answer=""
good=no
for seed in 2 3 4 5 6 7; do  # more rounds than two asks need: a job may end late under load
  s_truth=$("$ANCHORD" simulate --scenario stir --seed $seed --truth-only)
  p_truth=$("$ANCHORD" simulate --scenario pour --seed $seed --truth-only)
  round_start=$start
  ask_at=$(jq -n --argjson s "$start" --argjson t "$s_truth" '$s + $t.action_window.start + 1.5')
  start=$(jq -n --argjson s "$start" --argjson a "$s_truth" --argjson b "$p_truth" '$s + $a.duration + $b.duration')
  cuts=$(jq -n --argjson c "$cuts" --argjson s "$round_start" --argjson a "$s_truth" --argjson e "$start" '$c + [$s + $a.duration, $e]')
  now=$(api health.sh | jq '.last_frame_stamp')
  jq -en --argjson r "$round_start" --argjson n "$now" '$r > $n + 0.5' >/dev/null || continue
  for _ in $(seq 900); do
    last=$(api health.sh | jq '.last_frame_stamp')
    jq -en --argjson l "$last" --argjson a "$ask_at" '$l >= $a' >/dev/null && break
    sleep 0.1
  done
  answer=$("$PLANNER" --port "$PORT" --timeout-s 20) || answer="none: $answer"
  echo "round $seed: $answer"
  if stirred "$answer"; then good=yes; break; fi
  asked=$((asked + 1))
  [ "$asked" -lt 2 ] || break
done
[ "$good" = yes ] || fail "stirred: $answer ($(api actions.sh | jq -c '.live'))"

# Each scenario is a new scene: a pair of anchors recognised before it began
# ended there (the last stir's spoon does not go on into the next pour).
now=$(api health.sh | jq '.last_frame_stamp')
acts=$(api actions.sh) || fail "actions: $acts"
across=$(jq -c --argjson cuts "$cuts" --argjson now "$now" '[(.finished + .live)[] as $p | $cuts[] | select(. < $now) as $c |
  select($p.start < $c - 0.02 and ($p.end == null or $p.end > $c + 0.02)) | {action_id: $p.action_id, anchors: $p.anchors, cut: $c}]' \
  <<<"$acts")
[ "$across" = "[]" ] || fail "pairs went on across a change of scenario: $across"
api ask.sh "what is the person doing?" | jq -e '.kind == "doing"' >/dev/null || fail "doing: $(api ask.sh 'what is the person doing?')"
out=$(api ask.sh "colourless green ideas?" 2>&1)
[ $? -eq 22 ] && jq -e '.error.code == 422 and .error.details.field == "question"' <<<"$out" >/dev/null || fail "ask: $out"

step "metrics and the OpenAPI document"
api metrics.sh | grep -q '^anchord_frames_received_total' || fail "metrics"
api openapi.sh | jq -e '.openapi | startswith("3.")' >/dev/null || fail "openapi"

step "bad input through curl, and the daemon keeps serving"
out=$(ANCHORD_TOKEN=wrong api train.sh '{}' 2>&1)
[ $? -eq 22 ] && jq -e '.error.code == 403' <<<"$out" >/dev/null || fail "wrong token: $out"
out=$(api train.sh '{"kind": 3}' 2>&1)
[ $? -eq 22 ] && jq -e '.error.code == 400 and .error.details.field == "kind"' <<<"$out" >/dev/null || fail "wrong type: $out"
code=$(curl -s -o /dev/null -w '%{http_code}' --path-as-is "$ANCHORD_URL/api/v1/../../etc/passwd")
[ "$code" = 400 ] || fail "path traversal answered $code"
api health.sh | jq -e '.status == "ok"' >/dev/null || fail "the daemon stopped serving"
stop_daemon TERM
echo "ok: labelled, trained and asked through the curl scripts"
