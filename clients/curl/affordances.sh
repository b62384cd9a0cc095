#!/usr/bin/env bash
# GET /api/v1/affordances: does CONCEPT afford ACTION (ConceptNet, with its evidence).
# usage: affordances.sh CONCEPT ACTION
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
[[ $# -eq 2 ]] || { echo "usage: $0 CONCEPT ACTION" >&2; exit 2; }
anchord_request GET "/api/v1/affordances?concept=$(anchord_urlencode "$1")&action=$(anchord_urlencode "$2")"
