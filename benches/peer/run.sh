#!/usr/bin/env bash
# Peer comparison (issue 20 item 7): mammasim against FEniCSx (dolfinx) on the same gravity
# problem and mesh. Creates benches/peer/.venv with FEniCSx from the package index if missing,
# then runs compare.py; arguments are passed on (see `run.sh --help`).
#
#   cargo build --release                       # the prerequisite (or MAMMASIM_BIN=...)
#   benches/peer/run.sh                         # 20 mm phantom, tet4 vs P1, default vs Taylor-Hood
#   benches/peer/run.sh --sizes 40,20 --threads 1,2 --reps 5
#
# Environment: MAMMASIM_BIN (default target/release/mammasim), PEER_VENV (default
# benches/peer/.venv), PEER_PYTHON (a Python >= 3.12 to create the venv with).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
venv="${PEER_VENV:-$here/.venv}"
export MAMMASIM_BIN="${MAMMASIM_BIN:-$repo/target/release/mammasim}"

if [ ! -x "$venv/bin/python" ] || ! LD_LIBRARY_PATH="$venv/lib" "$venv/bin/python" -c "import dolfinx" 2>/dev/null; then
    py="${PEER_PYTHON:-}"
    if [ -z "$py" ]; then
        for c in python3.13 python3.12 "$HOME/.pyenv/versions/3.12.1/bin/python"; do
            if command -v "$c" >/dev/null 2>&1 && "$c" -c 'import sys; sys.exit(sys.version_info < (3, 12))'; then
                py="$c"; break
            fi
        done
    fi
    if [ -z "$py" ]; then
        echo "need Python >= 3.12 for dolfinx-solver-real: set PEER_PYTHON" >&2; exit 1
    fi
    echo "creating $venv with $py" >&2
    "$py" -m venv "$venv"
    "$venv/bin/python" -m pip install --upgrade pip >&2
    "$venv/bin/python" -m pip install dolfinx-solver-real numpy >&2
fi

# the mpich wheel puts libmpi.so.12 in the venv's lib/, which the loader does not search
export LD_LIBRARY_PATH="$venv/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
exec "$venv/bin/python" "$here/compare.py" --python "$venv/bin/python" "$@"
