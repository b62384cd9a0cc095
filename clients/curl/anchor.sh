#!/usr/bin/env bash
# GET /api/v1/anchors/{anchor_id}: one anchor.
# usage: anchor.sh ANCHOR_ID
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
[[ $# -ge 1 ]] || { echo "usage: $0 ANCHOR_ID" >&2; exit 2; }
anchord_request GET "/api/v1/anchors/$(anchord_urlencode "$1")"
