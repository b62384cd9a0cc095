#!/usr/bin/env bash
# GET /api/v1/jobs: every training job.
# usage: jobs.sh
# Host and token: ANCHORD_URL, ANCHORD_TOKEN (see lib.sh).
source "$(dirname "$0")/lib.sh"
anchord_request GET /api/v1/jobs
