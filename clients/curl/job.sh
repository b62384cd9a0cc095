#!/usr/bin/env bash
# GET /api/v1/jobs/{ID}: a training job; with --wait S, polls until it ends (at most S seconds) and fails unless it succeeded.
# usage: job.sh ID [--wait S]
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
[[ $# -eq 1 || ( $# -eq 3 && "$2" == --wait ) ]] || { echo "usage: $0 ID [--wait S]" >&2; exit 2; }
if [[ $# -eq 1 ]]; then anchord_request GET "/api/v1/jobs/$1"; exit; fi
deadline=$(( $(date +%s) + $3 ))
while :; do
  job=$(anchord_request GET "/api/v1/jobs/$1")
  state=$(jq -r .state <<<"$job")
  case "$state" in
    succeeded) printf '%s\n' "$job"; exit 0 ;;
    failed|cancelled) printf '%s\n' "$job" >&2; exit 1 ;;
  esac
  (( $(date +%s) < deadline )) || { printf '%s\n' "$job" >&2; echo "job $1 still $state after $3 s" >&2; exit 1; }
  sleep 0.5
done
