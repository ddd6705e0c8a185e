#!/usr/bin/python3
"""Reruns failed (or chosen) episodes of a pvsim sweep folder and prints, per episode, what each
scale-space stage did: its blur, its updates, the pose error and the cost where it began and ended, and
the camera's motion in it. It tells which stage loses a start, and in which direction the camera went.

Usage: tools/failure_stages.py SWEEP_DIR [--pvsim build/pvsim] [--trials 3,17] [--limit N]
                               [--set key=value ...] [--runs DIR] [--csv OUT.csv]

The episodes rerun with the trial's own `run_set` lines from trials.jsonl (bit-identical to the sweep's
episode) plus any extra --set lines; their run folders go to --runs (a temporary folder by default).
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))


def records(sweep_dir):
    with open(os.path.join(sweep_dir, "trials.jsonl")) as f:
        return [json.loads(line) for line in f if line.strip()]


def stages(log_csv):
    """[(sigma, first row, last row)] of a run's log.csv, in order."""
    with open(log_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    found = []
    for row in rows:
        sigma = float(row["blur_sigma_px"])
        if not found or found[-1][0] != sigma:
            found.append([sigma, row, row])
        else:
            found[-1][2] = row
    return found


def pose(row):
    return (f"t=({float(row['t_x_mm']):.0f},{float(row['t_y_mm']):.0f},{float(row['t_z_mm']):.0f}) mm "
            f"r=({float(row['r_x_deg']):.1f},{float(row['r_y_deg']):.1f},{float(row['r_z_deg']):.1f})°")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep_dir")
    parser.add_argument("--pvsim", default=os.path.join(ROOT, "build", "pvsim"))
    parser.add_argument("--trials", default="", help="comma-separated trials (default: the failed ones)")
    parser.add_argument("--limit", type=int, default=0)
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--runs", default="")
    parser.add_argument("--csv", default="", help="also write one row per (trial, stage) here")
    args = parser.parse_args()

    chosen = {int(t) for t in args.trials.split(",") if t}
    todo = [r for r in records(args.sweep_dir)
            if r["outcome"] != "unreachable" and (int(r["trial"]) in chosen if chosen else not r["passed"])]
    if args.limit:
        todo = todo[:args.limit]
    runs = args.runs or tempfile.mkdtemp(prefix="failure_stages_")
    spec = os.path.join(args.sweep_dir, "spec.yaml")
    table = []
    for record in todo:
        run_dir = os.path.join(runs, f"trial{record['trial']}-{record['controller']}")
        command = [args.pvsim, "run", spec, "--out", run_dir, "--quiet"]
        for entry in record["run_set"] + args.set:
            command += ["--set", entry]
        if not os.path.isfile(os.path.join(run_dir, "summary.json")):
            result = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            if result.returncode == 2:
                sys.exit(f"failure_stages: {result.stderr.strip()}")
        with open(os.path.join(run_dir, "summary.json")) as f:
            summary = json.load(f)
        print(f"trial {record['trial']} level {record['level']} {record['controller']}: "
              f"{summary['outcome']} after {summary['iterations']} iterations")
        for sigma, first, last in stages(os.path.join(run_dir, "log.csv")):
            updates = int(last["iteration"]) - int(first["iteration"]) + 1
            print(f"  sigma {sigma:4.0f}: {updates:4d} updates, cost {float(first['cost']):.3g} -> "
                  f"{float(last['cost']):.3g}, |t| {float(first['t_norm_mm']):.0f} -> "
                  f"{float(last['t_norm_mm']):.0f} mm, |r| {float(first['r_norm_deg']):.1f} -> "
                  f"{float(last['r_norm_deg']):.1f}°, end {pose(last)}, coverage {float(last['coverage']):.2f}")
            table.append({"trial": record["trial"], "level": record["level"],
                          "outcome": summary["outcome"], "sigma": sigma, "updates": updates,
                          "cost_start": first["cost"], "cost_end": last["cost"],
                          "t_start_mm": first["t_norm_mm"], "t_end_mm": last["t_norm_mm"],
                          "r_start_deg": first["r_norm_deg"], "r_end_deg": last["r_norm_deg"],
                          "t_x_mm": last["t_x_mm"], "t_y_mm": last["t_y_mm"], "t_z_mm": last["t_z_mm"],
                          "r_x_deg": last["r_x_deg"], "r_y_deg": last["r_y_deg"],
                          "r_z_deg": last["r_z_deg"], "coverage": last["coverage"]})
    if args.csv and table:
        with open(args.csv, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(table[0]))
            writer.writeheader()
            writer.writerows(table)


if __name__ == "__main__":
    main()
