#!/usr/bin/env bash
# The README's test command: bootstrap with the test dependencies, build, run every test
# (unit, integration against a real server on 127.0.0.1, browser e2e) under CTest.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${ORBITLAB_BUILD_DIR:-$root/build}
"$root/deploy/bootstrap.sh" --tests
ctest --test-dir "$build" --output-on-failure -j2 "$@"
