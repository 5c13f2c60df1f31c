"""REST gateway against a real server on 127.0.0.1: submit, get, list, result formats, SSE,
cancel, backpressure, bad input, limits, health/metrics and static files."""

import csv as csv_module
import gzip
import io
import http.client
import json
import re
import socket
import sys
import time
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import EXAMPLES, OrbitlabServer, example, long_orbit_spec  # noqa: E402

from orbitlab.v1 import orbitlab_pb2 as pb  # noqa: E402  (generated into build/python)


class RestGatewayTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = OrbitlabServer("--workers", "2").start()

    @classmethod
    def tearDownClass(cls):
        cls.server.cleanup()

    def test_submit_then_fetch_the_result_as_json_csv_and_protobuf(self):
        s = self.server
        status, headers, job = s.request("POST", "/v1/jobs", example("orbit-leo-j2-1day"))
        self.assertEqual(status, 201)
        self.assertRegex(job["id"], r"^j[0-9a-f]{16}$")
        self.assertIn(job["state"], ("JOB_STATE_QUEUED", "JOB_STATE_RUNNING"))
        self.assertEqual(headers["Location"], f"/v1/jobs/{job['id']}")

        done = s.wait(job["id"])
        self.assertEqual(done["state"], "JOB_STATE_SUCCEEDED", done)
        self.assertEqual(done["progress"], 1)
        self.assertEqual(done["attempt"], 1)

        _, _, result = s.request("GET", f"/v1/jobs/{job['id']}/result?format=json")
        self.assertEqual(len(result["samples"]), 1441)  # one day every 60 s, both ends
        names = [c["name"] for c in result["columns"]]
        self.assertIn("altitude", names)
        summary = {m["name"]: m["value"] for m in result["summary"]}
        self.assertAlmostEqual(summary["raan_drift_rate"], -3.6, delta=0.1)  # J2, i = 63 deg
        self.assertLess(abs(summary["relative_energy_drift"]), 1e-8)

        _, headers, csv = s.request("GET", f"/v1/jobs/{job['id']}/result?format=csv", raw=True)
        self.assertTrue(headers["Content-Type"].startswith("text/csv"))
        lines = csv.decode().strip().split("\n")
        self.assertEqual(len(lines), 1442)
        self.assertTrue(lines[0].startswith("t_s,utc_iso8601,x_km,y_km,z_km,vx_km_per_s"), lines[0])
        self.assertEqual(lines[1].split(",")[1], "2007-09-21T09:10:34.000Z")  # the preset's epoch_utc
        self.assertEqual(lines[-1].split(",")[1], "2007-09-22T09:10:34.000Z")
        self.assertEqual(lines[-1].split(",")[0], "86400")

        # The summary as CSV: one row a metric, the same names and values as the JSON's.
        _, headers, summary_csv = s.request("GET", f"/v1/jobs/{job['id']}/result?format=summary_csv", raw=True)
        self.assertTrue(headers["Content-Type"].startswith("text/csv"))
        self.assertIn(f'filename="{job["id"]}-summary.csv"', headers["Content-Disposition"])
        rows = list(csv_module.DictReader(io.StringIO(summary_csv.decode())))
        self.assertEqual({r["name"]: float(r["value"]) for r in rows}, summary)
        self.assertEqual(next(r for r in rows if r["name"] == "raan_drift_rate")["unit"], "deg/day")

        # CCSDS OEM: header, metadata with the job's epoch, one data line per sample; in the
        # engine's own frame (frame=MOD) its position/velocity equal the CSV's to the printed
        # decimals (km, km/s); by default EME2000 (tests/integration/test_ccsds.py checks those).
        _, headers, oem = s.request("GET", f"/v1/jobs/{job['id']}/result?format=oem", raw=True)
        self.assertEqual(headers["Content-Type"], "application/ccsds-oem")
        text = oem.decode().split("\n")
        self.assertEqual(text[0], "CCSDS_OEM_VERS = 3.0")
        self.assertIn("REF_FRAME = EME2000", text)
        self.assertIn("TIME_SYSTEM = UTC", text)
        self.assertIn("START_TIME = 2007-09-21T09:10:34.000", text)
        self.assertIn("STOP_TIME = 2007-09-22T09:10:34.000", text)
        _, _, oem_mod = s.request("GET", f"/v1/jobs/{job['id']}/result?format=oem&frame=MOD", raw=True)
        text = oem_mod.decode().split("\n")
        self.assertIn("REF_FRAME = MOD", text)
        data = [l.split() for l in text if l[:4] == "2007"]
        self.assertEqual(len(data), 1441)
        self.assertEqual(data[1][0], "2007-09-21T09:11:34.000")
        csv_row = [float(v) for k, v in enumerate(lines[2].split(",")) if k != 1]  # column 1 is utc_iso8601
        self.assertEqual([round(float(v), 9) for v in data[1][1:4]], [round(v, 9) for v in csv_row[1:4]])
        self.assertEqual([round(float(v), 12) for v in data[1][4:7]], [round(v, 12) for v in csv_row[4:7]])

        _, headers, blob = s.request("GET", f"/v1/jobs/{job['id']}/result",
                                     headers={"Accept": "application/x-protobuf"}, raw=True)
        self.assertEqual(headers["Content-Type"], "application/x-protobuf")
        message = pb.Result.FromString(blob)
        self.assertEqual(len(message.samples), 1441)
        # JSON carries NaN (a moving mean's first revolution) as the string "NaN".
        as_text = lambda values: [repr(float(v)) for v in values]
        self.assertEqual(as_text(message.samples[5].values), as_text(result["samples"][5]["values"]))

    def test_every_example_file_is_a_preset_accepted_unchanged(self):
        s = self.server
        _, _, presets = s.request("GET", "/v1/presets")
        names = {p["name"] for p in presets["presets"]}
        files = {p.stem for p in EXAMPLES.glob("*.json")}
        self.assertEqual(names, files)
        self.assertIn("orbit-leo-j2-1day", names)
        long_runs = []
        for path in sorted(EXAMPLES.glob("*.json")):
            spec = json.loads(path.read_bytes())
            status, _, body = s.request("POST", "/v1/jobs", path.read_bytes())
            self.assertEqual(status, 201, (path.name, body))
            # Attitude presets, theta scans and Monte Carlo run for seconds to a minute (the
            # paper's 8 and 140 days, hundreds or thousands of passive flights): accepted, then
            # cancelled at once so that they do not hold the workers; the validation suite and
            # the client's preset tests check their physics.
            long_modes = {"theta_scan", "monte_carlo", "perturbation_sweep", "continuous_control", "impulse_maintenance"}
            if "attitude" in spec or long_modes & set(spec.get("inspection", {})):
                s.request("POST", f"/v1/jobs/{body['id']}:cancel")
                long_runs.append(body["id"])
                continue
            # Quick alone (< 1 s each), but the suite shares two cores with the rest of CTest:
            # a generous bound, and the job as it stood if it is not met.
            job = s.wait(body["id"], timeout_s=90)
            self.assertEqual(job["state"], "JOB_STATE_SUCCEEDED", (path.name, job))
        for job_id in long_runs:
            self.assertIn(s.wait(job_id)["state"], ("JOB_STATE_CANCELLED", "JOB_STATE_SUCCEEDED"))

    def test_nrlmsise00_drag_as_the_readme_writes_it(self):
        s = self.server
        readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
        found = re.search(r'`("drag": \{"atmosphere": "ATMOSPHERE_NRLMSISE00".*?\})`', readme, re.S)
        self.assertIsNotNone(found, "README's NRLMSISE-00 example")
        drag = json.loads("{" + found.group(1).replace("\n", " ") + "}")["drag"]
        self.assertEqual(len(drag["ap_history"]), 7)
        spec = example("orbit-leo-j2-1day")
        spec.update(name="msis", duration_s=6 * 3600)
        spec["orbit"]["drag"] = drag
        status, _, job = s.request("POST", "/v1/jobs", spec)
        self.assertEqual(status, 201, job)
        done = s.wait(job["id"])
        self.assertEqual(done["state"], "JOB_STATE_SUCCEEDED", done)
        self.assertEqual(done["spec"]["orbit"]["drag"]["atmosphere"], "ATMOSPHERE_NRLMSISE00")
        _, _, result = s.request("GET", f"/v1/jobs/{job['id']}/result?format=json")
        summary = {m["name"]: m["value"] for m in result["summary"]}
        self.assertLess(summary["mean_semi_major_axis_rate"], 0)  # it decays
        _, _, oem = s.request("GET", f"/v1/jobs/{job['id']}/result?format=oem", raw=True)
        self.assertIn(b"drag (NRLMSISE-00)", oem)

        for changed, path in ((dict(atmosphere="ATMOSPHERE_GOST_2004"), "orbit.drag.ap_history"),
                              (dict(ap_history=[12] * 6), "orbit.drag.ap_history"),
                              (dict(ap_history=[12, 12, 500, 12, 12, 12, 12]), "orbit.drag.ap_history[2]")):
            with self.subTest(path=path, changed=changed):
                bad = json.loads(json.dumps(spec))
                bad["orbit"]["drag"].update(changed)
                status, _, error = s.request("POST", "/v1/jobs", bad)
                self.assertEqual(status, 400, error)
                self.assertIn(path, [f["path"] for f in error["error"].get("fields", [])], error)

    def test_bad_input_is_refused_with_the_field_path_and_changes_nothing(self):
        s = self.server
        before = len(s.request("GET", "/v1/jobs?page_size=500")[2]["jobs"])
        good = example("orbit-leo-j2-1day")

        def variant(**changes):
            spec = json.loads(json.dumps(good))
            for path, value in changes.items():
                node = spec
                keys = path.split("__")
                for key in keys[:-1]:
                    node = node[key]
                if value is None:
                    node.pop(keys[-1])
                else:
                    node[keys[-1]] = value
            return spec

        cases = [
            (b'{"duration_s": 10,', "", "malformed JSON"),
            (b'[1, 2, 3]', "body", "expected a JSON object"),
            (variant(colour="red"), "colour", "unknown field"),
            (variant(orbit__perigee_km=400), "orbit.perigee_km", "unknown field"),
            (variant(name=12), "name", "expected a string"),
            (variant(orbit__gravity="GRAVITY_MOON"), "orbit.gravity", "unknown value"),
            (variant(orbit=None), "scenario", "required"),
            (variant(duration_s=-60), "duration_s", "positive"),
            (variant(orbit__perigee_altitude_km=-50), "orbit.perigee_altitude_km", "surface"),
            (variant(orbit__apogee_altitude_km=None), "orbit.apogee_altitude_km", "required"),
            (variant(sample_interval_s=0.001), "sample_interval_s", "server limit"),
            (variant(orbit__step_s=5000), "orbit.step_s", ""),
        ]
        for body, path, reason in cases:
            with self.subTest(path=path, reason=reason):
                status, _, error = s.request("POST", "/v1/jobs", body)
                self.assertEqual(status, 400, error)
                self.assertEqual(error["error"]["status"], "INVALID_ARGUMENT")
                self.assertIn(reason, error["error"]["message"])
                if path:
                    self.assertIn(path, [f["path"] for f in error["error"].get("fields", [])],
                                  error)

        hyperbolic = variant(orbit__perigee_altitude_km=None, orbit__apogee_altitude_km=None)
        hyperbolic["orbit"].update(semi_major_axis_km=7000, eccentricity=1.0)
        status, _, error = s.request("POST", "/v1/jobs", hyperbolic)
        self.assertEqual(status, 400)
        self.assertEqual(error["error"]["fields"][0]["path"], "orbit.eccentricity")

        status, _, error = s.request("POST", "/v1/jobs", b'{"name": "' + b"x" * (2 << 20) + b'"}')
        self.assertEqual(status, 413)

        after = len(s.request("GET", "/v1/jobs?page_size=500")[2]["jobs"])
        self.assertEqual(before, after)

    def test_unknown_jobs_filters_and_tokens(self):
        s = self.server
        for method, path in [("GET", "/v1/jobs/jnope"), ("GET", "/v1/jobs/jnope/result"),
                             ("GET", "/v1/jobs/jnope/events"), ("POST", "/v1/jobs/jnope:cancel")]:
            with self.subTest(path=path):
                status, _, error = s.request(method, path)
                self.assertEqual(status, 404)
                self.assertEqual(error["error"]["status"], "NOT_FOUND")
        self.assertEqual(s.request("GET", "/v1/jobs?state=SLEEPING")[0], 400)
        self.assertEqual(s.request("GET", "/v1/jobs?page_token=xyz")[0], 400)
        self.assertEqual(s.request("GET", "/v1/jobs?page_size=-3")[0], 400)

    def test_presets_by_name_and_unknown_names(self):
        s = self.server
        status, _, preset = s.request("GET", "/v1/presets/s1-table-3-4")
        self.assertEqual(status, 200)
        self.assertEqual(preset["name"], "s1-table-3-4")
        self.assertIn("impulse_maintenance", preset["spec"]["inspection"])
        for name in ("no-such-preset", "..%2F..%2Fetc%2Fpasswd", "%C3%A9t%C3%A9", "x" * 300):
            with self.subTest(name=name[:20]):
                status, _, error = s.request("GET", f"/v1/presets/{name}")
                self.assertEqual(status, 404)
                self.assertEqual(error["error"]["status"], "NOT_FOUND")
                if "%2F" not in name:  # a decoded "/" leaves the route: "no route"
                    self.assertIn("no preset", error["error"]["message"])

    def test_metrics_series_stay_few_whatever_the_paths(self):
        s = self.server
        for k in range(30):
            s.request("GET", f"/v1/nonsense-{k}")
            s.request("GET", f"/v1/presets/made-up-{k}")
        text = s.request("GET", "/metrics", raw=True)[2].decode()
        self.assertNotIn("nonsense-", text)
        self.assertNotIn("made-up-", text)
        self.assertIn('route="unmatched"', text)
        self.assertIn('route="/v1/presets/{name}"', text)

    def test_list_filters_by_state_and_pages_without_overlap(self):
        s = self.server
        ids = {s.submit(example("orbit-leo-two-body-1orbit"))["id"] for _ in range(5)}
        for job_id in ids:
            s.wait(job_id)
        seen, token = [], ""
        while True:
            _, _, page = s.request("GET", f"/v1/jobs?state=SUCCEEDED&page_size=2&page_token={token}")
            self.assertLessEqual(len(page["jobs"]), 2)
            seen += [j["id"] for j in page["jobs"]]
            for j in page["jobs"]:
                self.assertEqual(j["state"], "JOB_STATE_SUCCEEDED")
            token = page["next_page_token"]
            if not token:
                break
        self.assertEqual(len(seen), len(set(seen)))
        self.assertTrue(ids <= set(seen))
        _, _, queued = s.request("GET", "/v1/jobs?state=JOB_STATE_QUEUED")
        self.assertFalse(ids & {j["id"] for j in queued["jobs"]})

    def test_sse_delivers_the_same_samples_live_and_after_the_fact(self):
        s = self.server
        spec = example("orbit-leo-j2-1day")
        spec.update(name="sse", duration_s=100 * 86400, sample_interval_s=3600)
        spec["orbit"]["step_s"] = 2  # ~3 s of work, so the stream is caught live even under load
        job = s.submit(spec)
        live = s.sse_events(job["id"])
        kinds = [k for k, _ in live]
        self.assertEqual(kinds[-1], "status")
        self.assertEqual(live[-1][1]["status"]["state"], "JOB_STATE_SUCCEEDED")
        statuses = [d["status"]["state"] for k, d in live if k == "status"]
        self.assertIn("JOB_STATE_RUNNING", statuses)
        sequences = [int(d["sequence"]) for _, d in live]
        self.assertEqual(sequences, list(range(1, len(live) + 1)))
        live_samples = [smp for k, d in live if k == "samples" for smp in d["samples"]["samples"]]
        self.assertEqual(len(live_samples), 100 * 24 + 1)

        replay = s.sse_events(job["id"])  # a late subscriber: history from the store
        replay_samples = [smp for k, d in replay if k == "samples" for smp in d["samples"]["samples"]]
        self.assertEqual(replay_samples, live_samples)
        self.assertEqual(replay[0][1]["samples"]["columns"][0]["name"], "x")

    def test_inspection_tables_and_scans_are_indexed_by_their_abscissa(self):
        # Seed 001's design table is indexed by x0 and a theta scan by theta0, not by time: the
        # result, the CSV header and the event stream say so.
        s = self.server
        job = s.submit(example("s1-table-2-1"))
        self.assertEqual(s.wait(job["id"])["state"], "JOB_STATE_SUCCEEDED")
        _, _, result = s.request("GET", f"/v1/jobs/{job['id']}/result")
        self.assertEqual({k: result["abscissa"][k] for k in ("name", "unit")}, {"name": "x0", "unit": "m"})
        self.assertEqual([float(smp["t_s"]) for smp in result["samples"]], [250, 500, 1000, 5000, 10000])
        first_columns = [c["name"] for c in result["columns"][:3]]
        self.assertEqual(first_columns, ["y_dot0_h500km_e0", "y_dot0_hill_h500km_e0", "delta_y_dot0_h500km_e0"])
        # Table 2.1, 5 km at 500 km: (2.8) -11.0831 m/s, Hill -11.0851 (printed swapped).
        five_km = result["samples"][3]["values"]
        self.assertAlmostEqual(five_km[0], -11.0831, places=4)
        self.assertAlmostEqual(five_km[1], -11.0851, places=3)
        csv = s.request("GET", f"/v1/jobs/{job['id']}/result?format=csv", raw=True)[2].decode()
        self.assertTrue(csv.startswith("x0_m,y_dot0_h500km_e0_m_per_s,"), csv[:80])
        events = s.sse_events(job["id"])
        self.assertEqual({k: events[0][1]["samples"]["abscissa"][k] for k in ("name", "unit")}, {"name": "x0", "unit": "m"})

        spec = example("s1-fig-2-14")
        spec["inspection"]["theta_scan"].update(start_deg=45, end_deg=50, step_deg=2.5)
        spec["duration_s"] = 10 * 86400
        scan = s.submit(spec)
        self.assertEqual(s.wait(scan["id"])["state"], "JOB_STATE_SUCCEEDED")
        _, _, result = s.request("GET", f"/v1/jobs/{scan['id']}/result")
        self.assertEqual(result["abscissa"]["name"], "theta0")
        by_theta = {float(smp["t_s"]): smp["values"] for smp in result["samples"]}
        self.assertEqual(sorted(by_theta), [45, 47.5, 50])
        self.assertEqual(by_theta[47.5][1], 0)  # (1.5) holds through the 10-day cap at theta0*
        self.assertLess(by_theta[45][0], by_theta[47.5][0])

    def test_cancel_stops_a_running_job_within_a_second(self):
        s = self.server
        job = s.submit(long_orbit_spec("to-cancel"))
        self.assertEqual(s.wait(job["id"], states=("RUNNING",))["state"], "JOB_STATE_RUNNING")
        t0 = time.monotonic()
        status, _, body = s.request("POST", f"/v1/jobs/{job['id']}:cancel")  # no body, as curl -X POST
        self.assertEqual(status, 200, body)
        final = s.wait(job["id"], timeout_s=5)
        self.assertEqual(final["state"], "JOB_STATE_CANCELLED")
        self.assertLess(time.monotonic() - t0, 1.0)
        # Its samples up to the cancel are kept, marked partial, without a summary.
        status, headers, partial = s.request("GET", f"/v1/jobs/{job['id']}/result")
        self.assertEqual(status, 200)
        self.assertEqual(headers["Orbitlab-Result"], "partial")
        self.assertTrue(partial["partial"])
        self.assertEqual(partial["summary"], [])
        self.assertGreater(len(partial["samples"]), 0)
        # A job cancelled before it ran has none: 409 with its state (both workers kept busy).
        blockers = [s.submit(long_orbit_spec(f"blocker-{k}"))["id"] for k in range(2)]
        for blocker in blockers:
            s.wait(blocker, states=("RUNNING",))
        queued = s.submit(long_orbit_spec("queued-then-cancelled"))["id"]
        s.request("POST", f"/v1/jobs/{queued}:cancel")
        status, _, error = s.request("GET", f"/v1/jobs/{queued}/result")
        for blocker in blockers:
            s.request("POST", f"/v1/jobs/{blocker}:cancel")
        self.assertEqual(status, 409)
        self.assertIn("CANCELLED", error["error"]["message"])
        self.assertEqual(s.request("POST", f"/v1/jobs/{job['id']}:cancel", b"{}")[0], 409)

    def test_health_readiness_metrics_and_static_files(self):
        s = self.server
        self.assertEqual(s.request("GET", "/healthz")[0], 200)
        status, _, ready = s.request("GET", "/readyz")
        self.assertEqual((status, ready["status"], ready["workers"]), (200, "ready", 2))
        s.wait(s.submit(example("orbit-leo-two-body-1orbit"))["id"])
        _, _, metrics = s.request("GET", "/metrics", raw=True)
        text = metrics.decode()
        for series in ['orbitlab_jobs{state="JOB_STATE_SUCCEEDED"}', "orbitlab_queue_depth ",
                       'orbitlab_job_run_seconds_bucket{kind="orbit",le="+Inf"}',
                       'orbitlab_http_requests_total{method="POST",route="/v1/jobs",code="201"}',
                       'orbitlab_http_request_seconds_count{route="/v1/jobs/{id}"}',
                       "orbitlab_workers 2", "orbitlab_store_errors_total",
                       "# TYPE orbitlab_worker_busy_seconds_total counter"]:
            self.assertIn(series, text)
        busy = float(re.search(r"^orbitlab_worker_busy_seconds_total (\S+)$", text, re.M).group(1))
        self.assertGreater(busy, 0)  # the job just run

        status, headers, page = s.request("GET", "/", raw=True)
        self.assertEqual(status, 200)
        self.assertIn(b"<title>orbitlab</title>", page)
        self.assertEqual(s.request("GET", "/vendor/uPlot.iife.min.js", raw=True)[0], 200)
        # Path traversal never leaves the web root.
        with socket.create_connection(("127.0.0.1", s.http_port), timeout=5) as sock:
            sock.sendall(b"GET /../../../../etc/passwd HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
            reply = b""
            while chunk := sock.recv(65536):
                reply += chunk
        self.assertNotIn(b"root:", reply)
        self.assertRegex(reply.split(b"\r\n")[0], rb" (400|404) ")
        # A path that is not UTF-8 gets a JSON 404 (it used to end the process: found by
        # tests/fuzz/rest_request_fuzzer).
        with socket.create_connection(("127.0.0.1", s.http_port), timeout=5) as sock:
            sock.sendall(b"GET /\xff\xfe/v1 HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
            reply = b""
            while chunk := sock.recv(65536):
                reply += chunk
        self.assertRegex(reply.split(b"\r\n")[0], rb" 404 ")
        self.assertIn(b'"status":"NOT_FOUND"', reply)
        self.assertEqual(s.request("GET", "/healthz")[0], 200)


def exchange(port, data, timeout=10):
    """Sends raw bytes on a fresh connection; returns everything the server sends until it closes."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as sock:
        sock.sendall(data)
        reply = b""
        while chunk := sock.recv(65536):
            reply += chunk
    return reply


def status_lines(reply):
    """The status codes of the responses in `reply` (a response may follow a body directly)."""
    return re.findall(rb"HTTP/1\.1 (\d{3}) [A-Za-z ]+\r\n", reply)


class HttpFramingTest(unittest.TestCase):
    """#14 item 8: requests whose framing is ambiguous are refused, and the connection closed;
    pipelined and kept-alive requests are all answered."""

    @classmethod
    def setUpClass(cls):
        cls.server = OrbitlabServer("--workers", "1", "--max-body-bytes", "4096").start()

    @classmethod
    def tearDownClass(cls):
        cls.server.cleanup()

    def test_conflicting_or_negative_content_lengths_are_400(self):
        body = json.dumps(example("orbit-leo-two-body-1orbit")).encode()
        for lengths in ([len(body), len(body) - 10], [-1], [len(body), "x"]):
            head = b"POST /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
            head += b"".join(f"Content-Length: {n}\r\n".encode() for n in lengths)
            reply = exchange(self.server.http_port, head + b"\r\n" + body)
            self.assertEqual(status_lines(reply), [b"400"], (lengths, reply[:200]))
            self.assertIn(b'"status":"INVALID_ARGUMENT"', reply)
        both = (b"POST /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 5\r\nTransfer-Encoding: chunked\r\n\r\n"
                b"0\r\n\r\n")
        self.assertEqual(status_lines(exchange(self.server.http_port, both)), [b"400"])
        _, _, jobs = self.server.request("GET", "/v1/jobs")
        self.assertEqual(jobs.get("jobs", []), [], "none of them submitted a job")

    def test_pipelined_requests_are_all_answered_in_order(self):
        requests = b"".join(f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n".encode()
                            for path in ("/healthz", "/v1/none", "/readyz"))
        requests += b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"
        reply = exchange(self.server.http_port, requests)
        self.assertEqual(status_lines(reply), [b"200", b"404", b"200", b"200"])

    def test_a_kept_alive_connection_serves_many_requests(self):
        conn = http.client.HTTPConnection("127.0.0.1", self.server.http_port, timeout=10)
        try:
            for _ in range(50):  # cpp-httplib closed after 5
                conn.request("GET", "/healthz")
                response = conn.getresponse()
                self.assertEqual((response.status, response.read()), (200, b'{"status":"ok"}'))
                self.assertNotEqual(response.getheader("Connection"), "close")
        finally:
            conn.close()

    def test_a_body_over_the_limit_is_413_before_it_is_sent(self):
        # With Expect: 100-continue the client waits for a go-ahead: it gets the 413 instead.
        head = (b"POST /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                b"Content-Length: 100000\r\nExpect: 100-continue\r\n\r\n")
        reply = exchange(self.server.http_port, head)
        self.assertEqual(status_lines(reply), [b"413"])
        self.assertIn(b"--max-body-bytes", reply)
        continued = (b"POST /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 2\r\n"
                     b"Expect: 100-continue\r\nConnection: close\r\n\r\n")
        with socket.create_connection(("127.0.0.1", self.server.http_port), timeout=10) as sock:
            sock.sendall(continued)
            self.assertTrue(sock.recv(4096).startswith(b"HTTP/1.1 100 Continue\r\n\r\n"))
            sock.sendall(b"{}")
            reply = b""
            while chunk := sock.recv(65536):
                reply += chunk
        self.assertEqual(status_lines(reply), [b"400"])  # an empty spec: the body did arrive

    def test_unknown_host_names_are_refused_but_probes_answered(self):
        # #14 item 9 (DNS rebinding): a name this server is not known by gets 403, probes 200.
        for path, expected in (("/v1/jobs", b"403"), ("/", b"403"), ("/healthz", b"200"), ("/readyz", b"200")):
            reply = exchange(self.server.http_port,
                             f"GET {path} HTTP/1.1\r\nHost: rebound.example:8080\r\nConnection: close\r\n\r\n".encode())
            self.assertEqual(status_lines(reply), [expected], path)
        self.assertEqual(self.server.request("GET", "/v1/jobs")[0], 200)  # Host: 127.0.0.1:port

    def test_http_1_0_and_head(self):
        reply = exchange(self.server.http_port, b"GET /healthz HTTP/1.0\r\n\r\n")
        self.assertTrue(reply.startswith(b"HTTP/1.0 200 "), reply[:60])
        self.assertTrue(reply.endswith(b'{"status":"ok"}'))
        reply = exchange(self.server.http_port, b"HEAD /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
        self.assertIn(b"Content-Length: 15\r\n", reply)
        self.assertTrue(reply.endswith(b"\r\n\r\n"), "no body after a HEAD's head")


class CompressionAndCachingTest(unittest.TestCase):
    """#14 item 12: gzip chosen by the server (no Brotli at its slowest), the dashboard's files
    pre-compressed at build time, ETag + 304 for files and finished results."""

    @classmethod
    def setUpClass(cls):
        cls.server = OrbitlabServer("--workers", "1").start()

    @classmethod
    def tearDownClass(cls):
        cls.server.cleanup()

    BROWSER = {"Accept-Encoding": "gzip, deflate, br, zstd"}

    def get(self, path, headers=None):
        conn = http.client.HTTPConnection("127.0.0.1", self.server.http_port, timeout=30)
        try:
            conn.request("GET", path, headers=headers or {})
            response = conn.getresponse()
            return response.status, {k.lower(): v for k, v in response.getheaders()}, response.read()
        finally:
            conn.close()

    def test_dashboard_files_come_pre_compressed_and_revalidate(self):
        status, plain_headers, plain = self.get("/vendor/three.core.js")
        self.assertEqual(status, 200)
        self.assertNotIn("content-encoding", plain_headers)
        status, headers, packed = self.get("/vendor/three.core.js", self.BROWSER)
        self.assertEqual((status, headers["content-encoding"], headers["vary"]), (200, "gzip", "Accept-Encoding"))
        self.assertEqual(gzip.decompress(packed), plain)
        self.assertLess(len(packed), len(plain) / 3)
        self.assertEqual(headers["cache-control"], "no-cache")
        for tag in (plain_headers["etag"], headers["etag"]):
            status, again, body = self.get("/vendor/three.core.js", {"If-None-Match": tag, **self.BROWSER})
            self.assertEqual((status, body), (304, b""), tag)
            self.assertEqual(again["etag"], plain_headers["etag"])
        self.assertEqual(self.get("/vendor/three.core.js", {"If-None-Match": '"other"'})[0], 200)

    def test_results_are_gzipped_for_browsers_and_carry_an_etag(self):
        s = self.server
        job = s.wait(s.submit(example("orbit-leo-j2-1day"))["id"])
        path = f"/v1/jobs/{job['id']}/result"
        status, headers, plain = self.get(path)
        self.assertEqual(status, 200)
        self.assertNotIn("content-encoding", headers)
        status, zipped_headers, packed = self.get(path, self.BROWSER)
        self.assertEqual((status, zipped_headers["content-encoding"]), (200, "gzip"))
        self.assertEqual(gzip.decompress(packed), plain)
        self.assertEqual(zipped_headers["etag"], headers["etag"][:-1] + '-gz"')
        self.assertEqual(headers["cache-control"], "private, no-cache")
        self.assertEqual(self.get(path, {"If-None-Match": headers["etag"]})[:3:2], (304, b""))
        self.assertEqual(self.get(path, {"If-None-Match": zipped_headers["etag"], **self.BROWSER})[0], 304)
        csv_status, csv_headers, _ = self.get(path + "?format=csv", {"If-None-Match": headers["etag"]})
        self.assertEqual(csv_status, 200, "another format is another tag")
        self.assertNotEqual(csv_headers["etag"], headers["etag"])
        # Protobuf (doubles barely compress) and event streams (events must leave at once) stay as they are.
        status, proto_headers, _ = self.get(path + "?format=protobuf", self.BROWSER)
        self.assertNotIn("content-encoding", proto_headers)
        conn = http.client.HTTPConnection("127.0.0.1", s.http_port, timeout=30)
        conn.request("GET", f"/v1/jobs/{job['id']}/events", headers=self.BROWSER)
        events = conn.getresponse()
        self.assertNotIn("content-encoding", {k.lower() for k, _ in events.getheaders()})
        events.read()
        conn.close()


class BackpressureAndLimitsTest(unittest.TestCase):
    def setUp(self):
        self.server = OrbitlabServer("--workers", "1", "--queue-capacity", "1",
                                     "--max-duration-s", "2e7", "--max-integration-steps", "1e8").start()

    def tearDown(self):
        self.server.cleanup()

    def test_requests_on_a_kept_alive_connection_do_not_wait_for_delayed_acks(self):
        # #14 item 4: with Nagle's algorithm on, each request after the first on a connection
        # waited ~40 ms for the client's delayed ACK, ~40x a request on a fresh connection. A
        # ratio of the two, measured interleaved, so that a busy machine slows both alike.
        def timed(conn):
            start = time.perf_counter()
            conn.request("GET", "/healthz")
            response = conn.getresponse()
            response.read()
            self.assertEqual(response.status, 200)
            return time.perf_counter() - start

        kept = http.client.HTTPConnection("127.0.0.1", self.server.http_port, timeout=30)
        kept_s, fresh_s = [], []
        try:
            for _ in range(60):
                kept_s.append(timed(kept))
                fresh = http.client.HTTPConnection("127.0.0.1", self.server.http_port, timeout=30)
                try:
                    fresh_s.append(timed(fresh))
                finally:
                    fresh.close()
        finally:
            kept.close()
        kept_median, fresh_median = sorted(kept_s)[30], sorted(fresh_s)[30]
        self.assertLess(kept_median, 3 * fresh_median + 0.005,
                        f"kept-alive median {1000 * kept_median:.2f} ms, fresh {1000 * fresh_median:.2f} ms")

    def test_full_queue_answers_429_with_retry_after(self):
        s = self.server
        running = s.submit(long_orbit_spec("a"))
        s.wait(running["id"], states=("RUNNING",))
        queued = s.submit(long_orbit_spec("b"))
        status, headers, error = s.request("POST", "/v1/jobs", long_orbit_spec("c"))
        self.assertEqual(status, 429)
        self.assertEqual(headers["Retry-After"], "1")
        self.assertEqual(error["error"]["status"], "RESOURCE_EXHAUSTED")
        for job in (queued, running):
            s.request("POST", f"/v1/jobs/{job['id']}:cancel")
        self.assertEqual(s.wait(running["id"])["state"], "JOB_STATE_CANCELLED")
        self.assertEqual(s.request("POST", "/v1/jobs", example("orbit-leo-two-body-1orbit"))[0], 201)

    def test_work_above_the_server_limits_is_refused(self):
        tiny_steps = example("orbit-leo-j2-1day")
        tiny_steps["orbit"]["step_s"] = 0.0001  # 8.6e8 steps: over this server's 1e8
        status, _, error = self.server.request("POST", "/v1/jobs", tiny_steps)
        self.assertEqual(status, 400)
        self.assertIn("integration steps", error["error"]["message"])
        monte_carlo = example("s1-mc-circular-a10km")
        monte_carlo["inspection"]["monte_carlo"]["runs"] = 100001
        status, _, error = self.server.request("POST", "/v1/jobs", monte_carlo)
        self.assertEqual(status, 400)
        self.assertIn("inspection.monte_carlo.runs", [f["path"] for f in error["error"]["fields"]])

    def test_duration_above_the_server_limit_is_refused(self):
        spec = example("orbit-leo-j2-1day")
        spec["duration_s"] = 3e7
        status, _, error = self.server.request("POST", "/v1/jobs", spec)
        self.assertEqual(status, 400)
        self.assertEqual(error["error"]["fields"][0]["path"], "duration_s")
        self.assertIn("server limit", error["error"]["message"])


class ConfigFileTest(unittest.TestCase):
    def test_config_file_sets_options_and_flags_override_it(self):
        server = OrbitlabServer()
        try:
            config = server.data_dir / "orbitlab.conf"
            config.write_text('workers = 3\nqueue-capacity = 7\nmax-duration-s = 100\n'
                              'http-listen = "127.0.0.1:1"\n')
            # The harness's own --http-listen 127.0.0.1:0 comes after --config and wins.
            server.extra_args = ["--config", str(config)]
            server.start()
            _, _, ready = server.request("GET", "/readyz")
            self.assertEqual(ready["workers"], 3)
            spec = example("orbit-leo-two-body-1orbit")
            status, _, error = server.request("POST", "/v1/jobs", spec)
            self.assertEqual(status, 400)
            self.assertIn("server limit of 100 s", error["error"]["message"])
        finally:
            server.cleanup()



class RetentionTest(unittest.TestCase):
    """#19: with --retain-days, a finished job is deleted that long after it finished, with its
    result; queued and running jobs stay whatever their age."""

    def test_finished_jobs_go_once_the_retention_time_has_passed(self):
        retain_s = 20.0  # sweeps every 2 s
        server = OrbitlabServer("--workers", "1", "--retain-days", repr(retain_s / 86400)).start()
        self.addCleanup(server.cleanup)
        done = server.submit(example("orbit-leo-two-body-1orbit"))["id"]
        finished = server.wait(done)
        self.assertEqual(finished["state"], "JOB_STATE_SUCCEEDED")
        still_running = long_orbit_spec("retained-while-running")
        still_running["duration_s"] = 400 * 86400
        still_running["orbit"]["step_s"] = 0.1  # about a minute on a fast machine: it outlasts the wait
        running = server.submit(still_running)["id"]
        server.wait(running, states=("RUNNING",))
        deadline = time.monotonic() + retain_s + 60
        status = 200
        while status == 200 and time.monotonic() < deadline:
            status = server.request("GET", f"/v1/jobs/{done}")[0]
            if status == 200:
                time.sleep(0.2)
        self.assertEqual(status, 404)
        gone_after_s = time.time() - int(finished["finished_unix_ms"]) / 1000
        self.assertGreaterEqual(gone_after_s, retain_s - 1)  # not before its time (clock steps aside)
        self.assertEqual(server.request("GET", f"/v1/jobs/{done}/result?format=csv", raw=True)[0], 404)
        self.assertEqual(server.request("GET", f"/v1/jobs/{running}")[2]["state"], "JOB_STATE_RUNNING")
        metrics = server.request("GET", "/metrics", raw=True)[2].decode()
        self.assertIn('orbitlab_jobs_deleted_total{reason="retention"} 1', metrics)
        self.assertIn("retention: deleted 1 jobs", server.log())
        server.request("POST", f"/v1/jobs/{running}:cancel")

    def test_a_negative_retention_is_refused(self):
        server = OrbitlabServer("--retain-days", "-1")
        self.addCleanup(server.cleanup)
        with self.assertRaisesRegex(RuntimeError, "retain-days"):
            server.start(timeout_s=10)

if __name__ == "__main__":
    unittest.main()
