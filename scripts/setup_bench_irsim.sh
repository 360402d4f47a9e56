#!/usr/bin/env bash
# Create .venv-bench, a venv used only by the ir-sim comparison of scripts/bench_models.py.
# ir-sim (PyPI `ir-sim`) and its dependencies never go into the project venv (.venv): the
# benchmark runs ir-sim in a child process with .venv-bench/bin/python.
#   scripts/setup_bench_irsim.sh            # create or update .venv-bench
#   IRSIM_VERSION=2.12.0 scripts/setup_bench_irsim.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${BENCH_VENV:-$root/.venv-bench}"
python="${BENCH_PYTHON:-python3.11}"
spec="ir-sim==${IRSIM_VERSION:-2.12.0}"  # the version measured in BENCHMARKS.md
if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --upgrade pip
# Headless: matplotlib is an ir-sim dependency, the Agg backend is selected by the benchmark.
"$venv/bin/python" -m pip install --quiet "$spec" numpy shapely pyyaml
"$venv/bin/python" - <<'EOF'
from importlib import metadata
print("ir-sim", metadata.version("ir-sim"), "installed")
import irsim  # noqa: F401
EOF
