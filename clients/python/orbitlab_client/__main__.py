"""orbitlab command line: submit, watch, get, list, cancel, delete, result, presets (over gRPC), and
upgrade-spec (offline).

    orbitlab submit clients/examples/orbit-leo-j2-1day.json --watch
    orbitlab submit orbit-leo-j2-1day          # a preset name works too
    orbitlab watch JOB_ID
    orbitlab result JOB_ID --format csv -o out.csv
    orbitlab list --kind orbit --name orbit-leo  # filters: kind, name prefix, state
    orbitlab delete JOB_ID                     # a finished job and its result
    orbitlab upgrade-spec old.json > new.json  # an inspection spec of the old flat layout
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from google.protobuf import json_format

from orbitlab_client.client import OrbitlabClient, OrbitlabError, state_name, to_dict
from orbitlab_client.spec_upgrade import SpecUpgradeError, upgrade_spec


def _target(args) -> str:
    if args.server:
        return args.server
    if args.ports_file:
        with open(args.ports_file, encoding="utf-8") as f:
            return f"127.0.0.1:{json.load(f)['grpc']}"
    return os.environ.get("ORBITLAB_GRPC", "127.0.0.1:50051")


def _print(message) -> None:
    print(json.dumps(to_dict(message), indent=2))


def _load_spec(client: OrbitlabClient, source: str):
    if source == "-":
        return json.load(sys.stdin)
    if os.path.exists(source):
        with open(source, encoding="utf-8") as f:
            return json.load(f)
    for preset in client.presets():
        if preset.name == source:
            return preset.spec
    raise SystemExit(f"orbitlab: {source} is neither a file nor a preset name")


def _progress_bar(fraction: float, width: int = 30) -> str:
    filled = int(round(fraction * width))
    return "[" + "#" * filled + "." * (width - filled) + f"] {100 * fraction:5.1f} %"


def _watch(client: OrbitlabClient, job_id: str, quiet: bool = False):
    samples = 0
    interactive = sys.stderr.isatty()

    def on_event(event):
        nonlocal samples
        if event.HasField("samples"):
            samples += len(event.samples.samples)
            return
        if not event.HasField("status"):
            return  # a campaign's unit as it commits: its count comes with the status
        job = event.status
        line = f"{job.id} {state_name(job.state):9s} {_progress_bar(job.progress)} "
        line += f"{job.units_done} of {job.units_total} units" if job.units_total and samples == 0 else f"{samples} samples"
        if not quiet:
            end = "\r" if interactive and job.state not in (3, 4, 5) else "\n"
            print(line, end=end, file=sys.stderr, flush=True)

    final = client.wait(job_id, on_event)
    if not quiet and interactive:
        print(file=sys.stderr)
    return final


def _upgrade_spec(source: str) -> int:
    try:
        if source == "-":
            spec = json.load(sys.stdin)
        else:
            with open(source, encoding="utf-8") as f:
                spec = json.load(f)
        print(json.dumps(upgrade_spec(spec), indent=2, ensure_ascii=False))
    except (OSError, json.JSONDecodeError, SpecUpgradeError) as error:
        print(f"orbitlab: {source}: {error}", file=sys.stderr)
        return 2
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="orbitlab", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--server", help="gRPC address HOST:PORT (default $ORBITLAB_GRPC or "
                        "127.0.0.1:50051)")
    parser.add_argument("--ports-file", help="read the gRPC port from a server's ports.json")
    parser.add_argument("--token-file", help="file holding the access token (default $ORBITLAB_TOKEN)")
    parser.add_argument("--tls-ca", help="PEM root certificate of a TLS server")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("submit", help="submit a job spec (file, '-' for stdin, or preset name)")
    p.add_argument("spec")
    p.add_argument("--watch", action="store_true", help="follow the job until it finishes")
    p = sub.add_parser("watch", help="follow a job with a progress bar until it finishes")
    p.add_argument("id")
    p = sub.add_parser("get", help="print a job")
    p.add_argument("id")
    p = sub.add_parser("list", help="list jobs, newest first")
    p.add_argument("--state", help="QUEUED, RUNNING, SUCCEEDED, FAILED or CANCELLED")
    p.add_argument("--page-size", type=int, default=50)
    p.add_argument("--page-token", default="")
    p.add_argument("--kind", default="", help="orbit, attitude, attitude_analysis or inspection")
    p.add_argument("--name", default="", help="only names beginning with this (case matters)")
    p = sub.add_parser("cancel", help="cancel a queued or running job")
    p.add_argument("id")
    p = sub.add_parser("delete", help="delete a finished job and its result")
    p.add_argument("id")
    p = sub.add_parser("result", help="fetch a finished job's result")
    p.add_argument("id")
    p.add_argument("--format", choices=["json", "csv", "summary_csv", "oem", "aem", "czml", "protobuf"], default="json",
                   help="oem = CCSDS orbit ephemeris message (orbit jobs), "
                        "aem = CCSDS attitude ephemeris message (full-model attitude jobs), "
                        "czml = CesiumJS scene (both)")
    p.add_argument("--frame", choices=["EME2000", "GCRF", "MOD"], default="EME2000",
                   help="inertial frame of the oem/aem files (MOD: the engine's own, mean of the job's epoch)")
    p.add_argument("-o", "--output", help="write to a file instead of stdout")
    sub.add_parser("presets", help="list the server's presets")
    sub.add_parser("health", help="standard gRPC health check")
    p = sub.add_parser("upgrade-spec", help="rewrite a spec file of the old inspection layout "
                       "(README, API changelog); no server needed")
    p.add_argument("spec", help="file, or '-' for stdin")
    args = parser.parse_args(argv)

    if args.command == "upgrade-spec":
        return _upgrade_spec(args.spec)

    token = os.environ.get("ORBITLAB_TOKEN")
    if args.token_file:
        with open(args.token_file, encoding="utf-8") as f:
            token = f.read().strip()
    tls_ca = None
    if args.tls_ca:
        with open(args.tls_ca, "rb") as f:
            tls_ca = f.read()
    with OrbitlabClient(_target(args), token=token, tls_ca=tls_ca) as client:
        try:
            if args.command == "submit":
                job = client.submit(_load_spec(client, args.spec))
                if args.watch:
                    job = _watch(client, job.id)
                _print(job)
                return 0 if not args.watch or state_name(job.state) == "SUCCEEDED" else 1
            if args.command == "watch":
                job = _watch(client, args.id)
                _print(job)
                return 0 if state_name(job.state) == "SUCCEEDED" else 1
            if args.command == "get":
                _print(client.get(args.id))
            elif args.command == "list":
                page = client.list(args.state, args.page_size, args.page_token, args.kind, args.name)
                for job in page.jobs:
                    print(f"{job.id}  {state_name(job.state):9s}  {job.kind:8s}  "
                          f"{100 * job.progress:5.1f} %  {job.spec.name}")
                if page.next_page_token:
                    print(f"(more: --page-token {page.next_page_token})", file=sys.stderr)
            elif args.command == "cancel":
                _print(client.cancel(args.id))
            elif args.command == "delete":
                client.delete(args.id)
                print(f"deleted {args.id}", file=sys.stderr)
            elif args.command == "result":
                if args.format in ("csv", "summary_csv", "oem", "aem", "czml"):
                    data = client.export(args.id, args.format, args.frame)
                else:
                    result = client.result(args.id)
                if args.format == "protobuf":
                    data = result.SerializeToString()
                elif args.format == "json":
                    data = json_format.MessageToJson(
                        result, preserving_proto_field_name=True,
                        including_default_value_fields=True).encode() + b"\n"
                if args.output:
                    with open(args.output, "wb") as f:
                        f.write(data)
                else:
                    sys.stdout.buffer.write(data)
            elif args.command == "presets":
                for preset in client.presets():
                    print(f"{preset.name}\n    {preset.description}")
            elif args.command == "health":
                status = client.health()
                print(status)
                return 0 if status == "SERVING" else 1
        except OrbitlabError as error:
            print(f"orbitlab: {error}", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
