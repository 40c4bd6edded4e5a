#!/usr/bin/env python3
"""Independent check of a tethermc campaign's tables with pyarrow.

Reads DIR/cases.parquet and DIR/summary.parquet and checks that case ids are unique and
increasing, that `status` can be compared and sorted, that error rows have no flags, that
`failed` is the OR of the flags, and that every figure of the summary (counts, mean, std,
min, quantiles, max, flag failures, probabilities, status counts) agrees with what pyarrow
computes from the cases. Prints, for each table, its rows, row groups, columns (name and Arrow
type) and metadata keys as one JSON object; exits 1 on any problem, listing them on stderr.

Usage: check_parquet.py DIR
"""

import json
import math
import sys
from pathlib import Path

import pyarrow.compute as pc
import pyarrow.parquet as pq

STATS = ["mean", "std", "min", "p01", "p05", "p50", "p95", "p99", "max"]
QUANTILES = {"p01": 0.01, "p05": 0.05, "p50": 0.5, "p95": 0.95, "p99": 0.99}
REL_TOL = 1e-9
# Differences this much smaller than a column's largest magnitude are rounding (the std of a
# constant column comes out as 3e-17 rather than 0, depending on the order of the sums).
SCALE_TOL = 1e-12


def describe(f):
    meta = f.metadata.metadata or {}
    return {
        "rows": f.metadata.num_rows,
        "row_groups": f.metadata.num_row_groups,
        "columns": [[field.name, str(field.type)] for field in f.schema_arrow],
        "metadata": sorted(k.decode() for k in meta),
    }


def close(a, b, scale=0.0):
    if a is None or b is None:
        return a is None and b is None
    return math.isclose(a, b, rel_tol=REL_TOL, abs_tol=SCALE_TOL * scale)


def expected_stat(column, stat):
    values = column.drop_null()
    if len(values) == 0:
        return None
    if stat == "mean":
        return pc.mean(values).as_py()
    if stat == "std":
        return pc.stddev(values, ddof=1).as_py() if len(values) > 1 else None
    if stat == "min":
        return pc.min(values).as_py()
    if stat == "max":
        return pc.max(values).as_py()
    return pc.quantile(values, q=QUANTILES[stat], interpolation="linear")[0].as_py()


def check_cases(cases, flags):
    problems = []
    ids = cases.column("case_id").to_pylist()
    if any(b <= a for a, b in zip(ids, ids[1:])):
        problems.append("case_id not strictly increasing")
    status = cases.column("status").to_pylist()
    # What a pyarrow user does first: select and order rows by a string column.
    try:
        errors = pc.sum(pc.equal(cases.column("status"), "error")).as_py() or 0
        ordered = cases.sort_by([("status", "ascending"), ("case_id", "ascending")])
        if errors != status.count("error"):
            problems.append(f"pc.equal finds {errors} error rows, not {status.count('error')}")
        if ordered.column("status").to_pylist() != sorted(status):
            problems.append("sort_by status does not order the rows")
    except Exception as e:  # no kernel for the column's Arrow type
        problems.append(f"status cannot be compared or sorted: {type(e).__name__}: {e}")
    failed = cases.column("failed").to_pylist()
    flag_values = [cases.column(f).to_pylist() for f in flags]
    for i, s in enumerate(status):
        row = [v[i] for v in flag_values]
        if s == "error":
            if any(v is not None for v in row + [failed[i]]):
                problems.append(f"case {ids[i]}: error row with flags")
        elif s == "ok":
            if None in row or failed[i] != any(row):
                problems.append(f"case {ids[i]}: failed={failed[i]} but flags {row}")
        else:
            problems.append(f"case {ids[i]}: unknown status {s!r}")
    return problems


def check_summary(cases, summary):
    problems = []
    rows = summary.to_pylist()
    kinds = {}
    for r in rows:
        kinds.setdefault(r["kind"], []).append(r)
        where = f"summary {r['kind']} {r['name']}"
        if r["kind"] in ("input", "metric"):
            column = cases.column(r["name"])
            if r["count"] != len(column) - column.null_count:
                problems.append(f"{where}: count {r['count']}")
            scale = max((abs(v) for v in column.drop_null().to_pylist()), default=0.0)
            for stat in STATS:
                want = expected_stat(column, stat)
                if not close(r[stat], want, scale):
                    problems.append(f"{where}: {stat} {r[stat]} != {want}")
        elif r["kind"] == "flag":
            values = [v for v in cases.column(r["name"]).to_pylist() if v is not None]
            if (r["count"], r["failures"]) != (len(values), sum(values)):
                problems.append(f"{where}: {r['failures']} of {r['count']}, read "
                                f"{sum(values)} of {len(values)}")
            elif values and not close(r["probability"], sum(values) / len(values)):
                problems.append(f"{where}: probability {r['probability']}")
        elif r["kind"] == "status":
            n = cases.column("status").to_pylist().count(r["name"])
            if r["count"] != n or not close(r["probability"], n / cases.num_rows):
                problems.append(f"{where}: count {r['count']}, read {n}")
        else:
            problems.append(f"{where}: unknown kind")
        low, p, high = r["wilson_low"], r["probability"], r["wilson_high"]
        if p is not None and not (0 <= low <= p <= high <= 1):
            problems.append(f"{where}: Wilson interval [{low}, {high}] around {p}")
    flags = [r["name"] for r in kinds.get("flag", [])]
    if sum(r["count"] for r in kinds.get("status", [])) != cases.num_rows:
        problems.append("status counts do not add up to the rows of cases")
    return flags, problems


def check(directory):
    files = {name: pq.ParquetFile(directory / f"{name}.parquet") for name in ("cases", "summary")}
    result = {name: describe(f) for name, f in files.items()}
    cases, summary = (files[n].read() for n in ("cases", "summary"))
    flags, problems = check_summary(cases, summary)
    problems += check_cases(cases, [f for f in flags if f != "failed"])
    return result, problems


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    try:
        result, problems = check(Path(sys.argv[1]))
    except Exception as e:  # a reader error (truncated file, a summary row without its column)
        print(f"{sys.argv[1]}: cannot read: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    print(json.dumps(result, sort_keys=True))
    for p in problems:
        print(f"{sys.argv[1]}: {p}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
