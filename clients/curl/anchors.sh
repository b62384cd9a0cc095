#!/usr/bin/env bash
# GET /api/v1/anchors: the anchor space now, or as it was (QUERY e.g. "at=1797212193&category=mug").
# usage: anchors.sh [QUERY]
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
anchord_request GET "/api/v1/anchors${1:+?$1}"
