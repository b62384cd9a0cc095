#!/usr/bin/env bash
# GET /api/v1/anchors/{anchor_id}/history: its positions (QUERY e.g. "from=...&to=...&limit=10").
# usage: history.sh ANCHOR_ID [QUERY]
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
[[ $# -ge 1 ]] || { echo "usage: $0 ANCHOR_ID [QUERY]" >&2; exit 2; }
anchord_request GET "/api/v1/anchors/$(anchord_urlencode "$1")/history${2:+?$2}"
