"""Builds the wheel's gRPC stubs: the system protoc with grpc's grpc_python_plugin, as the CMake
build does (clients/CMakeLists.txt). Debian's python3-grpc-tools bundles a protoc that refuses
proto3 `optional`. The proto directory is ORBITLAB_PROTO_DIR, else the repository's proto/."""

import os
import shutil
import subprocess
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
PROTOS = ["orbitlab/v1/orbitlab.proto"]


class BuildPyWithStubs(build_py):
    def run(self):
        super().run()
        proto_dir = Path(os.environ.get("ORBITLAB_PROTO_DIR", HERE.parent.parent / "proto"))
        protoc = shutil.which("protoc")
        plugin = shutil.which("grpc_python_plugin")
        if not (proto_dir / PROTOS[0]).is_file():
            raise SystemExit(f"orbitlab-client: no {PROTOS[0]} under {proto_dir} (set ORBITLAB_PROTO_DIR)")
        if not protoc or not plugin:
            raise SystemExit("orbitlab-client: the build needs protoc and grpc_python_plugin "
                             "(Debian: protobuf-compiler, protobuf-compiler-grpc)")
        out = Path(self.build_lib)
        subprocess.run([protoc, f"-I{proto_dir}", f"--plugin=protoc-gen-grpc_python={plugin}",
                        f"--python_out={out}", f"--grpc_python_out={out}", *PROTOS], check=True)
        for package in ("orbitlab", "orbitlab/v1"):
            (out / package / "__init__.py").touch()


setup(cmdclass={"build_py": BuildPyWithStubs})
