"""The API described to other tools, against a real server on 127.0.0.1 (#18 item 3): gRPC
server reflection, read by a client built from Debian's grpc-proto reflection.proto (grpcurl
and grpc_cli are not in Debian 12), and CORS over the real HTTP front: the preflight of an
allowed origin answered with what a page may send, another origin refused."""

import atexit
import http.client
import shutil
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import grpc
from google.protobuf import descriptor_pb2

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import OrbitlabServer  # noqa: E402

# The reflection client from Debian's grpc-proto (deploy/bootstrap.sh --tests installs it),
# generated here by the system protoc with flat module names: a generated package "grpc" would
# hide grpcio's, and generating at test time does not depend on when the build was configured.
REFLECTION_PROTO = Path("/usr/share/grpc-proto/grpc/reflection/v1alpha/reflection.proto")
if not REFLECTION_PROTO.exists():
    raise SystemExit(f"{REFLECTION_PROTO} is missing: install grpc-proto (deploy/bootstrap.sh --tests)")
STUBS = tempfile.mkdtemp(prefix="orbitlab-reflection-")
atexit.register(shutil.rmtree, STUBS, True)
subprocess.run(["protoc", f"-I{REFLECTION_PROTO.parent}", f"--plugin=protoc-gen-grpc_python={shutil.which('grpc_python_plugin')}",
                f"--python_out={STUBS}", f"--grpc_python_out={STUBS}", REFLECTION_PROTO.name], check=True)
sys.path.insert(0, STUBS)
import reflection_pb2  # noqa: E402
import reflection_pb2_grpc  # noqa: E402

ORIGIN = "http://notebook.example:8888"


class ApiDescriptionTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = OrbitlabServer("--workers", "1", "--cors-origin", ORIGIN).start()

    @classmethod
    def tearDownClass(cls):
        cls.server.cleanup()

    def reflect(self, request):
        with grpc.insecure_channel(self.server.grpc_target) as channel:
            stub = reflection_pb2_grpc.ServerReflectionStub(channel)
            (response,) = list(stub.ServerReflectionInfo(iter([request]), timeout=30))
            return response

    def test_reflection_lists_the_service_and_serves_its_proto(self):
        services = self.reflect(reflection_pb2.ServerReflectionRequest(list_services=""))
        names = {s.name for s in services.list_services_response.service}
        self.assertIn("orbitlab.v1.JobService", names)
        self.assertIn("grpc.health.v1.Health", names)
        found = self.reflect(reflection_pb2.ServerReflectionRequest(file_containing_symbol="orbitlab.v1.JobService"))
        files = [descriptor_pb2.FileDescriptorProto.FromString(b)
                 for b in found.file_descriptor_response.file_descriptor_proto]
        service = next(s for f in files for s in f.service if s.name == "JobService")
        methods = {m.name for m in service.method}
        self.assertLessEqual({"SubmitJob", "GetJob", "ListJobs", "CancelJob", "WatchJob", "GetResult", "ExportResult",
                              "ListPresets"}, methods)
        messages = {m.name for f in files for m in f.message_type}
        self.assertIn("ExportResultRequest", messages)
        missing = self.reflect(reflection_pb2.ServerReflectionRequest(file_containing_symbol="orbitlab.v1.NoSuchThing"))
        self.assertEqual(missing.error_response.error_code, grpc.StatusCode.NOT_FOUND.value[0])

    def options(self, origin):
        connection = http.client.HTTPConnection("127.0.0.1", self.server.http_port, timeout=30)
        connection.request("OPTIONS", "/v1/jobs", headers={
            "Origin": origin, "Access-Control-Request-Method": "POST",
            "Access-Control-Request-Headers": "content-type, authorization"})
        response = connection.getresponse()
        response.read()
        connection.close()
        return response

    def test_cors_preflight_of_the_allowed_origin_and_refusal_of_another(self):
        allowed = self.options(ORIGIN)
        self.assertEqual(allowed.status, 204)
        self.assertEqual(allowed.getheader("Access-Control-Allow-Origin"), ORIGIN)
        self.assertIn("POST", allowed.getheader("Access-Control-Allow-Methods"))
        self.assertIn("Authorization", allowed.getheader("Access-Control-Allow-Headers"))
        self.assertEqual(self.options("http://evil.example").status, 403)
        status, headers, _ = self.server.request("GET", "/v1/presets", headers={"Origin": ORIGIN})
        self.assertEqual(status, 200)
        self.assertEqual(headers["Access-Control-Allow-Origin"], ORIGIN)


if __name__ == "__main__":
    unittest.main()
