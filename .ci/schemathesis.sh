#!/usr/bin/env bash
# API fuzzing: schemathesis against the `mammasim` binary that `cargo test` built, on a fresh
# data folder with the built-in subjects and one worker. Every check that can be held to
# openapi.yaml is on; the stateful phase follows its links (submit -> status, result, mesh,
# curves, cancel). The request example of POST /v1/jobs is a valid job, so some jobs run.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${MAMMASIM_BIN:-${CARGO_TARGET_DIR:-target}/debug/mammasim}
venv=${TMPDIR:-/tmp}/mammasim-schemathesis-venv
./.ci/install.sh
data=$(mktemp -d)
port=${SCHEMATHESIS_PORT:-18181}
"$bin" serve --bind "127.0.0.1:$port" --data-dir "$data" --workers 1 > "$data/serve.log" 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true; wait $pid 2>/dev/null || true; rm -rf "$data"' EXIT
url="http://127.0.0.1:$port"
python3 - "$url" <<'PY'
import sys, time, urllib.request
for _ in range(300):
    try:
        urllib.request.urlopen(sys.argv[1] + "/readyz", timeout=1)
        sys.exit(0)
    except Exception:
        time.sleep(0.1)
sys.exit("the service did not become ready")
PY
"$venv/bin/schemathesis" run openapi.yaml --url "$url" \
    --checks not_a_server_error,status_code_conformance,content_type_conformance,response_schema_conformance \
    --max-examples "${SCHEMATHESIS_EXAMPLES:-10}" --max-time "${SCHEMATHESIS_SECONDS:-60}" \
    --generation-database none --seed 17 --request-timeout 20
# the valid example really ran: at least one job succeeded
python3 - "$url" <<'PY'
import json, sys, time, urllib.request
deadline = time.time() + 60
while True:
    page = json.load(urllib.request.urlopen(sys.argv[1] + "/v1/jobs?status=succeeded&page_size=500"))
    if page["jobs"]:
        print(f"schemathesis: {len(page['jobs'])} job(s) succeeded")
        break
    if time.time() > deadline:
        sys.exit("schemathesis: no generated job succeeded")
    time.sleep(1)
PY
