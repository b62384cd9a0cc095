#!/usr/bin/env bash
# GET /api/v1/episodes/{episode_id}: one labelled episode.
# usage: episode.sh EPISODE_ID
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
[[ $# -ge 1 ]] || { echo "usage: $0 EPISODE_ID" >&2; exit 2; }
anchord_request GET "/api/v1/episodes/$(anchord_urlencode "$1")"
