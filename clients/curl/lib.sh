# Sourced by every script here: the daemon's address and token from the
# environment, and one curl call that prints the JSON body and fails (exit 22)
# on an HTTP error, printing the error body on stderr.
#   ANCHORD_URL    default http://127.0.0.1:8080
#   ANCHORD_TOKEN  sent as "Authorization: Bearer ..." when set (writes need it
#                  when the daemon has a token)
set -euo pipefail
ANCHORD_URL="${ANCHORD_URL:-http://127.0.0.1:8080}"
ANCHORD_URL="${ANCHORD_URL%/}"

# anchord_request METHOD PATH [JSON_BODY]
anchord_request() {
  local method="$1" path="$2" body="${3-}"
  local args=(-sS -X "$method" --max-time "${ANCHORD_TIMEOUT:-30}" -w '\n%{http_code}')
  [[ -n "${ANCHORD_TOKEN:-}" ]] && args+=(-H "Authorization: Bearer ${ANCHORD_TOKEN}")
  [[ -n "$body" ]] && args+=(-H 'Content-Type: application/json' --data-binary "$body")
  local out code
  out="$(curl "${args[@]}" "${ANCHORD_URL}${path}")" || { echo "anchord: cannot reach ${ANCHORD_URL}" >&2; return 7; }
  code="${out##*$'\n'}"
  out="${out%$'\n'*}"
  if [[ "$code" -ge 400 ]]; then
    printf '%s\n' "$out" >&2
    return 22
  fi
  printf '%s\n' "$out"
}

# anchord_urlencode TEXT: percent-encodes for a query string.
anchord_urlencode() {
  jq -rn --arg v "$1" '$v|@uri'
}
