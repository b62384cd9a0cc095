#!/usr/bin/env bash
# POST /api/v1/ask: a question in English ("which anchor is being stirred?").
# usage: ask.sh QUESTION
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
[[ $# -ge 1 ]] || { echo "usage: $0 QUESTION" >&2; exit 2; }
anchord_request POST /api/v1/ask "$(jq -cn --arg q "$1" '{question: $q}')"
