#!/usr/bin/env bash
# Installs what is missing (Debian packages, npm packages), configures and builds orbitlab.
# Idempotent and quick when nothing changed: packages are checked with dpkg-query, npm runs
# only when a package-lock.json changed, and the CMake build is incremental.
#   deploy/bootstrap.sh            what the server needs
#   deploy/bootstrap.sh --tests    also what the test suite needs (Chromium, playwright-core)
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${ORBITLAB_BUILD_DIR:-$root/build}
with_tests=0
[[ "${1:-}" == "--tests" ]] && with_tests=1

log() { printf '\033[1m[bootstrap]\033[0m %s\n' "$*" >&2; }

packages=(
  build-essential cmake pkg-config git ca-certificates curl
  libeigen3-dev libboost-dev libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  nlohmann-json3-dev libspdlog-dev libsqlite3-dev libpqxx-dev libpq-dev libcli11-dev libssl-dev zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-grpcio python3-protobuf python3-grpc-tools python3-numpy
)
(( with_tests )) && packages+=(chromium sqlite3 openssl clang libclang-rt-14-dev postgresql python3-yaml grpc-proto
  python3-venv python3-pip python3-setuptools python3-wheel)  # the pip-installed client's test
command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}\n' "$p" 2>/dev/null | grep -q '^install ok installed' || missing+=("$p")
done
if (( ${#missing[@]} )); then
  if [[ $(id -u) -ne 0 ]]; then
    log "missing Debian packages: ${missing[*]} (run as root to install them)"
    exit 1
  fi
  log "installing Debian packages: ${missing[*]}"
  apt-get update -q
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# npm ci only when the lock file differs from what was installed last time.
npm_install() {
  local dir=$1
  local stamp=$dir/node_modules/.orbitlab-lock
  if [[ -f $stamp ]] && cmp -s "$dir/package-lock.json" "$stamp"; then return; fi
  log "npm ci in ${dir#$root/}"
  (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error)
  cp "$dir/package-lock.json" "$stamp"
}
npm_install "$root/web"
(( with_tests )) && npm_install "$root/tests/e2e"
(( with_tests )) && npm_install "$root/tests/deploy"

if [[ ! -f $build/CMakeCache.txt ]]; then
  log "configuring $build"
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo
fi
log "building (-j2)"
cmake --build "$build" -j2

# The libFuzzer targets need clang: a build tree of their own, only those two targets.
if (( with_tests )); then
  fuzz_build=${ORBITLAB_FUZZ_BUILD_DIR:-$root/build-fuzz}
  if [[ ! -f $fuzz_build/CMakeCache.txt ]]; then
    log "configuring $fuzz_build (clang, libFuzzer)"
    cmake -S "$root" -B "$fuzz_build" -DORBITLAB_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ \
      -DCMAKE_BUILD_TYPE=RelWithDebInfo
  fi
  log "building the fuzz targets (-j2)"
  cmake --build "$fuzz_build" -j2 --target json_spec_fuzzer rest_request_fuzzer
fi
