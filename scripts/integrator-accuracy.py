#!/usr/bin/env python3
"""Compare the integrator's default settings with the reference, DOP853 at rtol 1e-12 with the
tolerances scaled as in version 0.5.0 (`method = "dop853"`, `tolerance_scale = "start"`), on the nominal deployment
and station-keeping runs and on CASES cases of each campaign named (issue 23's accuracy
conditions).

    scripts/integrator-accuracy.py TETHERMC WORK_DIR [--cases N] [--campaigns a,b,c]

Runs `TETHERMC sim` and `TETHERMC run` (each campaign twice: as shipped, and a copy with the
reference `[integrator]` table appended), reads the `cases` tables with pyarrow (an independent
reader), matches the rows by case_id and prints one Markdown table per run: for every figure the
worst difference over the cases, its limit and whether it holds. Exits 1 if any does not.
"""
import argparse
import json
import math
import pathlib
import subprocess
import sys

import pyarrow.parquet as pq

REFERENCE = '\n[integrator]\nrtol = 1e-12\ntolerance_scale = "start"\nmethod = "dop853"\n'

# (column pattern, kind, limit): "abs" within the limit in the column's unit, "rel" within
# 1 % of the reference or 1e-12 g, "equal" identical.
CRITERIA = [
    ("settling_time_s", "abs", 1.0),
    ("first_slack_s", "abs", 1e-3),
    ("transition_start_s", "abs", 1e-3),
    ("max_slack_duration_s", "abs", 1e-2),
    ("slack_time_1_s", "abs", 1e-2),
    ("slack_time_2_s", "abs", 1e-2),
    ("tension_min_1_n", "abs", 1e-3),
    ("tension_max_1_n", "abs", 1e-3),
    ("tension_min_2_n", "abs", 1e-3),
    ("tension_max_2_n", "abs", 1e-3),
    ("slack_events_1", "equal", 0),
    ("slack_events_2", "equal", 0),
    ("residual_accel_peak_g", "rel", 0.01),
    ("residual_accel_rms_g", "rel", 0.01),
    ("residual_accel_mean_g", "rel", 0.01),
    ("residual_accel_qs_rms_g", "rel", 0.01),
    ("residual_accel_vib_rms_g", "rel", 0.01),
]
MICROG_FLOOR_G = 1e-12


def run(cmd):
    try:
        done = subprocess.run(cmd, capture_output=True, text=True)
    except OSError as e:
        sys.exit(f"cannot run {cmd[0]}: {e}")
    if done.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed:\n{done.stderr}")
    return done.stdout


def excess(kind, limit, ref, new):
    """How far `new` is from `ref` in units of the limit (<= 1 holds), or None if not comparable."""
    if ref is None and new is None:
        return None
    if ref is None or new is None:
        return math.inf
    if kind == "equal":
        return 0.0 if ref == new else math.inf
    d = abs(new - ref)
    if kind == "rel":
        return d / max(limit * abs(ref), MICROG_FLOOR_G)
    return d / limit


class Worst:
    """The worst difference of each figure over the cases compared."""

    def __init__(self):
        self.by_column = {c: (None, None, None) for c, _, _ in CRITERIA}
        self.cases = 0

    def add(self, case, ref, new):
        self.cases += 1
        for column, kind, limit in CRITERIA:
            if column not in ref:
                continue
            e = excess(kind, limit, ref[column], new[column])
            if e is not None and (self.by_column[column][0] is None or e > self.by_column[column][0]):
                diff = None if math.isinf(e) else new[column] - ref[column]
                self.by_column[column] = (e, diff, case)

    def table(self, title):
        lines = [f"### {title} ({self.cases} cases)", "",
                 "| figure | worst difference | limit | case | holds |", "|---|---|---|---|---|"]
        ok = True
        for column, kind, limit in CRITERIA:
            e, diff, case = self.by_column[column]
            if e is None:
                continue
            holds = e <= 1.0
            ok &= holds
            shown = "differs" if diff is None else f"{diff:.3g}"
            lim = {"abs": f"{limit:g}", "rel": "1 % or 1e-12 g", "equal": "equal"}[kind]
            lines.append(f"| {column} | {shown} | {lim} | {case} | {'yes' if holds else 'NO'} |")
        return "\n".join(lines) + "\n", ok


def nominal(tethermc, scenario):
    worst = Worst()
    ref = json.loads(run([tethermc, "sim", scenario, "--json", "--rtol", "1e-12",
                          "--tolerance-scale", "start", "--method", "dop853"]))
    new = json.loads(run([tethermc, "sim", scenario, "--json"]))
    worst.add("nominal", ref, new)
    print(f"nominal {scenario}: {ref['rhs_evals']} -> {new['rhs_evals']} RHS evaluations",
          file=sys.stderr)
    return worst


def rows(directory):
    table = pq.read_table(directory / "cases.parquet").to_pylist()
    return {r["case_id"]: r for r in table if r["status"] == "ok"}


def campaign(tethermc, name, cases, work):
    shipped = pathlib.Path("campaigns") / f"{name}.toml"
    text = shipped.read_text()
    if "\n[integrator]" in text:
        sys.exit(f"{shipped} has an [integrator] table: give the reference by hand")
    reference = work / f"{name}-reference.toml"
    reference.write_text(text + REFERENCE)
    dirs = {k: work / f"{name}-{k}" for k in ("reference", "default")}
    for kind, toml in (("reference", reference), ("default", shipped)):
        run([tethermc, "run", toml, "--cases", str(cases), "--out", dirs[kind], "--quiet"])
    ref, new = rows(dirs["reference"]), rows(dirs["default"])
    worst = Worst()
    for case in sorted(ref.keys() & new.keys()):
        worst.add(case, ref[case], new[case])
    missing = len(ref.keys() ^ new.keys())
    evals = [sum(r["rhs_evals"] for r in t.values()) / max(len(t), 1) for t in (ref, new)]
    print(f"{name}: {evals[0]:.0f} -> {evals[1]:.0f} RHS evaluations a case, "
          f"{missing} cases ok in one run only", file=sys.stderr)
    return worst, missing


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tethermc")
    parser.add_argument("work", type=pathlib.Path)
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--campaigns", default="quickstart,slack-hunt,stationkeeping-noise")
    args = parser.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    ok = True
    for scenario in ("deployment", "stationkeeping"):
        text, holds = nominal(args.tethermc, scenario).table(f"nominal {scenario}")
        print(text)
        ok &= holds
    for name in args.campaigns.split(","):
        worst, missing = campaign(args.tethermc, name, args.cases, args.work)
        text, holds = worst.table(name)
        print(text)
        if missing:
            print(f"{missing} cases ran in one of the two only\n")
        ok &= holds and missing == 0
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
