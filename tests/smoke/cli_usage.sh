#!/usr/bin/env bash
# Usage errors exit 2 and name what was wrong; --help documents every flag.
ANCHORD=$1
. "$(dirname "$0")/lib.sh"

expect_usage() {  # expect_usage TEXT ARGS...
  local text=$1; shift
  local out rc
  out=$("$ANCHORD" "$@" 2>&1); rc=$?
  [ "$rc" -eq 2 ] || fail "anchord $* exited $rc, not 2: $out"
  grep -qF -- "$text" <<<"$out" || fail "anchord $* did not say '$text': $out"
  echo "ok: anchord $* -> 2, '$text'"
}

expect_usage "unknown flag '--bogus'" --bogus
expect_usage "unknown command 'frobnicate'" frobnicate
expect_usage "unknown flag '--bogus'" serve --bogus
expect_usage "rate 'fast'" serve --source pcd:x --rate fast
expect_usage "--port must be in [0, 65535]" serve --source pcd:x --port 70000
expect_usage "--intrinsics '1,2,3'" serve --source pcd:x --intrinsics 1,2,3
expect_usage "unknown kind 'camera'" serve --source camera:0
expect_usage "'--port'" serve --source pcd:x --port eighty
expect_usage "--tracker 'kalman'; use annealed or single" serve --source pcd:x --tracker kalman
expect_usage "--tracker 'kalman'; use annealed or single" bench perception --tracker kalman
expect_usage "--tracker 'kalman'; use annealed or single" models --data-dir /nonexistent --tracker kalman
expect_usage "--occluded-cost must be in [0, 18]" evaluate tracking --occluded-cost 20
expect_usage "--tracker-seed must be >= 0, not -1" evaluate tracking --tracker-seed -1

cfg=$(mktemp); trap 'rm -f "$cfg"' EXIT
echo '{"source": "pcd:x", "colour": "red"}' >"$cfg"
expect_usage "unknown key 'colour'" serve --config "$cfg"
echo '{"source": "pcd:x", "rate": "warp"}' >"$cfg"
expect_usage "rate 'warp'" serve --config "$cfg"
echo '{"source": "pcd:x", "tracker": "pcl"}' >"$cfg"
expect_usage "--tracker 'pcl'" serve --config "$cfg"

help=$("$ANCHORD" --help) || fail "--help exited non-zero"
for flag in --source --rate --loop --fps --intrinsics --depth-scale --port --bind --http-threads --data-dir --db --log-level --tracker --no-tracking --conceptnet-url --conceptnet-offline --no-feedback --config; do
  grep -qF -- "$flag" <<<"$help" || fail "--help does not document $flag"
done
echo "ok: --help documents every serve flag"
"$ANCHORD" --version | grep -q '^anchord [0-9]' || fail "--version"
echo "1 passed, 0 failed"
