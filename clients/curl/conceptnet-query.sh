#!/usr/bin/env bash
# GET /api/v1/conceptnet/query: ConceptNet edges (QUERY e.g. "node=/c/en/spoon&rel=/r/UsedFor&limit=5").
# usage: conceptnet-query.sh QUERY
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
[[ $# -eq 1 ]] || { echo "usage: $0 QUERY" >&2; exit 2; }
anchord_request GET "/api/v1/conceptnet/query?$1"
