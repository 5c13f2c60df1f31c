"""What the studies of clients/studies share: a server on loopback (or a running one), every
variant submitted at once and followed to its end, each judged on the printed cells of its
table, and the tables written as CSV."""

from __future__ import annotations

import argparse
import copy
import csv
import itertools
import json
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(REPO / "clients" / "python"), str(REPO / "build" / "python")]
from orbitlab_client import JobState, OrbitlabClient  # noqa: E402

EXAMPLES = REPO / "clients" / "examples"
WITHIN = 0.10  # issue 20's target: every cell within 10 %


def study_arguments(doc: str, out: str, smoke: str) -> argparse.Namespace:
    """Every study's command line: --target (a running server) or --server (a binary started
    on loopback), --out (the CSVs' directory, by default docs/data/<out>), --smoke."""
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--target", help="host:port of a running server's gRPC")
    parser.add_argument("--server", default=str(REPO / "build" / "orbitlab-server"), help="binary to start on loopback")
    parser.add_argument("--out", default=str(REPO / "docs" / "data" / out))
    parser.add_argument("--smoke", action="store_true", help=smoke)
    return parser.parse_args()


def preset(name: str) -> dict:
    """A preset of clients/examples as a spec to vary (its description dropped)."""
    spec = json.loads((EXAMPLES / f"{name}.json").read_text())
    spec.pop("description", None)
    return spec


@contextmanager
def study_client(target: str | None, binary: str, workers: int = 2):
    """A client of `target`, or of a server started here on 127.0.0.1 with its own data."""
    process = None
    if not target:
        data = Path(tempfile.mkdtemp(prefix="orbitlab-study-"))
        process = subprocess.Popen([binary, "--http-listen", "127.0.0.1:0", "--grpc-listen", "127.0.0.1:0",
                                    "--data-dir", str(data), "--workers", str(workers)],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        ports = data / "ports.json"
        deadline = time.monotonic() + 30
        while not ports.exists():
            if process.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("the server did not start")
            time.sleep(0.05)
        target = f"127.0.0.1:{json.loads(ports.read_text())['grpc']}"
    try:
        with OrbitlabClient(target, timeout_s=120) as client:
            yield client
    finally:
        if process:
            process.terminate()
            process.wait(timeout=30)


def run_all(client: OrbitlabClient, specs: list[dict]) -> list[dict]:
    """Submits every spec, waits for each; returns each summary as name -> value."""
    jobs = [client.submit(spec).id for spec in specs]
    summaries = []
    for k, job_id in enumerate(jobs):
        final = client.wait(job_id)
        if final.state != JobState.SUCCEEDED:
            raise RuntimeError(f"{specs[k]['name']}: {final.state} {final.error}")
        summaries.append({name: value for name, (value, _) in client.result(job_id).summary_dict().items()})
        print(f"  {k + 1}/{len(jobs)} {specs[k]['name']}", file=sys.stderr)
    return summaries


def choice_grid(choices: dict[str, dict], keep: dict[str, int] | None = None) -> list[dict]:
    """Every combination of the choices (name -> {label: value}) as name -> label, in order;
    `keep` cuts the named choices to their first labels (a quick check)."""
    labels = [list(options)[:(keep or {}).get(name, len(options))] for name, options in choices.items()]
    return [dict(zip(choices, combination)) for combination in itertools.product(*labels)]


def run_grid(client: OrbitlabClient, title: str, grid: list[dict], spec_of) -> list[dict]:
    """One job per combination (spec_of(combination, job name)); each job's summary."""
    print(f"{title}: {len(grid)} campaigns", file=sys.stderr)
    return run_all(client, [spec_of(c, f"s1-study {title} {'/'.join(c.values())}") for c in grid])


def grid_study(doc: str, out: str, smoke: str, title: str, choices: dict[str, dict], smoke_keep: dict[str, int],
               spec_of, cells_of, printed: dict, csv_name: str) -> int:
    """A whole study of one table: its command line, a job per combination of the choices (all
    of them, or `smoke_keep`'s first labels with --smoke), each judged, the CSV and the verdict."""
    args = study_arguments(doc, out, smoke)
    grid = choice_grid(choices, smoke_keep if args.smoke else None)
    with study_client(args.target, args.server) as client:
        summaries = run_grid(client, title, grid, spec_of)
    rows = [variant_row(choice, cells_of(summary), printed) for choice, summary in zip(grid, summaries)]
    report(Path(args.out) / csv_name, title, rows, printed)
    return 0


def judged(values: dict, printed: dict) -> dict:
    """Per printed cell |orbitlab - printed| / |printed|; how many are within 10 %, the median
    (how far the variant is as a whole) and the largest."""
    differences = {k: abs(values[k] - p) / abs(p) for k, p in printed.items()}
    ordered = sorted(differences.values())
    middle = len(ordered) // 2
    median = ordered[middle] if len(ordered) % 2 else 0.5 * (ordered[middle - 1] + ordered[middle])
    return {"differences": differences, "within": sum(d <= WITHIN for d in differences.values()),
            "median": median, "largest": ordered[-1]}


def best(rows: list[dict]) -> dict:
    """The variant with the most cells within 10 %, then the smallest largest difference."""
    return max(rows, key=lambda r: (r["judged"]["within"], -r["judged"]["largest"]))


def write_table(path: Path, choices: list[str], rows: list[dict], printed: dict) -> None:
    """One row per variant (its choices, every cell, what else it measured, its differences, the
    verdict); the printed values first."""
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = list(printed)
    context = [k for k in rows[0]["values"] if k not in printed]  # not printed: for the reader
    with path.open("w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["variant", *choices, *keys, *context, *[f"rel_diff_{k}" for k in keys], "cells_within_10pct",
                      "median_rel_diff", "largest_rel_diff"])
        out.writerow(["printed", *[""] * len(choices), *[printed[k] for k in keys], *[""] * len(context), *[""] * len(keys),
                      "", "", ""])
        for r in rows:
            out.writerow([r["variant"], *[r["choices"][c] for c in choices], *[repr(r["values"][k]) for k in keys + context],
                          *[f"{r['judged']['differences'][k]:.4g}" for k in keys], r["judged"]["within"],
                          f"{r['judged']['median']:.4g}", f"{r['judged']['largest']:.4g}"])


def print_verdict(title: str, rows: list[dict], printed: dict, reference: dict) -> None:
    """The docs' table: each cell printed, by the reference variant and by the best one."""
    top = best(rows)
    print(f"\n{title}: best variant {top['variant']} ({top['judged']['within']} of {len(printed)} cells within 10 %, "
          f"median difference {top['judged']['median']:.2g}; reference {reference['judged']['within']}, "
          f"median {reference['judged']['median']:.2g})")
    print(f"| cell | paper | reference: {reference['variant']} | best variant |")
    print("|---|---|---|---|")
    for k, p in printed.items():
        print(f"| {k} | {p:g} | {reference['values'][k]:.4g} | {top['values'][k]:.4g} |")


def variant_row(choices: dict, values: dict, printed: dict) -> dict:
    """A variant as the tables hold it: named by its choices joined with "/", judged."""
    return {"variant": "/".join(str(v) for v in choices.values()), "choices": choices, "values": values,
            "judged": judged(values, printed)}


def report(path: Path, title: str, rows: list[dict], printed: dict) -> None:
    """Writes the variants' CSV (columns: the first row's choices) and prints the verdict, the
    first row (the preset's own choices) as the reference."""
    write_table(path, list(rows[0]["choices"]), rows, printed)
    print_verdict(title, rows, printed, rows[0])


def campaign_variant(base: dict, name: str, **maintenance) -> tuple[dict, dict]:
    """A copy of an impulse-maintenance preset named `name` with these campaign-wide maintenance
    settings (match_field_energy=True, ...); returns it and its campaign, to vary the cases."""
    return _variant(base, name, "impulse_maintenance", "maintenance", maintenance)


def control_variant(base: dict, name: str, **control) -> tuple[dict, dict]:
    """The same for a continuous-control preset and its campaign-wide control settings."""
    return _variant(base, name, "continuous_control", "control", control)


def _variant(base: dict, name: str, mode: str, key: str, settings: dict) -> tuple[dict, dict]:
    spec = copy.deepcopy(base)
    spec["name"] = name
    campaign = spec["inspection"][mode]
    campaign[key].update(settings)
    return spec, campaign
