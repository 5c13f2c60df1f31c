"""Benchmark (not a test): serving a ~4 MB JSON result and the dashboard's largest file with a
browser's Accept-Encoding against identity, for gzip levels 1, 6 and 9 (#14 item 12). Brotli is
no longer offered: the server answers br-only clients uncompressed. Prints median seconds and
sizes side by side; run on a quiet machine:
  PYTHONPATH=build/python:clients/python /usr/bin/python3 tests/bench/http_compression_bench.py"""

import http.client
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import OrbitlabServer, example  # noqa: E402

ENCODINGS = {"identity": {}, "browser (gzip, br)": {"Accept-Encoding": "gzip, deflate, br, zstd"}}


def timed(port, path, headers, repeats=7):
    times, size = [], 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
        conn.request("GET", path, headers=headers)
        body = conn.getresponse().read()
        conn.close()
        times.append(time.perf_counter() - t0)
        size = len(body)
    return statistics.median(times), size


def main():
    print(f"{'gzip level':>10} {'what':>22} {'encoding':>20} {'median s':>9} {'bytes':>10}")
    for level in (1, 6, 9):
        server = OrbitlabServer("--workers", "1", "--http-gzip-level", str(level)).start()
        try:
            spec = example("orbit-leo-j2-1day")
            spec.update(name="four-megabytes", duration_s=86400, sample_interval_s=7.2)  # ~12 000 samples
            job = server.wait(server.submit(spec)["id"], timeout_s=120)
            for what, path in (("result JSON", f"/v1/jobs/{job['id']}/result"),
                               ("three.core.js", "/vendor/three.core.js")):
                for name, headers in ENCODINGS.items():
                    seconds, size = timed(server.http_port, path, headers)
                    print(f"{level:>10} {what:>22} {name:>20} {seconds:>9.3f} {size:>10}")
        finally:
            server.cleanup()


if __name__ == "__main__":
    main()
