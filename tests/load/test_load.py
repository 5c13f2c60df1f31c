"""A bounded load test on loopback against a real server: 240 submissions and their status polls
from 16 threads, 24 SSE and 24 gRPC watchers of running jobs, and 4 SSE consumers that stop
reading. Checks that no request fails except by an expected 429, that the server's memory stays
bounded, that workers keep their speed, and prints p50/p99 latencies of submit and get
(the figures quoted in the issue notes). Bounded: about 30 s on two cores."""

import http.client
import json
import socket
import statistics
import sys
import threading
import time
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import OrbitlabServer, example, rss_kib  # noqa: E402

from orbitlab_client import OrbitlabClient  # noqa: E402

SUBMITTERS = 16
JOBS_PER_SUBMITTER = 15
SSE_WATCHERS = 24
GRPC_WATCHERS = 24
STALLED = 4



def quantile(values, q):
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def reference_spec(name):
    """About a second of engine work with 1441 samples: long enough to be watched."""
    spec = example("orbit-leo-j2-1day")
    spec.update(name=name, duration_s=86400, sample_interval_s=60)
    spec["orbit"]["step_s"] = 0.02
    return spec


class LoadTest(unittest.TestCase):
    def setUp(self):
        self.server = OrbitlabServer("--workers", "2", "--queue-capacity", "64",
                                     "--rate-limit-rps", "0").start()

    def tearDown(self):
        self.server.cleanup()

    def run_alone(self, name):
        s = self.server
        job = s.wait(s.submit(reference_spec(name))["id"], timeout_s=60)
        self.assertEqual(job["state"], "JOB_STATE_SUCCEEDED")
        return (int(job["finished_unix_ms"]) - int(job["started_unix_ms"])) / 1000

    def test_many_clients_at_once(self):
        s = self.server
        alone_s = self.run_alone("alone")
        rss_before = rss_kib(s.process.pid)

        # Long jobs for the watchers, and four consumers that connect and never read.
        watched = [s.submit(reference_spec(f"watched-{k}"))["id"] for k in range(4)]
        stalled = []
        for k in range(STALLED):
            sock = socket.create_connection(("127.0.0.1", s.http_port))
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
            sock.sendall(f"GET /v1/jobs/{watched[k % 4]}/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n".encode())
            stalled.append(sock)

        errors, submit_ms, get_ms, throttled = [], [], [], [0]
        sse_counts, grpc_counts = [], []
        lock = threading.Lock()

        def sse_watcher(job_id):
            try:
                conn = http.client.HTTPConnection("127.0.0.1", s.http_port, timeout=60)
                conn.request("GET", f"/v1/jobs/{job_id}/events")
                response = conn.getresponse()
                samples, final = 0, None
                for raw in response:
                    line = raw.decode()
                    if line.startswith("data: "):
                        data = json.loads(line[6:])
                        samples += len(data.get("samples", {}).get("samples", []))
                        if "status" in data:
                            final = data["status"]["state"]
                with lock:
                    sse_counts.append((samples, final))
            except Exception as e:  # noqa: BLE001 - every failure is a test failure
                with lock:
                    errors.append(f"sse: {e!r}")

        def grpc_watcher(job_id):
            try:
                with OrbitlabClient(s.grpc_target, timeout_s=60) as client:
                    samples = 0
                    final = None
                    for event in client.watch(job_id):
                        if event.HasField("samples"):
                            samples += len(event.samples.samples)
                        if event.HasField("status"):
                            final = event.status.state
                with lock:
                    grpc_counts.append((samples, final))
            except Exception as e:  # noqa: BLE001
                with lock:
                    errors.append(f"grpc: {e!r}")

        def submitter(k):
            spec = example("orbit-leo-two-body-1orbit")
            for j in range(JOBS_PER_SUBMITTER):
                spec["name"] = f"load-{k}-{j}"
                while True:
                    t0 = time.perf_counter()
                    status, _, body = s.request("POST", "/v1/jobs", spec)
                    elapsed = (time.perf_counter() - t0) * 1000
                    if status == 429:  # the queue is full: the expected refusal; wait and retry
                        with lock:
                            throttled[0] += 1
                        time.sleep(0.05)
                        continue
                    break
                with lock:
                    submit_ms.append(elapsed)
                if status != 201:
                    with lock:
                        errors.append(f"submit {status}: {body}")
                    continue
                for _ in range(3):
                    t0 = time.perf_counter()
                    status, _, job = s.request("GET", f"/v1/jobs/{body['id']}")
                    with lock:
                        get_ms.append((time.perf_counter() - t0) * 1000)
                    if status != 200:
                        with lock:
                            errors.append(f"get {status}: {job}")

        threads = [threading.Thread(target=sse_watcher, args=(watched[k % 4],)) for k in range(SSE_WATCHERS)]
        threads += [threading.Thread(target=grpc_watcher, args=(watched[k % 4],)) for k in range(GRPC_WATCHERS)]
        threads += [threading.Thread(target=submitter, args=(k,)) for k in range(SUBMITTERS)]
        t0 = time.monotonic()
        for t in threads:
            t.start()
        under_load = s.submit(reference_spec("under-load"))["id"]
        for t in threads:
            t.join(timeout=120)
        wall = time.monotonic() - t0
        self.assertFalse(any(t.is_alive() for t in threads), "clients still running after 120 s")
        self.assertEqual(errors, [])

        # Every watcher saw its job's 1441 samples (no skipping at this lag) and the end.
        for counts in (sse_counts, grpc_counts):
            self.assertEqual(len(counts), SSE_WATCHERS)
            for samples, final in counts:
                self.assertEqual(samples, 1441)
                self.assertIn(final, ("JOB_STATE_SUCCEEDED", 3))
        # Everything submitted ran; the stalled consumers held up nothing.
        _, _, page = s.request("GET", "/v1/jobs?page_size=500")
        states = [j["state"] for j in page["jobs"]]
        self.assertEqual(len(states), 2 + 4 + SUBMITTERS * JOBS_PER_SUBMITTER)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and any(st != "JOB_STATE_SUCCEEDED" for st in states):
            time.sleep(0.2)
            states = [j["state"] for j in s.request("GET", "/v1/jobs?page_size=500")[2]["jobs"]]
        self.assertTrue(all(st == "JOB_STATE_SUCCEEDED" for st in states))

        # Workers keep their speed: the same job run during the load, against alone (the load
        # generator shares the two cores, so some slowdown is the machine's, not the server's).
        job = s.request("GET", f"/v1/jobs/{under_load}")[2]
        loaded_s = (int(job["finished_unix_ms"]) - int(job["started_unix_ms"])) / 1000
        rss_after = rss_kib(s.process.pid)
        for sock in stalled:
            sock.close()
        self.assertEqual(s.request("GET", f"/v1/jobs/{under_load}")[2]["state"], "JOB_STATE_SUCCEEDED")
        self.assertEqual(s.request("GET", "/healthz")[0], 200)
        self.assertLess(rss_after - rss_before, 300 * 1024, "server memory grew by more than 300 MiB")
        self.assertLess(loaded_s, 3 * alone_s + 0.5)
        # A second here is a SYN retry: the HTTP accept backlog overflowed (rest_gateway.cpp).
        self.assertLess(quantile(get_ms, 0.99), 1000)
        self.assertLess(quantile(submit_ms, 0.99), 1000)
        print(f"\nload: {len(submit_ms)} submits, {len(get_ms)} gets, {SSE_WATCHERS} SSE + {GRPC_WATCHERS} gRPC "
              f"watchers, {STALLED} stalled, {throttled[0]} 429s, {wall:.1f} s wall\n"
              f"  submit p50 {statistics.median(submit_ms):.1f} ms p99 {quantile(submit_ms, 0.99):.1f} ms\n"
              f"  get    p50 {statistics.median(get_ms):.1f} ms p99 {quantile(get_ms, 0.99):.1f} ms\n"
              f"  server RSS {rss_before / 1024:.0f} -> {rss_after / 1024:.0f} MiB; reference job "
              f"{alone_s:.2f} s alone, {loaded_s:.2f} s under the load", flush=True)


if __name__ == "__main__":
    unittest.main()
