#!/usr/bin/env bash
# Run a command inside the project environment: scripts/run.sh hilare demo-framework
set -euo pipefail
# shellcheck source=scripts/env.sh
source "$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/env.sh"
exec "$@"
