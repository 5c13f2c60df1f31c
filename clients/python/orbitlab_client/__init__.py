"""Python client of orbitlab over gRPC.

The protobuf/gRPC stubs are generated from proto/ at build time into build/python
(see clients/CMakeLists.txt); put that directory and clients/python on PYTHONPATH, or use the
clients/orbitlab wrapper, which does it for you. Runs on Debian's /usr/bin/python3 with
python3-grpcio and python3-protobuf.
"""

from orbitlab_client.client import OrbitlabClient, OrbitlabError, TERMINAL_STATES

__all__ = ["OrbitlabClient", "OrbitlabError", "TERMINAL_STATES"]
