#!/usr/bin/env bash
# The README's run command: bootstrap, then start orbitlab-server on loopback with the embedded
# SQLite store in ./data (override with ORBITLAB_DATA_DIR, ORBITLAB_HTTP, ORBITLAB_GRPC).
# Extra arguments go to the server (see `build/orbitlab-server --help`). Stop with Ctrl-C.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${ORBITLAB_BUILD_DIR:-$root/build}
"$root/deploy/bootstrap.sh"

http=${ORBITLAB_HTTP:-127.0.0.1:8080}
grpc=${ORBITLAB_GRPC:-127.0.0.1:50051}
data=${ORBITLAB_DATA_DIR:-$root/data}
cat >&2 <<MSG

  orbitlab dashboard:  http://$http/
  sample job (REST):   curl -s -X POST http://$http/v1/jobs -d @$root/clients/examples/orbit-leo-j2-1day.json
  sample job (gRPC):   $root/clients/orbitlab --server $grpc submit orbit-leo-j2-1day --watch

MSG
exec "$build/orbitlab-server" --http-listen "$http" --grpc-listen "$grpc" --data-dir "$data" "$@"
