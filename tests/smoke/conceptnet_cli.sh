#!/usr/bin/env bash
# anchord conceptnet as a user runs it: import the real edges of
# ../shared/data/conceptnet into a database file, ask the paper's Table 3
# question, and refuse bad input with a message naming it.
ANCHORD=$1
DATA=${2:-}
. "$(dirname "$0")/lib.sh"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
db=$dir/anchord.db

out=$("$ANCHORD" conceptnet 2>&1); [ $? -eq 2 ] || fail "bare conceptnet did not exit 2: $out"
out=$("$ANCHORD" conceptnet frobnicate --db "$db" 2>&1); [ $? -eq 2 ] && grep -q "unknown action 'frobnicate'" <<<"$out" ||
  fail "an unknown action: $out"
out=$("$ANCHORD" conceptnet affords spoon --db "$db" 2>&1); [ $? -eq 2 ] && grep -q "affords takes 2 argument" <<<"$out" ||
  fail "a missing argument: $out"
out=$("$ANCHORD" conceptnet import "$dir/none.csv" --db "$db" 2>&1); [ $? -eq 1 ] && grep -q "no file or folder" <<<"$out" ||
  fail "a missing file: $out"
printf 'subject,subject_id,relation,object,object_id,surface_text,weight\na spoon,/c/en/spoon,UsedFor,stir,/c/en/stir,,x\n' \
  >"$dir/bad.csv"
out=$("$ANCHORD" conceptnet import "$dir/bad.csv" --db "$db" 2>&1); [ $? -eq 1 ] && grep -q "line 2" <<<"$out" ||
  fail "a malformed file: $out"
echo "ok: bad input exits with a message naming it"

folder=$DATA/conceptnet/kitchen_robot_kg_requests_output
[ -n "$DATA" ] && [ -d "$folder" ] || skip "../shared/data/conceptnet is absent"
out=$("$ANCHORD" conceptnet import "$folder" --db "$db") || fail "import failed: $out"
grep -q "flattened format; 31 files, 11023 rows" <<<"$out" || fail "import said: $out"
again=$("$ANCHORD" conceptnet import "$folder" --db "$db") || fail "second import failed"
grep -q "^imported 0 edges" <<<"$again" || fail "a second import added edges: $again"
out=$("$ANCHORD" conceptnet affords "wooden spoon" stir --db "$db") || fail "affords failed"
grep -q "^/c/en/wooden_spoon affords stir" <<<"$out" || fail "wooden spoon / stir: $out"
out=$("$ANCHORD" conceptnet affords nematode stir --db "$db") || fail "affords failed"
grep -q "^/c/en/nematode does not afford stir: score 0.000" <<<"$out" || fail "nematode / stir: $out"
out=$("$ANCHORD" conceptnet related spoon fork --db "$db") || fail "related failed"
grep -q "^/c/en/spoon ~ /c/en/fork: 0\.9" <<<"$out" || fail "related spoon fork: $out"
out=$("$ANCHORD" conceptnet top stir --db "$db") || fail "top failed"
head -n1 <<<"$out" | grep -q "^/c/en/spoon affords stir" || fail "top stir: $out"
echo "ok: the offline base answers spoon/stir, not nematode/stir"
