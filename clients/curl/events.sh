#!/usr/bin/env bash
# GET /api/v1/events: the anchoring and action events (QUERY e.g. "kind=merge&limit=10").
# usage: events.sh [QUERY]
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
anchord_request GET "/api/v1/events${1:+?$1}"
