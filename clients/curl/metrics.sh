#!/usr/bin/env bash
# GET /metrics: Prometheus text (frame rate, stage times, anchors, clients, requests).
# usage: metrics.sh
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
anchord_request GET /metrics
