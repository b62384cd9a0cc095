#!/usr/bin/env bash
# GET /api/v1/conceptnet/relatedness: how related two concepts are.
# usage: conceptnet-relatedness.sh NODE1 NODE2
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
[[ $# -eq 2 ]] || { echo "usage: $0 NODE1 NODE2" >&2; exit 2; }
anchord_request GET "/api/v1/conceptnet/relatedness?node1=$(anchord_urlencode "$1")&node2=$(anchord_urlencode "$2")"
