#!/usr/bin/env bash
# ctest browser_dashboard: runs dashboard.test.mjs with Node.js, or skips
# (77) saying why where Node.js could not be installed.
# ANCHORD_TEST_CHROMIUM names another Chromium (default /usr/bin/chromium).
command -v node >/dev/null || { echo "SKIP: node is not on PATH (deploy/install-deps could not install nodejs); the browser test skips"; exit 77; }
exec node "$(dirname "$0")/dashboard.test.mjs" --chromium "${ANCHORD_TEST_CHROMIUM:-/usr/bin/chromium}" "$@"
