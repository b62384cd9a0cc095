#!/usr/bin/env bash
# anchord serve's security flags (README.md, API, Security): a --bind that is
# not loopback without a token refuses to start (non-zero, saying why) before
# anything else starts; a malformed token is refused; with a token from
# $ANCHORD_TOKEN or from the config file's "token" key it serves and reads
# stay open (the write rules themselves: tests/server/api_security_test.cc).
ANCHORD=$1
. "$(dirname "$0")/lib.sh"
tmp=$(mktemp -d)
trap 'kill "$PID" 2>/dev/null; rm -rf "$tmp"' EXIT
PID=
common=(--source sim --classifier none --actions none --conceptnet-offline --db "" --data-dir "$tmp")

out=$(timeout 20 env -u ANCHORD_TOKEN "$ANCHORD" serve --bind 0.0.0.0 --port 0 "${common[@]}" 2>&1); rc=$?
{ [ "$rc" -ne 0 ] && [ "$rc" -ne 124 ]; } || fail "--bind 0.0.0.0 without a token exited $rc (124 = hung): $out"
grep -q "refusing to listen on 0.0.0.0 without a token" <<<"$out" || fail "no reason given: $out"
echo "ok: --bind 0.0.0.0 without a token exits $rc"

out=$(timeout 20 "$ANCHORD" serve --bind 0.0.0.0 --port 0 --token short "${common[@]}" 2>&1); rc=$?
{ [ "$rc" -ne 0 ] && [ "$rc" -ne 124 ]; } || fail "--token short exited $rc: $out"
grep -q "the token must be 16 to 256 printable ASCII characters" <<<"$out" || fail "no reason given: $out"
echo "ok: a short token exits $rc"

token=smoke-token-0123456789
ANCHORD_TOKEN=$token serve_on "$tmp/env.log" "$ANCHORD" serve --bind 0.0.0.0 --port 0 "${common[@]}"
code=$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$PORT/api/v1/health")
[ "$code" = 200 ] || fail "a read with a token configured got $code"
echo "ok: ANCHORD_TOKEN: bound 0.0.0.0:$PORT, reads open"
stop_daemon TERM

printf '{"bind": "0.0.0.0", "token": "%s", "rate-limit": 5, "rate-burst": 10}\n' "$token" >"$tmp/anchord.json"
serve_on "$tmp/config.log" env -u ANCHORD_TOKEN "$ANCHORD" serve --config "$tmp/anchord.json" --port 0 "${common[@]}"
code=$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$PORT/api/v1/openapi.json")
[ "$code" = 200 ] || fail "GET /api/v1/openapi.json got $code"
curl -s "http://127.0.0.1:$PORT/api/v1/openapi.json" | jq -e '.openapi == "3.1.0"' >/dev/null || fail "not the OpenAPI document"
echo "ok: config file token: serving, /api/v1/openapi.json embedded"
stop_daemon TERM
echo "4 passed, 0 failed"
