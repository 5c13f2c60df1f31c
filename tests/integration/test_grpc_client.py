"""The Python gRPC client (clients/python) against a real server: submit, watch with a late
subscriber, results, list, cancel, errors with the same messages as REST, health, and the
command line."""

import json
import subprocess
import sys
import time
import unittest
from pathlib import Path

import grpc

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import REPO, OrbitlabServer, example, long_orbit_spec  # noqa: E402

from orbitlab_client import OrbitlabClient, OrbitlabError, SpecError  # noqa: E402
from orbitlab.v1 import orbitlab_pb2 as pb  # noqa: E402
from orbitlab.v1 import orbitlab_pb2_grpc as pb_grpc  # noqa: E402


class GrpcClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = OrbitlabServer("--workers", "2").start()
        cls.client = OrbitlabClient(cls.server.grpc_target)

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        cls.server.cleanup()

    def test_submit_watch_and_fetch_the_result(self):
        job = self.client.submit(example("orbit-leo-j2-1day"))
        self.assertEqual(job.state, pb.JOB_STATE_QUEUED)
        samples, states = 0, []

        def on_event(event):
            nonlocal samples
            if event.HasField("samples"):
                samples += len(event.samples.samples)
            else:
                states.append(event.status.state)

        final = self.client.wait(job.id, on_event)
        self.assertEqual(final.state, pb.JOB_STATE_SUCCEEDED)
        self.assertEqual(states[-1], pb.JOB_STATE_SUCCEEDED)
        self.assertEqual(samples, 1441)
        result = self.client.result(job.id)
        self.assertEqual(len(result.samples), 1441)
        # The same bytes as the REST gateway's CSV and OEM (the OEM's creation date aside).
        rest_csv = self.server.request("GET", f"/v1/jobs/{job.id}/result?format=csv", raw=True)[2]
        self.assertEqual(self.client.export(job.id, "csv"), rest_csv)
        rest_oem = self.server.request("GET", f"/v1/jobs/{job.id}/result?format=oem", raw=True)[2]
        strip = lambda text: [l for l in text.decode().split("\n") if not l.startswith("CREATION_DATE")]
        self.assertEqual(strip(self.client.export(job.id, "oem")), strip(rest_oem))
        for frame in ("GCRF", "MOD"):  # and per frame
            rest = self.server.request("GET", f"/v1/jobs/{job.id}/result?format=oem&frame={frame}", raw=True)[2]
            self.assertEqual(strip(self.client.export(job.id, "oem", frame)), strip(rest))
            self.assertIn(f"REF_FRAME = {frame}", strip(rest))

    def test_seed000_full_model_preset_decays_and_exports_oem(self):
        preset = next(p for p in self.client.presets() if p.name == "orbit-s0-full-8day")
        job = self.client.submit(preset.spec)
        self.assertEqual(self.client.wait(job.id).state, pb.JOB_STATE_SUCCEEDED)
        result = self.client.result(job.id)
        self.assertEqual(len(result.samples), 8 * 1440 + 1)
        summary = {m.name: m.value for m in result.summary}
        # Drag at 400-450 km with C_D A/m = 1.81e-3 m^2/kg and F10.7 = 150: ~25 m/day.
        self.assertLess(summary["mean_semi_major_axis_rate"], -0.01)
        self.assertGreater(summary["mean_semi_major_axis_rate"], -0.05)
        altitude = [s.values[6] for s in result.samples]
        self.assertLess(min(altitude), 400.0)   # spherical altitude dips below the perigee height
        oem = self.client.export(job.id, "oem").decode().split("\n")
        self.assertIn("STOP_TIME = 2007-09-29T09:10:34.000", oem)

    def test_attitude_history_exports_as_ccsds_aem_on_both_transports(self):
        spec = example("s0-law17-140day")
        spec.update(name="aem", duration_s=7200, sample_interval_s=60)
        job = self.client.submit(spec)
        self.assertEqual(self.client.wait(job.id).state, pb.JOB_STATE_SUCCEEDED)
        status, headers, rest_aem = self.server.request("GET", f"/v1/jobs/{job.id}/result?format=aem", raw=True)
        self.assertEqual(status, 200)
        self.assertEqual(headers["Content-Type"], "application/ccsds-aem")
        self.assertIn(f'filename="{job.id}.aem"', headers["Content-Disposition"])
        strip = lambda text: [l for l in text.decode().split("\n") if not l.startswith("CREATION_DATE")]
        self.assertEqual(strip(self.client.export(job.id, "aem")), strip(rest_aem))
        lines = strip(rest_aem)
        self.assertEqual(lines[0], "CCSDS_AEM_VERS = 2.0")
        data = lines[lines.index("DATA_START") + 1:lines.index("DATA_STOP")]
        self.assertEqual(len(data), 121)
        self.assertTrue(data[0].startswith("2007-09-21T09:10:34.000 "))
        for line in data:
            q = [float(v) for v in line.split()[1:]]
            self.assertAlmostEqual(sum(c * c for c in q), 1.0, places=9)
        # The command line writes the same file.
        cli = [str(REPO / "clients" / "orbitlab"), "--server", self.server.grpc_target]
        run = subprocess.run(cli + ["result", job.id, "--format", "aem"], capture_output=True, text=True, timeout=60)
        self.assertEqual(run.returncode, 0, run.stderr)
        self.assertEqual(strip(run.stdout.encode()), lines)

    def test_aem_of_a_job_without_inertial_attitude_is_a_failed_precondition(self):
        job = self.client.submit(example("orbit-leo-two-body-1orbit"))
        self.assertEqual(self.client.wait(job.id).state, pb.JOB_STATE_SUCCEEDED)
        status, _, body = self.server.request("GET", f"/v1/jobs/{job.id}/result?format=aem")
        self.assertEqual(status, 409)
        self.assertIn("full model", body["error"]["message"])
        with self.assertRaises(OrbitlabError) as caught:
            self.client.export(job.id, "aem")
        self.assertEqual(caught.exception.code, grpc.StatusCode.FAILED_PRECONDITION)
        self.assertIn("format aem applies to attitude jobs", str(caught.exception))

    def test_every_seed000_preset_runs_through_the_client_with_the_papers_numbers(self):
        # Issue 4's presets, all submitted at once (the server's two workers share them), each
        # followed to its end; the checks are the headline number of each (tolerances as in
        # tests/validation, which hold the reasons).
        presets = {p.name: p for p in self.client.presets() if p.name.startswith("s0-")}
        self.assertEqual(set(presets), {
            "s0-passive-8day", "s0-law11-a0-8day", "s0-law15-8day", "s0-law17-140day",
            "s0-law19-8day", "s0-law17-analysis", "s0-law19-analysis", "s0-passive-search",
            "s0-a0-averaging"})
        jobs = {name: self.client.submit(p.spec) for name, p in presets.items()}
        summaries, samples = {}, {}
        for name, job in jobs.items():
            final = self.client.wait(job.id)
            self.assertEqual(final.state, pb.JOB_STATE_SUCCEEDED, f"{name}: {final.error}")
            result = self.client.result(job.id)
            summaries[name] = {m.name: m.value for m in result.summary}
            samples[name] = len(result.samples)
        for name in ("s0-passive-8day", "s0-law11-a0-8day", "s0-law15-8day", "s0-law19-8day"):
            self.assertEqual(samples[name], 8 * 1440 + 1, name)
        self.assertEqual(samples["s0-law17-140day"], 140 * 144 + 1)
        self.assertLess(summaries["s0-law17-140day"]["max_wheel_momentum"], 2.5)
        self.assertAlmostEqual(summaries["s0-law17-analysis"]["k_omega2"], 28.80, places=2)
        self.assertAlmostEqual(summaries["s0-law19-analysis"]["k_omega3"], 721.26, delta=0.2)
        self.assertAlmostEqual(summaries["s0-passive-search"]["delta"], 1.34, delta=0.02)
        self.assertAlmostEqual(summaries["s0-passive-search"]["gamma"], 0.06, delta=0.006)  # issue 20: the partials as worded
        self.assertAlmostEqual(summaries["s0-a0-averaging"]["delta"], 0.801, delta=0.01)
        ratio = (summaries["s0-law15-8day"]["final_wheel_momentum"] /
                 summaries["s0-law11-a0-8day"]["final_wheel_momentum"])
        self.assertAlmostEqual(ratio, 23, delta=2)

    def test_every_seed001_preset_runs_through_the_client_with_the_theses_numbers(self):
        presets = {p.name: p for p in self.client.presets() if p.name.startswith("s1-")}
        self.assertTrue({"s1-table-2-1", "s1-table-2-2", "s1-fig-2-14", "s1-molniya-scan",
                         "s1-gto-scan", "s1-mc-circular-a10km", "s1-mc-circular-a0p2km",
                         "s1-mc-molniya", "s1-mc-gto"} <= set(presets), sorted(presets))
        # The Monte Carlo presets run 1000 trials per cycle (up to half a minute on HEO); here 60.
        # So do Tables 4.10/4.11's flights with navigation errors; here 50.
        for name, p in presets.items():
            inspection = p.spec.inspection
            if inspection.HasField("monte_carlo"):
                inspection.monte_carlo.runs = 60
            if inspection.continuous_control.control.navigation_runs:
                inspection.continuous_control.control.navigation_runs = 50
            if inspection.impulse_maintenance.maintenance.runs:  # fig 3.19's 1000 missions: here 10
                inspection.impulse_maintenance.maintenance.runs = 10
        jobs = {name: self.client.submit(p.spec) for name, p in presets.items()}
        again = self.client.submit(presets["s1-mc-gto"].spec)  # the same seed
        results = {}
        for name, job in jobs.items():
            final = self.client.wait(job.id)
            self.assertEqual(final.state, pb.JOB_STATE_SUCCEEDED, f"{name}: {final.error}")
            results[name] = self.client.result(job.id)
        summary = lambda name: {m.name: m.value for m in results[name].summary}
        table = results["s1-table-2-2"]
        self.assertEqual(table.abscissa.name, "x0")
        # Table 2.2, e = 0.05, H = 500 km, x0 = 10 km: (2.8) -22.1685, Hill -22.7176 m/s.
        column = [c.name for c in table.columns].index("y_dot0_h500km_e0.05")
        self.assertAlmostEqual(table.samples[4].values[column], -22.1685, places=3)
        self.assertAlmostEqual(table.samples[4].values[column + 1], -22.7176, places=3)
        # Fig 2.14: t* reaches the 70-day cap exactly at the four theta0*.
        capped = [s.t_s for s in results["s1-fig-2-14"].samples if s.values[1] == 0]
        self.assertEqual(capped, [47.5, 132.5, 227.5, 312.5])
        # Figs 2.15/2.16: near each theta0* of (2.12) t* is at least t* 20 deg to either side.
        for name in ("s1-molniya-scan", "s1-gto-scan"):
            s = summary(name)
            t_star = {smp.t_s: smp.values[0] for smp in results[name].samples}  # 5 deg grid
            at = lambda theta: t_star[(5 * round(theta / 5)) % 360]
            for k in range(1, 5):
                star = s[f"theta0_star_{k}"]
                self.assertGreaterEqual(at(star), at(star - 20), f"{name} theta0* {star}")
                self.assertGreaterEqual(at(star), at(star + 20), f"{name} theta0* {star}")
            self.assertEqual(len(results[name].columns), 4)  # with and without the Moon
        self.assertEqual(summary("s1-passive-circular-theta-star")["t_star_reached"], 0)
        # Figs 2.17-2.19: 10 m in x0 or 0.01 m/s in y0' cost far more t* than 1 deg in theta0.
        sweep = lambda name: {s.t_s: s.values[0] for s in results[name].samples}
        self.assertEqual(results["s1-fig-2-19"].abscissa.name, "dtheta0")
        self.assertGreater(sweep("s1-fig-2-19")[1.0], 10 * sweep("s1-fig-2-17")[10.0])
        self.assertGreater(sweep("s1-fig-2-19")[1.0], 10 * sweep("s1-fig-2-18")[0.01])
        self.assertGreater(summary("s1-design-molniya")["rho_max"], 2 * 5000)
        # Figs 2.12-2.13: drag's t* meets J2's between 400 and 700 km (orbitlab: 532 km).
        self.assertEqual(results["s1-fig-2-12-13"].abscissa.name, "altitude")
        self.assertTrue(400 < summary("s1-fig-2-12-13")["drag_j2_crossover_dsigma0.003"] < 700)
        # Chapter 4 (rho_a = 6e-12 kg/m^3 at 400 km): Table 4.7's LQR at N = 5 spends 0.41 m/s and
        # leaves |dE| = 1890; Table 4.14's uncontrolled drift at 400 km gives 1440 m^2/s^2.
        self.assertAlmostEqual(summary("s1-table-4-7")["delta_v_lqr_n5"], 0.41, delta=0.02)
        self.assertAlmostEqual(summary("s1-table-4-7")["energy_difference_proxy_lqr_n5"], 1890, delta=0.05 * 1890)
        self.assertAlmostEqual(summary("s1-table-4-14")["energy_difference_proxy_none_h400"], 1440, delta=0.05 * 1440)
        self.assertEqual(len(results["s1-table-4-1"].columns), 3 * 12)
        # Table 4.10: with navigation errors SDRE needs far less delta-V than LQR at N = 5.
        t410 = summary("s1-table-4-10")
        self.assertEqual(t410["navigation_runs_lqr_n5"], 50)
        self.assertLess(t410["delta_v_mean_sdre_n5"], t410["delta_v_mean_lqr_n5"])
        # Chapter 3: ten corrections per point; 47.5 deg shrinks the trajectory, 132.5 deg grows it.
        t31 = summary("s1-table-3-1")
        self.assertEqual([t31[f"impulses_theta{p}"] for p in ("47.5", "132.5", "227.5", "312.5")], [10] * 4)
        self.assertLess(t31["impulse10_rho_max_after_theta47.5"], 0.85 * t31["rho_max_nominal_theta47.5"])
        self.assertGreater(t31["impulse10_rho_max_after_theta132.5"], 1.2 * t31["rho_max_nominal_theta132.5"])
        self.assertEqual(summary("s1-table-3-3")["impulses_theta40.2"], 5)
        self.assertLessEqual(summary("s1-table-3-4")["delta_v_total_dv0.4"], 50)
        # Table 3.2: single impulses of about 0.3 m/s at every point A-D.
        for point in "abcd":
            self.assertTrue(0.2 < summary("s1-table-3-2")[f"runs_mean_delta_v_median_{point}"] < 0.5, point)
        # Figs 3.23/3.24: the methodology on HEO corrects at least once in 70 days.
        self.assertGreaterEqual(summary("s1-fig-3-23")["impulses"], 1)
        self.assertGreaterEqual(summary("s1-fig-3-24")["impulses"], 1)
        # Fig 3.20: the mean impulse stays below 2 m/s in 95 % of the missions.
        self.assertEqual(summary("s1-fig-3-19")["runs"], 10)
        self.assertLess(summary("s1-fig-3-19")["runs_mean_delta_v_p95"], 2)
        # Figs 2.1, 2.5-2.11: families of trajectories and their sizes against theta0.
        self.assertAlmostEqual(summary("s1-fig-2-1")["rho_max_e0"], 10000, delta=5)
        self.assertEqual(len(results["s1-fig-2-6"].columns), 3 * 8)
        for name in ("s1-fig-2-8", "s1-fig-2-10"):
            rho_min = [c.name for c in results[name].columns].index("rho_min_x1km")
            self.assertTrue(all(abs(s.values[rho_min] - 1000) < 1 for s in results[name].samples), name)
        # Monte Carlo: one row per trial, both cycles in it, the statistics in the summary, and
        # the same trials from the same seed.
        for name in ("s1-mc-circular-a10km", "s1-mc-circular-a0p2km", "s1-mc-molniya", "s1-mc-gto"):
            self.assertEqual(results[name].abscissa.name, "run", name)
            self.assertEqual(len(results[name].samples), 60, name)
            self.assertEqual(len(results[name].columns), 18, name)
        self.assertLess(summary("s1-mc-circular-a0p2km")["t_star_median_position"],
                        summary("s1-mc-circular-a10km")["t_star_median_position"])
        self.assertEqual(self.client.wait(again.id).state, pb.JOB_STATE_SUCCEEDED)
        self.assertEqual(list(self.client.result(again.id).samples), list(results["s1-mc-gto"].samples))

    def test_late_subscriber_first_receives_what_was_already_produced(self):
        spec = example("orbit-leo-j2-1day")
        spec.update(name="late", duration_s=30 * 86400, sample_interval_s=600)
        spec["orbit"]["step_s"] = 2
        job = self.client.submit(spec)
        while self.client.get(job.id).progress < 0.3:
            time.sleep(0.01)
        events = list(self.client.watch(job.id))
        first_batch = next(e for e in events if e.HasField("samples"))
        self.assertEqual(first_batch.samples.columns[0].name, "x")
        self.assertEqual(first_batch.samples.samples[0].t_s, 0.0)  # history from t = 0
        times = [s.t_s for e in events if e.HasField("samples") for s in e.samples.samples]
        self.assertEqual(times, [600.0 * k for k in range(30 * 144 + 1)])
        self.assertEqual([e.sequence for e in events], list(range(1, len(events) + 1)))
        self.assertEqual(events[-1].status.state, pb.JOB_STATE_SUCCEEDED)

    def test_errors_carry_the_rest_messages(self):
        bad = {"duration_s": -1, "sample_interval_s": 60,
               "orbit": {"semi_major_axis_km": 7000, "eccentricity": 1.5}}
        with self.assertRaises(OrbitlabError) as caught:
            self.client.submit(bad)
        self.assertEqual(caught.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        rest = self.server.request("POST", "/v1/jobs", bad)[2]
        self.assertEqual(caught.exception.message, rest["error"]["message"])
        self.assertIn("orbit.eccentricity", caught.exception.message)
        # The fields come as google.rpc.BadRequest in the rich status: a SpecError naming them,
        # the same paths as REST's error.fields.
        self.assertIsInstance(caught.exception, SpecError)
        self.assertEqual([path for path, _ in caught.exception.fields], [f["path"] for f in rest["error"]["fields"]])
        self.assertRegex(str(caught.exception), r"\n  orbit\.eccentricity: ")
        # A field the proto does not have is refused by the client's parser, with its path.
        with self.assertRaises(SpecError) as caught:
            self.client.submit({"orbit": {"perigee_km": 400}})
        self.assertEqual(caught.exception.fields[0][0], "orbit.perigee_km")
        with self.assertRaises(OrbitlabError) as caught:
            self.client.get("jmissing")
        self.assertEqual(caught.exception.code, grpc.StatusCode.NOT_FOUND)
        with self.assertRaises(OrbitlabError) as caught:
            list(self.client.watch("jmissing"))
        self.assertEqual(caught.exception.code, grpc.StatusCode.NOT_FOUND)
        # A message over the server's size limit (--max-body-bytes, 1 MiB) is refused whole.
        # Enum values the proto does not name (#14 item 6): refused with the field, not defaulted.
        for call, request, field in ((self.client._stub.ListJobs, pb.ListJobsRequest(state=77), "state"),
                                     (self.client._stub.ExportResult, pb.ExportResultRequest(id="jmissing", format=99), "format")):
            with self.assertRaises(grpc.RpcError) as caught:
                call(request, timeout=30)
            self.assertEqual(caught.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
            self.assertIn(f"{field}: {77 if field == 'state' else 99} is not a value of", caught.exception.details())
        law = {"duration_s": 60, "sample_interval_s": 10, "attitude": {"law": 999}}
        with self.assertRaises(OrbitlabError) as caught:
            self.client.submit(law)
        self.assertEqual(caught.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("attitude.law: 999 is not a value of Law", caught.exception.message)
        huge = dict(bad, name="x" * (2 << 20))
        with self.assertRaises(OrbitlabError) as caught:
            self.client.submit(huge)
        self.assertEqual(caught.exception.code, grpc.StatusCode.RESOURCE_EXHAUSTED)
        self.assertEqual(self.client.health(), "SERVING")

    def test_cancel_list_presets_and_health(self):
        job = self.client.submit(long_orbit_spec("grpc-cancel"))
        while self.client.get(job.id).state != pb.JOB_STATE_RUNNING:
            time.sleep(0.01)
        self.client.cancel(job.id)
        final = self.client.wait(job.id)
        self.assertEqual(final.state, pb.JOB_STATE_CANCELLED)
        # What the run produced before the cancel is its partial result (#18 item 6).
        partial = self.client.result(job.id)
        self.assertTrue(partial.partial)
        self.assertGreater(len(partial.samples), 0)
        self.assertEqual(len(partial.summary), 0)
        self.assertEqual(self.client.export(job.id, "csv").count(b"\n"), len(partial.samples) + 1)

        cancelled = self.client.list(state="CANCELLED")
        self.assertIn(job.id, [j.id for j in cancelled.jobs])
        self.assertIn("orbit-leo-j2-1day", [p.name for p in self.client.presets()])
        self.assertEqual(self.client.health(), "SERVING")
        metrics = self.server.request("GET", "/metrics", raw=True)[2].decode()
        self.assertIn('orbitlab_grpc_requests_total{method="CancelJob",code="OK"}', metrics)

    def test_list_filters_and_delete(self):
        """#19: ListJobs filters by kind and name prefix; DeleteJob takes a finished job only."""
        job = self.client.submit(long_orbit_spec("grpc-delete-me"))
        with self.assertRaises(OrbitlabError) as refused:
            self.client.delete(job.id)  # queued or running
        self.assertEqual(refused.exception.code, grpc.StatusCode.FAILED_PRECONDITION)
        self.client.cancel(job.id)
        self.assertEqual(self.client.wait(job.id).state, pb.JOB_STATE_CANCELLED)
        listed = self.client.list(kind="orbit", name_prefix="grpc-delete")
        self.assertEqual([j.id for j in listed.jobs], [job.id])
        self.assertEqual(len(self.client.list(kind="inspection", name_prefix="grpc-delete").jobs), 0)
        with self.assertRaises(OrbitlabError) as bad:
            self.client.list(kind="rocket")
        self.assertEqual(bad.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.client.delete(job.id)
        with self.assertRaises(OrbitlabError) as gone:
            self.client.get(job.id)
        self.assertEqual(gone.exception.code, grpc.StatusCode.NOT_FOUND)

    def test_command_line(self):
        cli = [str(REPO / "clients" / "orbitlab"), "--server", self.server.grpc_target]
        run = subprocess.run(cli + ["submit", "orbit-leo-two-body-1orbit", "--watch"],
                             capture_output=True, text=True, timeout=60)
        self.assertEqual(run.returncode, 0, run.stderr)
        job = json.loads(run.stdout)
        self.assertEqual(job["state"], "JOB_STATE_SUCCEEDED")
        self.assertIn("100.0 %", run.stderr)  # the progress line
        run = subprocess.run(cli + ["result", job["id"], "--format", "csv"],
                             capture_output=True, text=True, timeout=60)
        self.assertEqual(run.returncode, 0, run.stderr)
        self.assertEqual(len(run.stdout.strip().split("\n")), 1 + 187)  # 5580 s every 30 s
        run = subprocess.run(cli + ["result", job["id"], "--format", "oem"],
                             capture_output=True, text=True, timeout=60)
        self.assertEqual(run.returncode, 0, run.stderr)
        self.assertTrue(run.stdout.startswith("CCSDS_OEM_VERS = 3.0"))
        run = subprocess.run(cli + ["list", "--state", "SUCCEEDED"], capture_output=True,
                             text=True, timeout=60)
        self.assertIn(job["id"], run.stdout)
        run = subprocess.run(cli + ["list", "--kind", "orbit", "--name", "orbit-leo-two-body"],
                             capture_output=True, text=True, timeout=60)
        self.assertIn(job["id"], run.stdout)
        run = subprocess.run(cli + ["delete", job["id"]], capture_output=True, text=True, timeout=60)
        self.assertEqual(run.returncode, 0, run.stderr)
        run = subprocess.run(cli + ["get", job["id"]], capture_output=True, text=True, timeout=60)
        self.assertEqual(run.returncode, 2)
        run = subprocess.run(cli + ["get", "jmissing"], capture_output=True, text=True, timeout=60)
        self.assertEqual(run.returncode, 2)
        self.assertIn("NOT_FOUND", run.stderr)


class GrpcWatcherBoundsTest(unittest.TestCase):
    """#14 item 13: WatchJob streams hold a synchronous-server thread each; a watcher that stops
    reading is cancelled after --http-send-timeout-s, and one address holds at most
    --max-connections-per-client of them."""

    def setUp(self):
        self.server = OrbitlabServer("--workers", "1", "--http-send-timeout-s", "2",
                                     "--max-connections-per-client", "4").start()
        self.addCleanup(self.server.cleanup)
        spec = example("orbit-leo-j2-1day")
        spec.update(name="watched", duration_s=20 * 86400, sample_interval_s=10)  # 172 801 samples
        spec["orbit"]["step_s"] = 0.05  # a minute of work: running all the test long
        self.job = self.server.submit(spec)["id"]
        self.server.wait(self.job, states=("RUNNING",))
        # No BDP probing: the flow-control window stays small, so a reader that stops stops the
        # server's Write soon.
        self.channel = grpc.insecure_channel(self.server.grpc_target, options=[("grpc.http2.bdp_probe", 0)])
        self.addCleanup(self.channel.close)
        self.stub = pb_grpc.JobServiceStub(self.channel)

    def tearDown(self):
        self.server.request("POST", f"/v1/jobs/{self.job}:cancel")

    def test_a_watcher_that_stops_reading_is_cancelled(self):
        stalled = self.stub.WatchJob(pb.WatchJobRequest(id=self.job))
        next(stalled)  # the stream is open; from now on nothing is read
        deadline = time.monotonic() + 60
        while "read nothing for" not in self.server.log() and time.monotonic() < deadline:
            time.sleep(0.1)
        self.assertIn("read nothing for 2000 ms: cancelled", self.server.log())
        with self.assertRaises(grpc.RpcError) as ended:
            for _ in stalled:  # what was in flight, then the end
                pass
        self.assertEqual(ended.exception.code(), grpc.StatusCode.CANCELLED)
        self.assertEqual(self.server.request("GET", f"/v1/jobs/{self.job}")[2]["state"], "JOB_STATE_RUNNING")

    def test_one_address_holds_at_most_its_cap_of_watchers(self):
        open_streams = [self.stub.WatchJob(pb.WatchJobRequest(id=self.job)) for _ in range(4)]
        for stream in open_streams:
            next(stream)
        refused = self.stub.WatchJob(pb.WatchJobRequest(id=self.job))
        with self.assertRaises(grpc.RpcError) as caught:
            next(refused)
        self.assertEqual(caught.exception.code(), grpc.StatusCode.RESOURCE_EXHAUSTED)
        self.assertIn("--max-connections-per-client", caught.exception.details())
        open_streams[0].cancel()
        deadline = time.monotonic() + 10  # the server notices the cancel and gives the place back
        while True:
            again = self.stub.WatchJob(pb.WatchJobRequest(id=self.job))
            try:
                next(again)
                break
            except grpc.RpcError as e:
                self.assertEqual(e.code(), grpc.StatusCode.RESOURCE_EXHAUSTED)
                self.assertLess(time.monotonic(), deadline, "a cancelled watcher's place was not given back")
                time.sleep(0.05)
        for stream in open_streams[1:] + [again]:
            stream.cancel()


if __name__ == "__main__":
    unittest.main()
