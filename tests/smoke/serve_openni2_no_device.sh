#!/usr/bin/env bash
# With no camera attached, anchord serve --source openni2 exits non-zero
# within 5 s and says that no device was found.
ANCHORD=$1
. "$(dirname "$0")/lib.sh"
start=$(date +%s%N)
out=$(timeout 10 "$ANCHORD" serve --source openni2 --port 0 2>&1); rc=$?
ms=$(( ($(date +%s%N) - start) / 1000000 ))
if [ "$rc" -eq 0 ] || [ "$rc" -eq 124 ]; then
  fail "anchord serve --source openni2 exited $rc (124 = hung): $out"
fi
grep -q "no OpenNI2 device found" <<<"$out" || fail "message does not say no device was found: $out"
[ "$ms" -le 5000 ] || fail "took $ms ms (limit 5000)"
echo "ok: exit $rc in $ms ms: $out"
echo "1 passed, 0 failed"
