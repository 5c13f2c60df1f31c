"""Makes a store's results look as they were stored before results said their structure
(Column/Metric group, quantity, series, index): those fields cleared in every result header.
For the test that the dashboard still renders such results. Usage: strip_result_structure.py DB
(PYTHONPATH must hold the generated orbitlab.v1 stubs, e.g. build/python)."""

import sqlite3
import sys

from orbitlab.v1 import orbitlab_pb2 as pb


def main(path: str) -> int:
    db = sqlite3.connect(path)
    rows = db.execute("SELECT job_id, result FROM results").fetchall()
    for job_id, blob in rows:
        result = pb.Result.FromString(blob)
        for column in result.columns:
            column.ClearField("group")
            column.ClearField("quantity")
        for metric in result.summary:
            for field in ("group", "quantity", "series", "index"):
                metric.ClearField(field)
        db.execute("UPDATE results SET result = ? WHERE job_id = ?", (result.SerializeToString(), job_id))
    db.commit()
    db.close()
    print(f"stripped {len(rows)} results")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
