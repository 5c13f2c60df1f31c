"""A real PostgreSQL 15 (Debian's `postgresql` package) for the tests: a throw-away cluster in a
temporary directory on a free loopback port, started and stopped by the test itself.

PostgreSQL refuses to run as root, and CI runs as root: its binaries then run as the `postgres`
user the package creates (runuser), in a directory that user owns. pg_ctl stops the server;
a signal sent to runuser would not reach it.

Also a command line for CTest fixtures:
    postgres.py start DIR   (writes DIR/url: postgresql://postgres@127.0.0.1:PORT/postgres)
    postgres.py stop DIR
"""

from __future__ import annotations

import os
import pwd
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BIN = Path("/usr/lib/postgresql/15/bin")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class PostgresServer:
    def __init__(self, directory: Path | None = None):
        self.own_dir = directory is None
        self.dir = Path(directory or tempfile.mkdtemp(prefix="orbitlab-pg-"))
        self.data = self.dir / "data"
        self.port = 0
        self.as_root = os.geteuid() == 0

    # ---- running the server's own binaries ----
    def _run(self, *args: str, check: bool = True) -> subprocess.CompletedProcess:
        command = [str(a) for a in args]
        if self.as_root:
            command = ["runuser", "-u", "postgres", "--"] + command
        return subprocess.run(command, check=check, capture_output=True, text=True)

    def init(self) -> "PostgresServer":
        if self.as_root:
            os.chmod(self.dir, 0o755)
            pg = pwd.getpwnam("postgres")
            os.chown(self.dir, pg.pw_uid, pg.pw_gid)
        self._run(BIN / "initdb", "-D", self.data, "-A", "trust", "-U", "postgres", "--no-sync")
        return self

    def start(self, port: int | None = None, timeout_s: float = 60) -> "PostgresServer":
        if not self.data.exists():
            self.init()
        self.port = port or self.port or _free_port()
        # fsync stays on: the kill -9 tests rely on what PostgreSQL acknowledged being durable.
        options = (f"-p {self.port} -k {self.dir} -c listen_addresses=127.0.0.1 "
                   f"-c max_connections=200 -c shared_buffers=32MB")
        result = self._run(BIN / "pg_ctl", "-D", self.data, "-w", "-t", str(int(timeout_s)),
                           "-l", self.dir / "log", "start", "-o", options, check=False)
        if result.returncode != 0:
            raise RuntimeError(f"PostgreSQL did not start: {result.stdout}{result.stderr}\n{self.log()}")
        return self

    def stop(self, mode: str = "fast") -> None:
        if self.data.exists():
            self._run(BIN / "pg_ctl", "-D", self.data, "-m", mode, "-w", "stop", check=False)

    def log(self) -> str:
        path = self.dir / "log"
        return path.read_text(errors="replace") if path.exists() else ""

    def cleanup(self) -> None:
        self.stop("immediate")
        if self.own_dir:
            shutil.rmtree(self.dir, ignore_errors=True)

    # ---- databases ----
    def url(self, database: str = "postgres") -> str:
        return f"postgresql://postgres@127.0.0.1:{self.port}/{database}"

    def psql(self, sql: str, database: str = "postgres") -> str:
        result = subprocess.run(
            ["psql", "-X", "-q", "-t", "-A", "-v", "ON_ERROR_STOP=1", "-d", self.url(database), "-c", sql],
            check=True, capture_output=True, text=True)
        return result.stdout.strip()

    def require_password(self, user: str, password: str, database: str) -> None:
        """A login role that must give its password (scram-sha-256) for `database`; every other
        role keeps the cluster's trust."""
        self.psql(f"CREATE ROLE {user} LOGIN PASSWORD '{password}'")
        self.psql(f'GRANT ALL ON DATABASE "{database}" TO {user}')
        self.psql(f'ALTER DATABASE "{database}" OWNER TO {user}')
        hba = self.data / "pg_hba.conf"
        hba.write_text(f"host {database} {user} 127.0.0.1/32 scram-sha-256\n" + hba.read_text())
        self._run(BIN / "pg_ctl", "-D", self.data, "reload")
        # The postmaster re-reads pg_hba.conf on SIGHUP, asynchronously: wait until a login
        # without the password is refused.
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            probe = subprocess.run(["psql", "-X", "-w", "-d", f"postgresql://{user}@127.0.0.1:{self.port}/{database}",
                                    "-c", "SELECT 1"], capture_output=True, text=True,
                                   env={k: v for k, v in os.environ.items() if k not in ("PGPASSWORD", "PGPASSFILE")})
            if probe.returncode != 0 and "password" in probe.stderr:
                return
            time.sleep(0.05)
        raise RuntimeError(f"pg_hba.conf change for {user} did not take effect")

    def create_database(self, name: str) -> str:
        self.psql(f'CREATE DATABASE "{name}"')
        return self.url(name)


def main(argv: list[str]) -> int:
    if len(argv) != 3 or argv[1] not in ("start", "stop"):
        print(__doc__)
        return 2
    directory = Path(argv[2])
    if argv[1] == "start":
        if directory.exists():
            PostgresServer(directory).stop("immediate")
            shutil.rmtree(directory, ignore_errors=True)
        directory.mkdir(parents=True)
        server = PostgresServer(directory).start()
        (directory / "url").write_text(server.url())
        print(server.url())
    else:
        PostgresServer(directory).stop("immediate")
        shutil.rmtree(directory, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
