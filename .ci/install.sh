#!/usr/bin/env bash
# What the browser tests and the API fuzzer need besides the Rust build: Debian's chromium,
# the web app's pinned npm packages (web/package-lock.json) and schemathesis in a venv (from
# PyPI, pinned in schemathesis-requirements.txt). `.ci/run` starts this beside `cargo test`
# so that the downloads overlap the compilation; web.sh and schemathesis.sh call it again,
# and it returns at once when everything is there.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v chromium > /dev/null; then
    apt-get install -y -qq chromium > /dev/null || { apt-get update -qq && apt-get install -y -qq chromium > /dev/null; }
fi
if [ ! -f web/node_modules/.package-lock.json ] || [ web/package-lock.json -nt web/node_modules/.package-lock.json ]; then
    (cd web && npm ci --no-audit --no-fund --loglevel=error)
fi
venv=${TMPDIR:-/tmp}/mammasim-schemathesis-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q --disable-pip-version-check -r .ci/schemathesis-requirements.txt
