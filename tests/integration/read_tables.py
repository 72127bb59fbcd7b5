#!/usr/bin/python3
"""Loads CSV files with pandas.read_csv and no options, and JSON reports with json.load; checks
that every table has rows, numeric columns are numbers and the group is split into columns.
usage: read_tables.py (--csv FILE | --long FILE | --json FILE)...  Prints OK or exits 1."""
import json
import sys

import pandas


def check(condition, message):
    if not condition:
        sys.exit("read_tables: " + message)


args = sys.argv[1:]
for kind, path in zip(args[::2], args[1::2]):
    if kind == "--csv":
        table = pandas.read_csv(path)
        check(len(table) > 0, f"{path}: no rows")
        check("group" not in table.columns and "agent" in table.columns, f"{path}: group not split: {list(table.columns)}")
        check(str(table["seeds"].dtype) == "int64", f"{path}: seeds is {table['seeds'].dtype}")
        means = [c for c in table.columns if c.endswith("_mean")]
        check(means and all(table[c].dtype.kind in "iuf" for c in means), f"{path}: a _mean column is not numeric")
    elif kind == "--long":
        table = pandas.read_csv(path)
        check(list(table.columns) == ["table", "row", "column", "value"], f"{path}: {list(table.columns)}")
        check(len(table) > 0, f"{path}: no rows")
    elif kind == "--json":
        with open(path) as f:
            report = json.load(f)
        for t in report["tables"]:
            check(t["name"] and t["rows"], f"{path}: a table without name or rows")
            row = t["rows"][0]
            check(isinstance(row["seeds"], int) and isinstance(row["agent"], str), f"{path}: untyped values {row}")
    else:
        sys.exit(f"read_tables: unknown option {kind}")
print("OK")
