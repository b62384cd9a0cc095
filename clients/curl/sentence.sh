#!/usr/bin/env bash
# POST /api/v1/sentences: label [FROM, TO] with a sentence (a stored episode).
# usage: sentence.sh TEXT FROM TO     (times: seconds since the epoch or ISO 8601 UTC)
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
[[ $# -ge 3 ]] || { echo "usage: $0 TEXT FROM TO" >&2; exit 2; }
anchord_request POST /api/v1/sentences "$(jq -cn --arg t "$1" --arg f "$2" --arg to "$3" '{text: $t, from: $f, to: $to}')"
