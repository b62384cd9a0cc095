#!/usr/bin/env bash
# GET /api/v1/episodes: the labelled episodes (QUERY e.g. "action=slice&limit=5").
# usage: episodes.sh [QUERY]
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
anchord_request GET "/api/v1/episodes${1:+?$1}"
