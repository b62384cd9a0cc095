#!/usr/bin/env bash
# GET /api/v1/actions: online action recognition, live and just finished (QUERY e.g. "anchor_id=mug-1").
# usage: actions.sh [QUERY]
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
anchord_request GET "/api/v1/actions${1:+?$1}"
