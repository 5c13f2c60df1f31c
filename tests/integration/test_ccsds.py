"""CCSDS exports against a real server on 127.0.0.1 (#18 item 1): every OEM 3.0 and AEM 2.0 the
server writes, in each frame, passes a strict reader written from the standards
(tests/support/ccsds_kvn.py), and its states turn back into the engine's own (the JSON result)
by an independent implementation of the IAU 1976 precession and the IERS frame bias here: within
1 mm and 1e-9 in the rotation (both are printed to far better). The reader refuses what the
standards forbid, so passing it means something."""

import json
import sys
import unittest
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from ccsds_kvn import KvnError, read_aem, read_oem  # noqa: E402
from orbitlab_server import OrbitlabServer, example  # noqa: E402

ARCSEC = np.pi / 180 / 3600
# The presets' epoch 2007-09-21T09:10:34 UTC; TAI - UTC was 33 s then, TT = TAI + 32.184 s.
EPOCH_JD_TT = 2454364.882337963 + (33 + 32.184) / 86400


def rot(axis, angle):
    c, s = np.cos(angle), np.sin(angle)
    if axis == 1:
        return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])
    if axis == 2:
        return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
    return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])


def eme2000_to_mod(jd_tt):
    t = (jd_tt - 2451545.0) / 36525
    zeta = (2306.2181 * t + 0.30188 * t ** 2 + 0.017998 * t ** 3) * ARCSEC
    z = (2306.2181 * t + 1.09468 * t ** 2 + 0.018203 * t ** 3) * ARCSEC
    theta = (2004.3109 * t - 0.42665 * t ** 2 - 0.041833 * t ** 3) * ARCSEC
    return rot(3, -z) @ rot(2, theta) @ rot(3, -zeta)


def gcrf_to_eme2000():
    mas = ARCSEC / 1000
    return rot(1, 6.8192 * mas) @ rot(2, -16.617 * mas) @ rot(3, -14.6 * mas)


TO_MOD = {"MOD": np.eye(3), "EME2000": eme2000_to_mod(EPOCH_JD_TT),
          "GCRF": eme2000_to_mod(EPOCH_JD_TT) @ gcrf_to_eme2000()}


def rotation_of(q):  # Hamilton, scalar last: R carries body components into the frame's
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


class CcsdsExportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = OrbitlabServer("--workers", "2").start()
        orbit = example("orbit-leo-j2-1day")
        orbit.update(duration_s=7200, sample_interval_s=60, object_id="1998-067A")
        attitude = example("s0-law17-140day")
        attitude.update(duration_s=3600, sample_interval_s=60)
        cls.orbit = cls.server.submit(orbit)
        cls.attitude = cls.server.submit(attitude)
        for job in (cls.orbit, cls.attitude):
            done = cls.server.wait(job["id"])
            assert done["state"] == "JOB_STATE_SUCCEEDED", done
        cls.orbit_result = cls.server.request("GET", f"/v1/jobs/{cls.orbit['id']}/result")[2]
        cls.attitude_result = cls.server.request("GET", f"/v1/jobs/{cls.attitude['id']}/result")[2]

    @classmethod
    def tearDownClass(cls):
        cls.server.cleanup()

    def export(self, job, fmt, frame=None):
        query = f"format={fmt}" + (f"&frame={frame}" if frame else "")
        status, headers, body = self.server.request("GET", f"/v1/jobs/{job['id']}/result?{query}", raw=True)
        self.assertEqual(status, 200, body)
        return body.decode()

    def columns(self, result, names):
        index = [[c["name"] for c in result["columns"]].index(n) for n in names]
        return np.array([[s["values"][k] for k in index] for s in result["samples"]])

    def test_oem_in_every_frame_reads_strictly_and_turns_back_into_the_engine_state(self):
        engine = self.columns(self.orbit_result, ["x", "y", "z", "vx", "vy", "vz"])
        for frame in ("EME2000", "GCRF", "MOD"):
            with self.subTest(frame=frame):
                oem = read_oem(self.export(self.orbit, "oem", frame), allow_mod=frame == "MOD")
                (segment,) = oem["segments"]
                self.assertEqual(segment.metadata["REF_FRAME"], frame)
                self.assertEqual(segment.metadata["OBJECT_ID"], "1998-067A")
                self.assertEqual(segment.metadata["OBJECT_NAME"], "orbit-leo-j2-1day")
                self.assertEqual(segment.metadata["CENTER_NAME"], "EARTH")
                self.assertEqual(segment.metadata["INTERPOLATION"], "HERMITE")
                self.assertTrue(any("RK4 at 10 s" in c for c in oem["comments"]), oem["comments"])
                data = np.array([values for _, values in segment.data])
                self.assertEqual(data.shape, engine.shape)
                back = np.hstack([data[:, :3] @ TO_MOD[frame].T, data[:, 3:] @ TO_MOD[frame].T])
                self.assertLess(np.abs(back[:, :3] - engine[:, :3]).max(), 1e-6)  # km: 1 mm
                self.assertLess(np.abs(back[:, 3:] - engine[:, 3:]).max(), 1e-9)  # km/s: 1 um/s
                if frame != "MOD":  # a 2007 epoch: ~0.1 deg of precession, kilometres at LEO
                    self.assertGreater(np.abs(data[:, :3] - engine[:, :3]).max(), 1)
        self.assertEqual(self.export(self.orbit, "oem").split("\n")[4:], self.export(self.orbit, "oem", "EME2000").split("\n")[4:])

    def test_aem_in_every_frame_reads_strictly_and_turns_back_into_the_engine_attitude(self):
        engine = self.columns(self.attitude_result, ["q1", "q2", "q3", "q4"])
        for frame in ("EME2000", "GCRF", "MOD"):
            with self.subTest(frame=frame):
                aem = read_aem(self.export(self.attitude, "aem", frame), allow_mod=frame == "MOD")
                (segment,) = aem["segments"]
                self.assertEqual(segment.metadata["REF_FRAME_A"], frame)
                self.assertEqual(segment.metadata["REF_FRAME_B"], "SC_BODY_1")
                self.assertEqual(segment.metadata["OBJECT_ID"], self.attitude["id"])  # no object_id given
                self.assertTrue(any("scalar last" in c for c in segment.comments), segment.comments)
                self.assertTrue(any("x1 points to nadir" in c for c in segment.comments), segment.comments)
                self.assertEqual(len(segment.data), len(engine))
                for (_, q), q_engine in zip(segment.data, engine):
                    r_mod = TO_MOD[frame] @ rotation_of(q)
                    self.assertLess(np.abs(r_mod - rotation_of(q_engine)).max(), 1e-9)

    def test_czml_positions_are_gcrf_metres_and_the_attitude_has_its_orientation(self):
        for job, result in ((self.orbit, self.orbit_result), (self.attitude, self.attitude_result)):
            with self.subTest(kind=job["spec"].keys() & {"orbit", "attitude"}):
                czml = json.loads(self.export(job, "czml"))
                self.assertEqual([p["id"] for p in czml], ["document", job["id"]])
                self.assertEqual(czml[0]["version"], "1.0")
                start, stop = czml[0]["clock"]["interval"].split("/")
                self.assertEqual(start, "2007-09-21T09:10:34.000Z")
                craft = czml[1]
                self.assertEqual(craft["availability"], czml[0]["clock"]["interval"])
                self.assertEqual(craft["position"]["referenceFrame"], "INERTIAL")
                samples = np.array(craft["position"]["cartesian"]).reshape(-1, 4)
                engine = self.columns(result, ["x", "y", "z"])
                back = samples[:, 1:] / 1e3 @ TO_MOD["GCRF"].T
                self.assertLess(np.abs(back - engine).max(), 1e-6)  # km: 1 mm
                self.assertEqual(list(samples[:, 0]), [s["t_s"] for s in result["samples"]])
                if "attitude" in job["spec"]:
                    q = np.array(craft["orientation"]["unitQuaternion"]).reshape(-1, 5)[:, 1:]
                    self.assertLess(np.abs(np.linalg.norm(q, axis=1) - 1).max(), 1e-9)
                    self.assertTrue((np.sum(q[1:] * q[:-1], axis=1) > 0).all())  # continuous sign
                else:
                    self.assertNotIn("orientation", craft)

    def test_the_reader_refuses_what_the_standards_forbid(self):
        oem = self.export(self.orbit, "oem")
        aem = self.export(self.attitude, "aem")
        read_oem(oem)
        read_aem(aem)
        broken = {
            "OEM 2.0": (read_oem, oem.replace("CCSDS_OEM_VERS = 3.0", "CCSDS_OEM_VERS = 2.0")),
            "comment inside the metadata": (read_oem, oem.replace("REF_FRAME = EME2000", "REF_FRAME = EME2000\nCOMMENT late")),
            "keywords out of order": (read_oem, oem.replace("CENTER_NAME = EARTH\nREF_FRAME = EME2000", "REF_FRAME = EME2000\nCENTER_NAME = EARTH")),
            "MOD is no SANA frame": (read_oem, self.export(self.orbit, "oem", "MOD")),
            "comment among the data": (read_oem, oem.rstrip("\n") + "\nCOMMENT trailing\n"),
            "AEM 1.0 keyword": (read_aem, aem.replace("REF_FRAME_B = SC_BODY_1", "REF_FRAME_B = SC_BODY_1\nATTITUDE_DIR = A2B")),
            "comment between META_STOP and DATA_START": (read_aem, aem.replace("DATA_START", "COMMENT here\nDATA_START")),
        }
        lines = aem.split("\n")
        first = lines.index("DATA_START") + 1
        lines[first] = lines[first].split()[0] + " 1 1 0 0"
        broken["not a unit quaternion"] = (read_aem, "\n".join(lines))
        for what, (reader, text) in broken.items():
            with self.subTest(what):
                with self.assertRaises(KvnError):
                    reader(text)

    def test_bad_frame_and_object_id_are_field_errors(self):
        status, _, body = self.server.request("GET", f"/v1/jobs/{self.orbit['id']}/result?format=oem&frame=ITRF")
        self.assertEqual(status, 400)
        self.assertEqual(body["error"]["fields"][0]["path"], "frame")
        status, _, body = self.server.request("GET", f"/v1/jobs/{self.orbit['id']}/result?format=csv&frame=GCRF")
        self.assertEqual(status, 400)
        spec = example("orbit-leo-j2-1day")
        spec["object_id"] = "1998-067A\nREF_FRAME = ITRF"
        status, _, body = self.server.request("POST", "/v1/jobs", spec)
        self.assertEqual(status, 400)
        self.assertIn("object_id", [f["path"] for f in body["error"]["fields"]])


if __name__ == "__main__":
    unittest.main()
