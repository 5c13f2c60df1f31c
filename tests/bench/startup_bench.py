"""Benchmark (not a test): server start-up time against the size of its store (#14 item 10).
Fills a store with the largest orbit results (200 000 samples each) up to a few sizes, and at each
size prints the time from exec to ports.json (start-up now reads the header and schema only) beside
the time of the whole-file check it used to run (`--check-store`, PRAGMA quick_check). Tries to
drop the page cache first (root, not in every container); says whether it could.
  PYTHONPATH=build/python:clients/python /usr/bin/python3 tests/bench/startup_bench.py [MAX_MB]"""

import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import OrbitlabServer, example  # noqa: E402


def drop_caches():
    try:
        subprocess.run(["sync"], check=True)
        Path("/proc/sys/vm/drop_caches").write_text("3\n")
        return True
    except OSError:
        return False


def main():
    max_mb = float(sys.argv[1]) if len(sys.argv) > 1 else 300
    server = OrbitlabServer("--workers", "2", "--max-samples", "200000")
    spec = example("orbit-leo-two-body-1orbit")
    spec.update(duration_s=199990, sample_interval_s=1)
    spec["orbit"]["step_s"] = 1
    database = server.data_dir / "orbitlab.db"
    print(f"{'store MB':>9} {'start-up s':>11} {'--check-store s':>16} {'cold':>5}")
    try:
        target = 0
        while target <= max_mb:
            server.start()
            while (database.stat().st_size if database.exists() else 0) / 1e6 < target:
                server.wait(server.submit(dict(spec, name=f"fill-{time.time()}"))["id"], timeout_s=300)
            server.stop()
            size_mb = database.stat().st_size / 1e6
            cold = drop_caches()
            t0 = time.perf_counter()
            server.start(timeout_s=120)
            start_s = time.perf_counter() - t0
            server.stop()
            drop_caches()
            t0 = time.perf_counter()
            subprocess.run([server.binary, "--data-dir", str(server.data_dir), "--check-store"],
                           check=True, capture_output=True)
            check_s = time.perf_counter() - t0
            print(f"{size_mb:>9.0f} {start_s:>11.3f} {check_s:>16.3f} {str(cold):>5}", flush=True)
            target = max(50, target * 2)
    finally:
        server.cleanup()


if __name__ == "__main__":
    main()
