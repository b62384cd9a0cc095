#!/usr/bin/env bash
# GET /api/v1/query: which anchors take part in an action, now or at a past time.
# usage: query.sh ACTION [ROLE [AT]]     e.g. query.sh stir patient
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
[[ $# -ge 1 ]] || { echo "usage: $0 ACTION [ROLE [AT]]" >&2; exit 2; }
query="action=$(anchord_urlencode "$1")"
[[ -n "${2-}" ]] && query+="&role=$(anchord_urlencode "$2")"
[[ -n "${3-}" ]] && query+="&at=$(anchord_urlencode "$3")"
anchord_request GET "/api/v1/query?${query}"
