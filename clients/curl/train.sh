#!/usr/bin/env bash
# POST /api/v1/models/train: starts a training job (BODY e.g. '{"kind": "hmm", "builtin_data": false}'); prints the job.
# usage: train.sh [BODY]
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
body=${1:-"{}"}
anchord_request POST /api/v1/models/train "$body"
