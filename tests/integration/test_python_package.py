"""The Python client as a package (#18 item 4): `pip install --no-build-isolation
./clients/python` into a venv made with --system-site-packages, offline (--no-index), builds the
stubs into the wheel; the installed client (no build tree on its path) then runs a preset on a
real server, prints states by name, gives the result as numpy arrays (and pandas when Debian's
python3-pandas is there) with units, and the `orbitlab` command works."""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import REPO, OrbitlabServer  # noqa: E402

# What the installed package is asked to do, run by the venv's python with a clean path.
PROBE = textwrap.dedent("""
    import json, sys
    import orbitlab_client, orbitlab.v1.orbitlab_pb2 as pb
    from orbitlab_client import OrbitlabClient, JobState, state_name
    out = {"client_file": orbitlab_client.__file__, "stubs_file": pb.__file__}
    with OrbitlabClient(sys.argv[1]) as client:
        job = client.submit(client.preset("orbit-leo-two-body-1orbit").spec)
        final = client.wait(job.id)
        out["state_str"] = str(final.state)
        out["state_is_pb"] = final.state == pb.JOB_STATE_SUCCEEDED and final.state is JobState.SUCCEEDED
        out["state_name"] = state_name(final.state)
        result = client.result(job.id)
        t, values, columns = result.to_numpy()
        out["shape"] = list(values.shape)
        out["t_last"] = float(t[-1])
        out["columns"] = columns
        out["x0_km"] = float(values[0, [n for n, _ in columns].index("x")])
        out["samples"] = len(result.samples)
        try:
            frame = result.to_pandas()
            out["pandas"] = {"columns": list(frame.columns)[:3], "index": frame.index.name, "rows": len(frame)}
        except ImportError as error:
            out["pandas"] = str(error)
    print(json.dumps(out))
""")


class PythonPackageTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = Path(tempfile.mkdtemp(prefix="orbitlab-pip-"))
        cls.venv = cls.work / "venv"
        subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", str(cls.venv)],
                       check=True, capture_output=True, timeout=120)
        # A copy of the client's tree, so that the build's files do not land in the repository.
        source = cls.work / "src"
        shutil.copytree(REPO / "clients" / "python", source / "clients" / "python",
                        ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
        env = dict(os.environ, ORBITLAB_PROTO_DIR=str(REPO / "proto"), PIP_NO_INDEX="1",
                   PIP_DISABLE_PIP_VERSION_CHECK="1")
        env.pop("PYTHONPATH", None)
        cls.install = subprocess.run(
            [str(cls.venv / "bin" / "pip"), "install", "--no-build-isolation", str(source / "clients" / "python")],
            capture_output=True, text=True, timeout=300, env=env)
        cls.clean_env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        cls.server = OrbitlabServer("--workers", "1").start()

    @classmethod
    def tearDownClass(cls):
        cls.server.cleanup()
        shutil.rmtree(cls.work, ignore_errors=True)

    def test_pip_installs_the_client_with_its_stubs_offline(self):
        self.assertEqual(self.install.returncode, 0, self.install.stdout + self.install.stderr)
        run = subprocess.run([str(self.venv / "bin" / "python"), "-c", PROBE, self.server.grpc_target],
                             capture_output=True, text=True, timeout=120, env=self.clean_env, cwd=self.work)
        self.assertEqual(run.returncode, 0, run.stderr)
        out = json.loads(run.stdout)
        # Both the client and the generated stubs come from the venv, not the source or build tree.
        self.assertIn(str(self.venv), out["client_file"])
        self.assertIn(str(self.venv), out["stubs_file"])
        self.assertEqual(out["state_str"], "SUCCEEDED")
        self.assertTrue(out["state_is_pb"])
        self.assertEqual(out["state_name"], "SUCCEEDED")
        columns = dict(map(tuple, out["columns"]))
        self.assertEqual((columns["x"], columns["vx"]), ("km", "km/s"))
        self.assertEqual(out["shape"], [out["samples"], len(out["columns"])])
        self.assertGreater(out["samples"], 10)
        self.assertGreater(out["t_last"], 5000)  # one revolution, s
        self.assertGreater(abs(out["x0_km"]), 100)
        if isinstance(out["pandas"], dict):
            self.assertEqual(out["pandas"]["index"], "t [s]")
            self.assertEqual(out["pandas"]["rows"], out["samples"])
        else:
            self.assertIn("python3-pandas", out["pandas"])

    def test_the_orbitlab_command_is_installed(self):
        self.assertEqual(self.install.returncode, 0, self.install.stderr)
        run = subprocess.run([str(self.venv / "bin" / "orbitlab"), "--server", self.server.grpc_target, "list"],
                             capture_output=True, text=True, timeout=60, env=self.clean_env, cwd=self.work)
        self.assertEqual(run.returncode, 0, run.stderr)


if __name__ == "__main__":
    unittest.main()
