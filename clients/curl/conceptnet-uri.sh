#!/usr/bin/env bash
# GET /api/v1/conceptnet/uri: the ConceptNet URI of English TEXT.
# usage: conceptnet-uri.sh TEXT
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
[[ $# -eq 1 ]] || { echo "usage: $0 TEXT" >&2; exit 2; }
anchord_request GET "/api/v1/conceptnet/uri?language=en&text=$(anchord_urlencode "$1")"
