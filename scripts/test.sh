#!/usr/bin/env bash
# Installs what is missing, builds Release with tests, and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."

./scripts/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release
ctest --preset release --parallel 2
