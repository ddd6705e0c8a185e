#!/usr/bin/python3
"""Exits 0 when two sweep folders hold the same trials.csv and results.csv byte for byte, apart from the
timing columns (wall_time_s, iteration_ms, render_ms; wall_median_s, wall_p95_s); else prints the first
difference and exits 1.

    same_sweep_results.py EXPECTED_DIR ACTUAL_DIR
"""

import csv
import sys

TIMING_COLUMNS = {"wall_time_s", "iteration_ms", "render_ms", "wall_median_s", "wall_p95_s"}


def rows_without_timings(path):
    """The rows of the CSV file at `path` (header first) without its timing columns, as raw text."""
    with open(path, newline="", encoding="utf-8") as file:
        lines = file.read().splitlines()
    header = next(csv.reader([lines[0]]))
    kept = [i for i, name in enumerate(header) if name not in TIMING_COLUMNS]
    rows = []
    for line in lines:
        fields = next(csv.reader([line]))
        rows.append([fields[i] for i in kept])
    return rows


def main():
    expected_dir, actual_dir = sys.argv[1], sys.argv[2]
    for name in ("trials.csv", "results.csv"):
        expected = rows_without_timings(f"{expected_dir}/{name}")
        actual = rows_without_timings(f"{actual_dir}/{name}")
        if expected != actual:
            for number, (a, b) in enumerate(zip(expected, actual)):
                if a != b:
                    print(f"{actual_dir}/{name} line {number + 1}: {b} != {a}")
                    break
            else:
                print(f"{actual_dir}/{name}: {len(actual)} lines, expected {len(expected)}")
            return 1
        print(f"{name}: {len(actual)} lines the same (timing columns aside)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
