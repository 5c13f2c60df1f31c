"""Access control against real servers on 127.0.0.1: bearer tokens bound to tenants (REST, SSE,
gRPC), the operator scope, anonymous access only when configured, per-token rate limits, TLS on
both listeners, and start-up refusals of bad configuration."""

import hashlib
import json
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import grpc

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import OrbitlabServer, example, long_orbit_spec  # noqa: E402

from orbitlab_client import OrbitlabClient, OrbitlabError  # noqa: E402

TOKENS = {"red": "red-token-1", "blue": "blue-token-2", "ops": "ops-token-3"}


def write_tokens(directory: Path) -> Path:
    entries = [{"tenant": tenant, "token_sha256": hashlib.sha256(token.encode()).hexdigest(),
                "admin": tenant == "ops"} for tenant, token in TOKENS.items()]
    path = directory / "tokens.json"
    path.write_text(json.dumps(entries))
    return path


def short_spec(name="short"):
    spec = example("orbit-leo-j2-1day")
    spec.update(name=name, duration_s=3600, sample_interval_s=600)
    return spec


class TokensAndTenantsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.config_dir = Path(tempfile.mkdtemp(prefix="orbitlab-tokens-"))
        cls.server = OrbitlabServer("--workers", "2", "--tokens", str(write_tokens(cls.config_dir))).start()

    @classmethod
    def tearDownClass(cls):
        cls.server.cleanup()

    def call(self, tenant, method, path, body=None, **kw):
        headers = {"Authorization": f"Bearer {TOKENS[tenant]}"} if tenant else {}
        headers.update(kw.pop("headers", {}))
        return self.server.request(method, path, body, headers=headers, **kw)

    def test_requests_without_a_valid_token_are_refused(self):
        for headers in ({}, {"Authorization": "Bearer nope"}, {"Authorization": "Basic cmVkOnB3"}):
            status, hdrs, body = self.server.request("GET", "/v1/jobs", headers=headers)
            self.assertEqual(status, 401, headers)
            self.assertEqual(body["error"]["status"], "UNAUTHENTICATED")
            self.assertTrue(hdrs["WWW-Authenticate"].startswith("Bearer"))
        status, _, _ = self.server.request("POST", "/v1/jobs", short_spec())
        self.assertEqual(status, 401)
        # Probes and the dashboard's files need no token.
        self.assertEqual(self.server.request("GET", "/healthz")[0], 200)
        self.assertEqual(self.server.request("GET", "/", raw=True)[0], 200)

    def test_a_tenant_sees_only_its_jobs_and_another_tenants_job_is_not_found(self):
        status, _, job = self.call("red", "POST", "/v1/jobs", short_spec("red-job"))
        self.assertEqual(status, 201)
        self.assertEqual(job["tenant"], "red")
        job_id = job["id"]
        self.server.token = TOKENS["red"]
        try:
            done = self.server.wait(job_id)
        finally:
            self.server.token = None
        self.assertEqual(done["state"], "JOB_STATE_SUCCEEDED")

        unknown = self.call("blue", "GET", "/v1/jobs/jffffffffffffffff")
        for method, path in (("GET", f"/v1/jobs/{job_id}"), ("GET", f"/v1/jobs/{job_id}/result"),
                             ("GET", f"/v1/jobs/{job_id}/result?format=csv"),
                             ("POST", f"/v1/jobs/{job_id}:cancel"), ("GET", f"/v1/jobs/{job_id}/events")):
            status, _, body = self.call("blue", method, path, b"" if method == "POST" else None)
            self.assertEqual(status, 404, path)
            # Word for word what an unknown id gets, so ids cannot be probed.
            self.assertEqual(body["error"]["message"].replace(job_id, "X"),
                             unknown[2]["error"]["message"].replace("jffffffffffffffff", "X"))
        listed = [j["id"] for j in self.call("blue", "GET", "/v1/jobs")[2].get("jobs", [])]
        self.assertNotIn(job_id, listed)
        self.assertIn(job_id, [j["id"] for j in self.call("red", "GET", "/v1/jobs")[2]["jobs"]])

        # The owner reads it, also over SSE with the token in a header or in the query (EventSource).
        self.assertEqual(self.call("red", "GET", f"/v1/jobs/{job_id}/result")[0], 200)
        self.server.token = TOKENS["red"]
        try:
            events = self.server.sse_events(job_id)
        finally:
            self.server.token = None
        self.assertEqual(events[-1][1]["status"]["state"], "JOB_STATE_SUCCEEDED")
        events = self.server.sse_events(job_id, query=f"?access_token={TOKENS['red']}")
        self.assertEqual(events[-1][1]["status"]["state"], "JOB_STATE_SUCCEEDED")
        status, _, _ = self.server.request("GET", f"/v1/jobs/{job_id}/result?format=csv&access_token={TOKENS['red']}",
                                           raw=True)
        self.assertEqual(status, 200)
        # The query token is for streams and downloads only.
        self.assertEqual(self.server.request("GET", f"/v1/jobs/{job_id}?access_token={TOKENS['red']}")[0], 401)

        # The operator sees and may cancel every tenant's jobs.
        self.assertEqual(self.call("ops", "GET", f"/v1/jobs/{job_id}")[0], 200)
        self.assertIn(job_id, [j["id"] for j in self.call("ops", "GET", "/v1/jobs?page_size=500")[2]["jobs"]])

    def test_operators_cancel_any_job_and_tenants_cancel_their_own(self):
        _, _, job = self.call("blue", "POST", "/v1/jobs", long_orbit_spec("blue-long"))
        self.assertEqual(self.call("red", "POST", f"/v1/jobs/{job['id']}:cancel", b"")[0], 404)
        status, _, cancelled = self.call("ops", "POST", f"/v1/jobs/{job['id']}:cancel", b"")
        self.assertEqual(status, 200, cancelled)
        _, _, own = self.call("red", "POST", "/v1/jobs", long_orbit_spec("red-long"))
        self.assertEqual(self.call("red", "POST", f"/v1/jobs/{own['id']}:cancel", b"")[0], 200)

    def test_with_tokens_one_tenant_cannot_hold_every_worker(self):
        # #14 item 5, the defaults with --tokens: a tenant runs on all workers but one (here 1 of
        # 2), so another tenant's short job runs while the first tenant's long jobs wait.
        first = self.call("red", "POST", "/v1/jobs", long_orbit_spec("red-1"))[2]
        self.server.token = TOKENS["red"]
        try:
            self.server.wait(first["id"], states=("RUNNING",))
        finally:
            self.server.token = None
        second = self.call("red", "POST", "/v1/jobs", long_orbit_spec("red-2"))[2]
        short = self.call("blue", "POST", "/v1/jobs", short_spec("blue-short"))[2]
        self.server.token = TOKENS["blue"]
        try:
            self.assertEqual(self.server.wait(short["id"], timeout_s=30)["state"], "JOB_STATE_SUCCEEDED")
        finally:
            self.server.token = None
        self.assertEqual(self.call("red", "GET", f"/v1/jobs/{second['id']}")[2]["state"], "JOB_STATE_QUEUED")
        for job in (second, first):
            self.call("red", "POST", f"/v1/jobs/{job['id']}:cancel")

    def test_metrics_are_for_operators(self):
        self.assertEqual(self.server.request("GET", "/metrics", raw=True)[0], 401)
        self.assertEqual(self.call("red", "GET", "/metrics", raw=True)[0], 403)
        status, _, text = self.call("ops", "GET", "/metrics", raw=True)
        self.assertEqual(status, 200)
        self.assertRegex(text.decode(), r'orbitlab_http_requests_total\{method="GET",route="/metrics",code="401"\} [1-9]')

    def test_the_same_rules_over_grpc(self):
        with OrbitlabClient(self.server.grpc_target) as anonymous:
            with self.assertRaises(OrbitlabError) as refused:
                anonymous.list()
            self.assertEqual(refused.exception.code, grpc.StatusCode.UNAUTHENTICATED)
        with OrbitlabClient(self.server.grpc_target, token="wrong") as wrong:
            with self.assertRaises(OrbitlabError) as refused:
                wrong.presets()
            self.assertEqual(refused.exception.code, grpc.StatusCode.UNAUTHENTICATED)
        with OrbitlabClient(self.server.grpc_target, token=TOKENS["red"]) as red, \
                OrbitlabClient(self.server.grpc_target, token=TOKENS["blue"]) as blue, \
                OrbitlabClient(self.server.grpc_target, token=TOKENS["ops"]) as ops:
            job = red.submit(short_spec("grpc-red"))
            self.assertEqual(job.tenant, "red")
            self.assertEqual(red.wait(job.id).state, 3)  # SUCCEEDED, followed over WatchJob
            for call in (blue.get, blue.result, blue.cancel, lambda i: list(blue.watch(i))):
                with self.assertRaises(OrbitlabError) as hidden:
                    call(job.id)
                self.assertEqual(hidden.exception.code, grpc.StatusCode.NOT_FOUND)
            self.assertNotIn(job.id, [j.id for j in blue.list(page_size=500).jobs])
            self.assertEqual(ops.get(job.id).id, job.id)
            self.assertGreater(len(red.result(job.id).samples), 0)

    def test_the_command_line_takes_a_token_file_or_the_environment(self):
        repo = Path(__file__).resolve().parents[2]
        cli = [str(repo / "clients" / "orbitlab"), "--server", self.server.grpc_target]
        token_file = self.config_dir / "red.token"
        token_file.write_text(TOKENS["red"] + "\n")
        run = subprocess.run(cli + ["--token-file", str(token_file), "submit", "orbit-leo-two-body-1orbit", "--watch"],
                             capture_output=True, text=True, timeout=60)
        self.assertEqual(run.returncode, 0, run.stderr)
        job = json.loads(run.stdout)
        self.assertEqual((job["state"], job["tenant"]), ("JOB_STATE_SUCCEEDED", "red"))
        env = dict(os.environ, ORBITLAB_TOKEN=TOKENS["blue"])
        run = subprocess.run(cli + ["get", job["id"]], capture_output=True, text=True, timeout=60, env=env)
        self.assertEqual(run.returncode, 2)
        self.assertIn("NOT_FOUND", run.stderr)
        env.pop("ORBITLAB_TOKEN")
        run = subprocess.run(cli + ["list"], capture_output=True, text=True, timeout=60, env=env)
        self.assertNotEqual(run.returncode, 0)
        self.assertIn("UNAUTHENTICATED", run.stderr)


class AnonymousBesideTokensTest(unittest.TestCase):
    def test_anonymous_access_when_configured_is_a_tenant_of_its_own(self):
        config_dir = Path(tempfile.mkdtemp(prefix="orbitlab-tokens-"))
        server = OrbitlabServer("--workers", "1", "--tokens", str(write_tokens(config_dir)),
                                "--allow-anonymous=true").start()
        try:
            status, _, job = server.request("POST", "/v1/jobs", short_spec("anonymous"))
            self.assertEqual(status, 201)
            self.assertEqual(job.get("tenant", ""), "")
            self.assertEqual(server.request("GET", f"/v1/jobs/{job['id']}")[0], 200)
            red = {"Authorization": f"Bearer {TOKENS['red']}"}
            self.assertEqual(server.request("GET", f"/v1/jobs/{job['id']}", headers=red)[0], 404)
            # Anonymous is no operator once tokens exist.
            self.assertEqual(server.request("GET", "/metrics", raw=True)[0], 403)
            self.assertEqual(server.request("GET", "/v1/jobs", headers={"Authorization": "Bearer bad"})[0], 401)
        finally:
            server.cleanup()


class RateLimitTest(unittest.TestCase):
    def test_a_token_over_its_rate_gets_429_and_resource_exhausted_and_others_do_not(self):
        config_dir = Path(tempfile.mkdtemp(prefix="orbitlab-tokens-"))
        server = OrbitlabServer("--workers", "1", "--tokens", str(write_tokens(config_dir)),
                                "--rate-limit-rps", "0.5", "--rate-limit-burst", "3").start()
        try:
            red = {"Authorization": f"Bearer {TOKENS['red']}"}
            codes = [server.request("GET", "/v1/jobs", headers=red)[0] for _ in range(3)]
            self.assertEqual(codes, [200, 200, 200])
            status, headers, body = server.request("GET", "/v1/jobs", headers=red)
            self.assertEqual(status, 429)
            self.assertEqual(body["error"]["status"], "RESOURCE_EXHAUSTED")
            self.assertGreaterEqual(int(headers["Retry-After"]), 1)
            with OrbitlabClient(server.grpc_target, token=TOKENS["red"]) as client:
                with self.assertRaises(OrbitlabError) as limited:
                    client.list()
                self.assertEqual(limited.exception.code, grpc.StatusCode.RESOURCE_EXHAUSTED)
            blue = {"Authorization": f"Bearer {TOKENS['blue']}"}
            self.assertEqual(server.request("GET", "/v1/jobs", headers=blue)[0], 200)
            ops = {"Authorization": f"Bearer {TOKENS['ops']}"}
            _, _, metrics = server.request("GET", "/metrics", headers=ops, raw=True)
            self.assertIn(b'orbitlab_rate_limited_total{transport="http"} 1', metrics)
            self.assertIn(b'orbitlab_rate_limited_total{transport="grpc"} 1', metrics)
        finally:
            server.cleanup()


class TlsTest(unittest.TestCase):
    def test_both_listeners_serve_tls_with_the_configured_certificate(self):
        directory = Path(tempfile.mkdtemp(prefix="orbitlab-tls-"))
        cert, key = directory / "cert.pem", directory / "key.pem"
        subprocess.run(["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
                        "-nodes", "-keyout", str(key), "-out", str(cert), "-days", "2", "-subj", "/CN=127.0.0.1",
                        "-addext", "subjectAltName=IP:127.0.0.1"], check=True, capture_output=True)
        server = OrbitlabServer("--workers", "1", "--tls-cert", str(cert), "--tls-key", str(key)).start()
        server.tls_ca = cert
        try:
            job = server.submit(short_spec("tls"))
            self.assertEqual(server.wait(job["id"])["state"], "JOB_STATE_SUCCEEDED")
            self.assertEqual(server.sse_events(job["id"])[-1][1]["status"]["state"], "JOB_STATE_SUCCEEDED")
            with OrbitlabClient(server.grpc_target, tls_ca=cert.read_bytes()) as client:
                self.assertEqual(client.get(job["id"]).id, job["id"])
            # Plain HTTP and plain gRPC get nothing.
            server.tls_ca = None
            with self.assertRaises(Exception):
                server.request("GET", "/healthz")
            with OrbitlabClient(server.grpc_target, timeout_s=3) as plain:
                with self.assertRaises(OrbitlabError) as refused:
                    plain.get(job["id"])
                self.assertEqual(refused.exception.code, grpc.StatusCode.UNAVAILABLE)
        finally:
            server.cleanup()


class BadConfigurationTest(unittest.TestCase):
    def start_failure(self, *args):
        server = OrbitlabServer(*args)
        try:
            with self.assertRaises(RuntimeError) as failed:
                server.start(timeout_s=10)
            return str(failed.exception)
        finally:
            server.cleanup()

    def test_bad_tokens_files_and_tls_files_stop_the_start_with_the_reason(self):
        directory = Path(tempfile.mkdtemp(prefix="orbitlab-badcfg-"))
        plain = directory / "plain.json"
        plain.write_text(json.dumps([{"tenant": "red", "token": "in-clear"}]))
        self.assertIn("entry 0: unknown key \"token\"", self.start_failure("--tokens", str(plain)))
        self.assertIn("cannot be read", self.start_failure("--tokens", str(directory / "missing.json")))
        self.assertIn("needs --tokens", self.start_failure("--allow-anonymous=false"))
        self.assertIn("go together", self.start_failure("--tls-cert", str(plain)))
        self.assertIn("not a readable PEM file",
                      self.start_failure("--tls-cert", str(plain), "--tls-key", str(plain)))


if __name__ == "__main__":
    unittest.main()
