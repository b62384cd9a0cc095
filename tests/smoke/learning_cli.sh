#!/usr/bin/env bash
# The learning commands as a user runs them, on a tiny synthetic data set
# written here (10 episodes, 2 per action): bad input exits with a message
# naming it; train, evaluate complexity and (with ../shared/data) evaluate
# real-actions run end to end and print what they promise.
ANCHORD=$1
DATA=${2:-}
. "$(dirname "$0")/lib.sh"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

expect_exit() {  # expect_exit CODE TEXT ARGS...
  local code=$1 text=$2; shift 2
  local out rc
  out=$("$ANCHORD" "$@" 2>&1); rc=$?
  [ "$rc" -eq "$code" ] || fail "anchord $* exited $rc, not $code: $out"
  grep -qF -- "$text" <<<"$out" || fail "anchord $* did not say '$text': $out"
  echo "ok: anchord $* -> $code, '$text'"
}

# Each action moves the first anchor its own way for 3 s at 10 Hz; the second stands.
awk 'BEGIN {
  split("pour put stir grate slice", actions, " ");
  printf "{\"format\": \"anchord-action-dataset\", \"version\": 1, \"episodes\": [";
  n = 0;
  for (i = 1; i <= 5; ++i) for (s = 1; s <= 2; ++s) {
    if (n++) printf ",";
    printf "{\"scenario\": \"%s\", \"seed\": %d, \"action\": \"%s\", \"anchor_a\": \"a-1\", \"anchor_b\": \"b-1\", ", actions[i], s, actions[i];
    t = ""; a = ""; b = "";
    for (k = 0; k < 30; ++k) {
      u = k / 10.0; w = 1 + i + 0.1 * s;
      x = 0.02 * i * sin(w * u); y = 0.01 * s * cos(w * u); z = 0.01 * i * u;
      t = t (k ? "," : "") u; a = a (k ? "," : "") "[" x "," y "," z "]"; b = b (k ? "," : "") "[0.2,0.1,0]";
    }
    printf "\"t\": [%s], \"a\": [%s], \"b\": [%s]}", t, a, b;
  }
  printf "]}\n";
}' >"$dir/tiny.json"
echo '{"format": "anchord-action-dataset", "version": 1, "episodes": [{"t": 3}]}' >"$dir/broken.json"

expect_exit 2 "--data FILE is required" train --out "$dir/m.json"
expect_exit 2 "--model 'svm' is not hmm, crbm or lstm" train --data "$dir/tiny.json" --model svm --out "$dir/m.json"
expect_exit 2 "signals: 'speed'" train --data "$dir/tiny.json" --signals speed --out "$dir/m.json"
expect_exit 2 "split: 'odd'" train --data "$dir/tiny.json" --split odd --out "$dir/m.json"
expect_exit 2 "--late-starts: '1.5' is not a share in (0, 1)" train --data "$dir/tiny.json" --late-starts 0.25,1.5 --out "$dir/m.json"
expect_exit 2 "--late-starts: 'x' is not a share in (0, 1)" train --data "$dir/tiny.json" --late-starts x --out "$dir/m.json"
expect_exit 2 "model: lstm has no order to set" train --data "$dir/tiny.json" --model lstm --order 5 --out "$dir/m.json"
expect_exit 1 "dataset: no file $dir/none.json" train --data "$dir/none.json" --out "$dir/m.json"
expect_exit 1 "$dir/broken.json" train --data "$dir/broken.json" --out "$dir/m.json"
expect_exit 2 "--segment 'diagonal' is not action-window or motion" dataset build --out "$dir/d.json" --segment diagonal
expect_exit 2 "unknown evaluation 'vibes'" evaluate vibes
expect_exit 2 "--actions: unknown scenario 'juggle'" evaluate tracking --actions stir,juggle
expect_exit 2 "--scenarios must be in [1, 1000] for tracking" evaluate tracking --scenarios 0
expect_exit 2 "--tracker 'fast'; use annealed or single" evaluate tracking --tracker fast
expect_exit 2 "--models: 'svm'" evaluate complexity --data "$dir/tiny.json" --models svm
expect_exit 2 "real-actions needs --take" evaluate real-actions --model-files "$dir/m.json"
expect_exit 2 "--scenarios must be in [1, 10000]" evaluate classifier --scenarios 0
expect_exit 2 "--actions '$dir/none.json' is not builtin, none or a model file" serve --actions "$dir/none.json"

out=$("$ANCHORD" train --data "$dir/tiny.json" --model lstm --hidden 8 --max-epochs 3 --out "$dir/m.json" --json 2>/dev/null) ||
  fail "train failed: $out"
jq -e '.model == "lstm" and (.per_sample_accuracy | type == "number") and .samples > 0' <<<"$out" >/dev/null ||
  fail "train --json printed $out"
jq -e '.format == "anchord-action-model" and .kind == "lstm" and (.classes | length) == 5' "$dir/m.json" >/dev/null ||
  fail "the model file is not a 5-class lstm model"
echo "ok: train wrote a model and printed its scores"

out=$("$ANCHORD" evaluate complexity --data "$dir/tiny.json" --models lstm --max-epochs 1 --json 2>/dev/null) ||
  fail "evaluate complexity failed: $out"
jq -e '[.points[] | select(.model == "lstm" and .parameter == "hidden") | .value] == [10, 25, 50, 75, 100]' <<<"$out" \
  >/dev/null || fail "evaluate complexity printed $out"
echo "ok: evaluate complexity gave the LSTM's five sizes"

# The built-in classifier (trained into this folder first) on two scenarios
# it was not trained on: every cluster is counted once, under its true category.
out=$(ANCHORD_DATA_DIR="$dir/data" "$ANCHORD" evaluate classifier --scenarios 2 --json 2>/dev/null) ||
  fail "evaluate classifier failed: $out"
jq -e '.clusters > 0 and .clusters == ([.categories[].clusters] | add) and (.accuracy >= 0 and .accuracy <= 1) and
       ([.categories[].category] | index("hand") != null) and
       all(.categories[]; .clusters - (.recall * .clusters | round) == ([.read_as[]] | add // 0))' <<<"$out" >/dev/null ||
  fail "evaluate classifier printed $out"
[ -f "$dir/data/models/builtin_classifier-v2.json" ] || fail "evaluate classifier did not cache the classifier"
echo "ok: evaluate classifier scored $(jq .clusters <<<"$out") clusters"

take=$DATA/trajectories/bimacs_zed/zed_derived_data/subject_2/task_1_k_cooking/take_0/3d_objects
truth=$DATA/trajectories/bimacs_zed/zed_data_ground_truth/subject_2/task_1_k_cooking/take_0.json
[ -n "$DATA" ] && [ -d "$take" ] || { echo "SKIP: the bimacs take is not in ../shared/data; the rest passed"; exit 0; }
out=$("$ANCHORD" evaluate real-actions --take "$take" --truth "$truth" --model-files "$dir/m.json" --json) ||
  fail "evaluate real-actions failed: $out"
jq -e '([.segments[].action] | sort) == ["pour", "stir"] and
       ([.segments[].predicted] | all(. as $p | ["pour","put","stir","grate","slice"] | index($p) != null))' \
  <<<"$out" >/dev/null || fail "evaluate real-actions printed $out"
echo "ok: evaluate real-actions predicted the take's stir and pour segments"
