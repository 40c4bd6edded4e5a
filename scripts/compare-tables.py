#!/usr/bin/env python3
"""Compare the tables of two run directories value for value, every column but wall_ms.

    scripts/compare-tables.py OLD_DIR NEW_DIR [TABLE ...]   (default: cases summary)

Reads each DIR/TABLE.parquet with pyarrow (an independent reader), checks that the two have the
same columns, types and rows in the same order, and that every value is equal (NaN equals NaN,
null equals null). Prints one line per table and exits 1 on the first difference, naming the
column and the first row that differs.
"""
import math
import sys

import pyarrow.parquet as pq

IGNORED = {"wall_ms"}


def same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def compare(old_dir, new_dir, table):
    old = pq.read_table(f"{old_dir}/{table}.parquet")
    new = pq.read_table(f"{new_dir}/{table}.parquet")
    if old.schema.names != new.schema.names:
        return f"columns differ: {old.schema.names} vs {new.schema.names}"
    if old.num_rows != new.num_rows:
        return f"{old.num_rows} rows vs {new.num_rows}"
    for name in old.schema.names:
        if name in IGNORED:
            continue
        a, b = old.column(name), new.column(name)
        if a.type != b.type:
            return f"column {name}: type {a.type} vs {b.type}"
        for row, (x, y) in enumerate(zip(a.to_pylist(), b.to_pylist())):
            if not same(x, y):
                return f"column {name}, row {row}: {x!r} vs {y!r}"
    return None


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    old_dir, new_dir = sys.argv[1], sys.argv[2]
    tables = sys.argv[3:] or ["cases", "summary"]
    failed = False
    for table in tables:
        problem = compare(old_dir, new_dir, table)
        rows = pq.read_metadata(f"{new_dir}/{table}.parquet").num_rows
        if problem:
            print(f"{table}: DIFFERS: {problem}")
            failed = True
        else:
            print(f"{table}: identical ({rows} rows, every column but wall_ms)")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
