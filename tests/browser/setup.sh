#!/usr/bin/env bash
# ctest browser_setup: installs playwright-core, pinned by package-lock.json,
# into the build tree (npm ci; the source tree gets no node_modules).
# Skips (77) where the browser test cannot run: no Chromium, no Node.js/npm
# (deploy/install-deps warns when it cannot install them). A failing npm ci
# is a failure.
set -u
SRC=$1 PREFIX=$2
skip() { echo "SKIP: $*"; exit 77; }
CHROMIUM=${ANCHORD_TEST_CHROMIUM:-/usr/bin/chromium}
[ -x "$CHROMIUM" ] || skip "$CHROMIUM is absent: Debian's chromium package could not be installed (see deploy/install-deps); the browser test skips"
command -v node >/dev/null || skip "node is not on PATH (deploy/install-deps could not install nodejs); the browser test skips"
command -v npm >/dev/null || skip "npm is not on PATH (deploy/install-deps could not install npm); the browser test skips"
major=$(node -p 'process.versions.node.split(".")[0]')
[ "$major" -ge 18 ] || { echo "FAIL: node $(node --version) is older than 18, which playwright-core needs" >&2; exit 1; }

mkdir -p "$PREFIX"
# npm ci only when the lock changed since the last install.
if cmp -s "$SRC/package-lock.json" "$PREFIX/package-lock.json" && [ -f "$PREFIX/node_modules/playwright-core/package.json" ]; then
  echo "playwright-core $(node -p "require('$PREFIX/node_modules/playwright-core/package.json').version") already installed in $PREFIX"
  exit 0
fi
cp "$SRC/package.json" "$SRC/package-lock.json" "$SRC/.npmrc" "$PREFIX/"
echo "npm ci in $PREFIX (node $(node --version), npm $(npm --version))"
if ! (cd "$PREFIX" && npm ci --no-audit --no-fund); then
  rm -f "$PREFIX/package-lock.json"
  echo "FAIL: npm ci could not install playwright-core from tests/browser/package-lock.json" >&2
  exit 1
fi
echo "installed playwright-core $(node -p "require('$PREFIX/node_modules/playwright-core/package.json').version") in $PREFIX"
