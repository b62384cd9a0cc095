#!/usr/bin/env bash
# GET /api/v1/health: what the daemon is doing (source, frame rate, models).
# usage: health.sh
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
anchord_request GET /api/v1/health
