"""Python client of orbitlab over gRPC.

Installed as a package (`pip install --no-build-isolation ./clients/python`, clients/python/
README.md), its build generates the protobuf/gRPC stubs (package orbitlab.v1). From the source
tree, the CMake build generates them into build/python: put that directory and clients/python on
PYTHONPATH, or use the clients/orbitlab wrapper. Runs on Debian's /usr/bin/python3 with
python3-grpcio, python3-protobuf and python3-numpy (python3-pandas for Result.to_pandas).
"""

from orbitlab_client.client import (Job, JobState, OrbitlabClient, OrbitlabError, Result, SpecError,
                                    TERMINAL_STATES, state_name, to_dict)

__all__ = ["Job", "JobState", "OrbitlabClient", "OrbitlabError", "Result", "SpecError", "TERMINAL_STATES",
           "state_name", "to_dict"]
