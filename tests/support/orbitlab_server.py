"""A real orbitlab-server on 127.0.0.1 for the integration tests: ephemeral ports, its own data
directory, started and stopped (SIGTERM or kill -9) by the test. ORBITLAB_SERVER names the
binary (CTest sets it)."""

from __future__ import annotations

import http.client
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
import urllib.error
import urllib.request
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "clients" / "examples"


class OrbitlabServer:
    def __init__(self, *extra_args: str, data_dir: Path | None = None, preexec=None):
        self.binary = os.environ.get("ORBITLAB_SERVER", str(REPO / "build" / "orbitlab-server"))
        self.extra_args = list(extra_args)
        self.preexec = preexec  # run in the child before exec (e.g. resource limits)
        self.own_dir = data_dir is None
        self.data_dir = Path(data_dir or tempfile.mkdtemp(prefix="orbitlab-it-"))
        self.process: subprocess.Popen | None = None
        self._log_file = None
        self.log_path = self.data_dir / "server.log"
        self.http_port = self.grpc_port = 0
        self.token: str | None = None     # sent as "Authorization: Bearer" unless a request sets one
        self.tls_ca: Path | None = None   # the server's certificate when it serves TLS

    def start(self, timeout_s: float = 15.0) -> "OrbitlabServer":
        ports = self.data_dir / "ports.json"
        if ports.exists():
            ports.unlink()
        self._close_log()
        self._log_file = log = open(self.log_path, "ab")
        self.process = subprocess.Popen(
            [self.binary, "--http-listen", "127.0.0.1:0", "--grpc-listen", "127.0.0.1:0",
             "--data-dir", str(self.data_dir), *self.extra_args],
            stdout=log, stderr=subprocess.STDOUT, preexec_fn=self.preexec)
        deadline = time.monotonic() + timeout_s
        while not ports.exists():
            if self.process.poll() is not None:
                raise RuntimeError(f"server exited with {self.process.returncode}:\n{self.log()}")
            if time.monotonic() > deadline:
                raise RuntimeError(f"server did not start:\n{self.log()}")
            time.sleep(0.02)
        chosen = json.loads(ports.read_text())
        self.http_port, self.grpc_port = chosen["http"], chosen["grpc"]
        return self

    def _close_log(self) -> None:
        if self._log_file:
            self._log_file.close()
            self._log_file = None

    def log(self) -> str:
        return self.log_path.read_text(errors="replace") if self.log_path.exists() else ""

    @property
    def url(self) -> str:
        return f"{'https' if self.tls_ca else 'http'}://127.0.0.1:{self.http_port}"

    def _ssl_context(self):
        import ssl
        return ssl.create_default_context(cafile=str(self.tls_ca)) if self.tls_ca else None

    @property
    def grpc_target(self) -> str:
        return f"127.0.0.1:{self.grpc_port}"

    def stop(self, timeout_s: float = 20.0) -> int:
        """SIGTERM and wait: the graceful path. Returns the exit code."""
        if self.process and self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            self.process.wait(timeout=timeout_s)
        self._close_log()
        return self.process.returncode if self.process else 0

    def kill(self) -> None:
        """kill -9: no chance to clean up."""
        if self.process and self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        self._close_log()

    def cleanup(self) -> None:
        self.kill()
        if self.own_dir:
            shutil.rmtree(self.data_dir, ignore_errors=True)

    # ---- REST helpers ----
    def request(self, method: str, path: str, body=None, headers=None, raw: bool = False):
        """Returns (status, headers, parsed JSON or bytes)."""
        data = body if isinstance(body, (bytes, type(None))) else json.dumps(body).encode()
        headers = dict(headers or {})
        if self.token and "Authorization" not in headers:
            headers["Authorization"] = f"Bearer {self.token}"
        req = urllib.request.Request(self.url + path, data=data, method=method, headers=headers)
        try:
            with urllib.request.urlopen(req, timeout=30, context=self._ssl_context()) as response:
                payload = response.read()
                status, hdrs = response.status, response.headers
        except urllib.error.HTTPError as error:
            payload, status, hdrs = error.read(), error.code, error.headers
        if raw:
            return status, hdrs, payload
        return status, hdrs, json.loads(payload) if payload else None

    def submit(self, spec) -> dict:
        status, _, body = self.request("POST", "/v1/jobs", spec)
        if status != 201:
            raise AssertionError(f"submit answered {status}: {body}")
        return body

    def wait(self, job_id: str, states=("SUCCEEDED", "FAILED", "CANCELLED"),
             timeout_s: float = 30.0) -> dict:
        deadline = time.monotonic() + timeout_s
        while True:
            _, _, job = self.request("GET", f"/v1/jobs/{job_id}")
            if job["state"].removeprefix("JOB_STATE_") in states or time.monotonic() > deadline:
                return job
            time.sleep(0.05)

    def sse_events(self, job_id: str, timeout_s: float = 30.0, query: str = "", timed: bool = False):
        """Reads /v1/jobs/{id}/events to its end; returns [(event type, parsed data)], with
        `timed` [(event type, parsed data, time.monotonic() of its arrival)]."""
        if self.tls_ca:
            conn = http.client.HTTPSConnection("127.0.0.1", self.http_port, timeout=timeout_s,
                                               context=self._ssl_context())
        else:
            conn = http.client.HTTPConnection("127.0.0.1", self.http_port, timeout=timeout_s)
        headers = {"Authorization": f"Bearer {self.token}"} if self.token and not query else {}
        conn.request("GET", f"/v1/jobs/{job_id}/events{query}", headers=headers)
        response = conn.getresponse()
        assert response.status == 200, response.status
        assert response.getheader("Content-Type").startswith("text/event-stream")
        events, kind, data = [], None, []
        for raw in response:
            line = raw.decode().rstrip("\n")
            if line.startswith("event: "):
                kind = line[7:]
            elif line.startswith("data: "):
                data.append(line[6:])
            elif line == "" and kind:
                parsed = json.loads("".join(data))
                events.append((kind, parsed, time.monotonic()) if timed else (kind, parsed))
                kind, data = None, []
        conn.close()
        return events


def rss_kib(pid: int) -> int:
    """Resident memory of a process, KiB."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


def example(name: str) -> dict:
    return json.loads((EXAMPLES / f"{name}.json").read_text())


def long_orbit_spec(name: str = "long") -> dict:
    """About ten seconds of engine work: long enough to catch a job running."""
    spec = example("orbit-leo-j2-1day")
    spec.update(name=name, duration_s=200 * 86400, sample_interval_s=86400)
    spec["orbit"]["step_s"] = 1
    return spec
