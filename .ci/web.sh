#!/usr/bin/env bash
# The browser app's end-to-end tests: Debian's chromium (installed here: no browser download
# is possible), playwright-core and the pinned libraries from npm (web/package-lock.json),
# against the `mammasim` binary that `cargo test` built.
set -euo pipefail
cd "$(dirname "$0")/.."
./.ci/install.sh
chromium --version 2> /dev/null || true
bin=${MAMMASIM_BIN:-${CARGO_TARGET_DIR:-target}/debug/mammasim}
export MAMMASIM_BIN=$(realpath "$bin")
(cd web && npm run --silent e2e)
