"""Benchmark (not a test): how many submissions a second one replica and one database accept
(#15, README "Running a cluster"). Clients POST a small orbit job over keep-alive connections for
a fixed time, against the embedded SQLite store and against PostgreSQL with 1 and 2 replicas
(submissions spread over them). Workers run the jobs meanwhile, as they would; the queue is large
enough never to refuse. Prints accepted jobs/s and the p50/p99 latency of an accepted submit.
  PYTHONPATH=build/python:clients/python /usr/bin/python3 tests/bench/cluster_submit_bench.py [SECONDS] [CLIENTS]"""

import http.client
import json
import statistics
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import OrbitlabServer, example  # noqa: E402
from postgres import PostgresServer  # noqa: E402


def spec() -> bytes:
    s = example("orbit-leo-two-body-1orbit")
    s["name"] = "bench"
    return json.dumps(s).encode()


def run(replicas, seconds: float, clients: int):
    body = spec()
    latencies, refused = [], [0]
    lock = threading.Lock()
    stop = time.monotonic() + seconds

    def client(k: int):
        server = replicas[k % len(replicas)]
        conn = http.client.HTTPConnection("127.0.0.1", server.http_port, timeout=30)
        mine = []
        while time.monotonic() < stop:
            t0 = time.perf_counter()
            conn.request("POST", "/v1/jobs", body, {"Content-Type": "application/json"})
            response = conn.getresponse()
            response.read()
            if response.status == 201:
                mine.append(time.perf_counter() - t0)
            else:
                with lock:
                    refused[0] += 1
        conn.close()
        with lock:
            latencies.extend(mine)

    threads = [threading.Thread(target=client, args=(k,)) for k in range(clients)]
    t0 = time.monotonic()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    elapsed = time.monotonic() - t0
    latencies.sort()
    p99 = latencies[int(0.99 * (len(latencies) - 1))] if latencies else float("nan")
    return len(latencies) / elapsed, statistics.median(latencies) * 1e3, p99 * 1e3, refused[0]


def main():
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 10
    clients = int(sys.argv[2]) if len(sys.argv) > 2 else 8
    common = ["--workers", "1", "--queue-capacity", "1000000", "--rate-limit-rps", "0"]
    print(f"{clients} clients, {seconds:.0f} s each; 2 cores shared by clients, servers and database")
    print(f"{'store':<22} {'accepted/s':>11} {'p50 ms':>8} {'p99 ms':>8} {'refused':>8}")
    sqlite = OrbitlabServer(*common).start()
    try:
        rate, p50, p99, refused = run([sqlite], seconds, clients)
        print(f"{'SQLite, 1 process':<22} {rate:>11.0f} {p50:>8.2f} {p99:>8.2f} {refused:>8}")
    finally:
        sqlite.cleanup()
    pg = PostgresServer().start()
    try:
        for count in (1, 2):
            url = pg.create_database(f"bench{count}")
            replicas = [OrbitlabServer("--store", url, *common).start(timeout_s=60) for _ in range(count)]
            try:
                rate, p50, p99, refused = run(replicas, seconds, clients)
                label = f"PostgreSQL, {count} replica{'s' if count > 1 else ''}"
                print(f"{label:<22} {rate:>11.0f} {p50:>8.2f} {p99:>8.2f} {refused:>8}")
            finally:
                for r in replicas:
                    r.cleanup()
    finally:
        pg.cleanup()


if __name__ == "__main__":
    main()
