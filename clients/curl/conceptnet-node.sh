#!/usr/bin/env bash
# GET /api/v1/conceptnet/c/en/{term}: a ConceptNet node and its edges.
# usage: conceptnet-node.sh TERM
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
[[ $# -eq 1 ]] || { echo "usage: $0 TERM" >&2; exit 2; }
anchord_request GET "/api/v1/conceptnet/c/en/$(anchord_urlencode "$1")"
