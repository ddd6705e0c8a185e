#!/usr/bin/python3
# Plots of pvsim runs (velocities, pose errors, ‖s − s*‖), a comparison of several runs, and sweep convergence rates.
"""Plots for pvsim run and sweep directories (matplotlib, Agg backend; no display needed).

    tools/plot_run.py RUN_DIR                  three PNGs in RUN_DIR: velocity.png, pose_error.png, feature_error.png
    tools/plot_run.py RUN_A RUN_B ... --out F  the same per run, and one comparison figure of all runs in F
    tools/plot_run.py SWEEP_DIR [--out F]      convergence rate against the start-offset magnitude (default
                                               SWEEP_DIR/convergence.png)

A run directory holds log.csv (and summary.json); a sweep directory holds results.csv or trials.csv. Any other
directory is an error (one line on stderr, exit status 2) and nothing is written.

Columns read (log.csv, written by pvsim run): iteration, time_s, error_norm, v_x v_y v_z (m/s), w_x w_y w_z
(rad/s), t_x_mm t_y_mm t_z_mm t_norm_mm, r_x_deg r_y_deg r_z_deg r_norm_deg (θu). Sweeps: results.csv's
controller, level, t_min_mm, t_max_mm, r_min_deg, r_max_deg, rate, rate_low95, rate_high95 (rate in [0, 1] or %;
the level "all" is skipped) — else trials.csv's controller, offset_t_norm_mm, offset_r_norm_deg, passed (0/1,
true/false), outcome (rows with outcome "unreachable" did not run and are left out), level (optional: bins).
"""

import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

PROGRAM = "plot_run.py"
RUN_FILES = ("log.csv",)
SWEEP_FILES = ("results.csv", "trials.csv")


class PlotError(Exception):
    """Bad input: reported as one line and exit status 2."""


def fail(message):
    print(f"{PROGRAM}: error: {message}", file=sys.stderr)
    sys.exit(2)


def classify(directory):
    """'run', 'sweep', or raises PlotError saying why the directory is neither."""
    if not os.path.isdir(directory):
        raise PlotError(f"{directory}: no such directory")
    if all(os.path.isfile(os.path.join(directory, name)) for name in RUN_FILES):
        return "run"
    if any(os.path.isfile(os.path.join(directory, name)) for name in SWEEP_FILES):
        return "sweep"
    raise PlotError(f"{directory}: not a pvsim run (no log.csv) nor a sweep (no results.csv or trials.csv)")


def read_table(path):
    """A CSV file as a header list and a list of row dicts (strings)."""
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        rows = list(reader)
        return reader.fieldnames or [], rows


# The log.csv columns the plots read, by their header names (log.csv names its columns in its header, from
# the column table of src/episode/log_schema.cc; tests/episode/log_schema_test.cc checks that each of these
# is one of its columns). The norms are optional: older logs lack them and they are recomputed.
LOG_COLUMNS = ("iteration", "error_norm", "v_x", "v_y", "v_z", "w_x", "w_y", "w_z",
               "t_x_mm", "t_y_mm", "t_z_mm", "r_x_deg", "r_y_deg", "r_z_deg")
LOG_COLUMNS_OPTIONAL = ("t_norm_mm", "r_norm_deg")


def read_log(run_dir):
    """log.csv as a dict of numpy columns; checks the columns the plots need."""
    path = os.path.join(run_dir, "log.csv")
    header, rows = read_table(path)
    missing = [name for name in LOG_COLUMNS if name not in header]
    if missing:
        raise PlotError(f"{path}: missing column(s) {', '.join(missing)}")
    if not rows:
        raise PlotError(f"{path}: no rows")
    columns = {}
    for name in header:
        try:
            columns[name] = np.array([float(row[name]) for row in rows])
        except (TypeError, ValueError):
            raise PlotError(f"{path}: column {name}: not numeric") from None
    return columns


def read_summary(run_dir):
    path = os.path.join(run_dir, "summary.json")
    if not os.path.isfile(path):
        return {}
    try:
        with open(path) as handle:
            return json.load(handle)
    except (OSError, ValueError) as error:
        raise PlotError(f"{path}: not valid JSON ({error})") from None


def save(figure, path):
    """Writes the figure next to its final name, then renames it, so a PNG is never half-written."""
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    partial = os.path.join(directory, f".{os.path.basename(path)}.partial-{os.getpid()}.png")
    figure.savefig(partial, dpi=120)
    plt.close(figure)
    os.replace(partial, path)
    print(path)


def run_title(run_dir, summary):
    name = os.path.basename(os.path.normpath(run_dir))
    details = [summary.get(key) for key in ("features", "motion", "lighting") if summary.get(key)]
    outcome = summary.get("outcome")
    text = name + (f" ({', '.join(details)})" if details else "")
    return text + (f": {outcome}" if outcome else "")


def plot_xyz_pair(k, top, bottom, symbols, ylabels, title, path):
    """Two stacked plots over the iterations k, of three curves each (x, y, z), saved to path."""
    figure, panels = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for panel, curves, symbol, ylabel in zip(panels, (top, bottom), symbols, ylabels):
        for axis, values in zip(("x", "y", "z"), curves):
            panel.plot(k, values, label=f"{symbol}_{axis}")
        panel.set_ylabel(ylabel)
        panel.grid(True, alpha=0.3)
        panel.legend(loc="best", fontsize=8)
    panels[1].set_xlabel("iteration")
    panels[0].set_title(title, fontsize=9)
    figure.tight_layout()
    save(figure, path)


def plot_run(run_dir):
    """The thesis's three plots of one run, as PNGs in the run directory."""
    log = read_log(run_dir)
    summary = read_summary(run_dir)
    title = run_title(run_dir, summary)
    k = log["iteration"]
    axes_names = ("x", "y", "z")

    plot_xyz_pair(k, [log[f"v_{a}"] for a in axes_names], [log[f"w_{a}"] for a in axes_names],
                  ("v", "ω"), ("v (m/s)", "ω (rad/s)"), f"camera velocity — {title}",
                  os.path.join(run_dir, "velocity.png"))
    plot_xyz_pair(k, [log[f"t_{a}_mm"] * 1e-3 for a in axes_names],
                  [np.radians(log[f"r_{a}_deg"]) for a in axes_names], ("t", "θu"),
                  ("translation error (m)", "rotation error θu (rad)"), f"pose error c*Tc — {title}",
                  os.path.join(run_dir, "pose_error.png"))

    figure, axes = plt.subplots(figsize=(7, 3.5))
    axes.plot(k, log["error_norm"], color="tab:purple")
    axes.set_ylabel("‖s − s*‖")
    axes.set_xlabel("iteration")
    if np.all(log["error_norm"] > 0):
        axes.set_yscale("log")
    axes.grid(True, which="both", alpha=0.3)
    axes.set_title(f"feature error — {title}", fontsize=9)
    figure.tight_layout()
    save(figure, os.path.join(run_dir, "feature_error.png"))
    return log, summary


def plot_comparison(runs, out_path):
    """One figure over several runs: ‖e‖/‖e₀‖, ‖t‖ (mm) and ‖θu‖ (deg) against the iteration."""
    figure, (feature, translation, rotation) = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    for run_dir, log, summary in runs:
        label = run_title(run_dir, summary)
        k = log["iteration"]
        start = log["error_norm"][0]
        feature.plot(k, log["error_norm"] / start if start > 0 else log["error_norm"], label=label)
        t_norm = log.get("t_norm_mm")
        if t_norm is None:
            t_norm = np.sqrt(log["t_x_mm"] ** 2 + log["t_y_mm"] ** 2 + log["t_z_mm"] ** 2)
        r_norm = log.get("r_norm_deg")
        if r_norm is None:
            r_norm = np.sqrt(log["r_x_deg"] ** 2 + log["r_y_deg"] ** 2 + log["r_z_deg"] ** 2)
        translation.plot(k, t_norm, label=label)
        rotation.plot(k, r_norm, label=label)
    feature.set_ylabel("‖s − s*‖ / ‖s₀ − s*‖")
    translation.set_ylabel("‖t‖ (mm)")
    rotation.set_ylabel("‖θu‖ (deg)")
    rotation.set_xlabel("iteration")
    for axes in (feature, translation, rotation):
        axes.set_yscale("log")
        axes.grid(True, which="both", alpha=0.3)
    feature.legend(loc="best", fontsize=7)
    feature.set_title("comparison of runs", fontsize=10)
    figure.tight_layout()
    save(figure, out_path)


def as_bool(text):
    value = str(text).strip().lower()
    if value in ("1", "true", "yes"):
        return True
    if value in ("0", "false", "no"):
        return False
    raise ValueError(text)


def sweep_from_results(path):
    """{controller: [(t_mid_mm, r_mid_deg, rate, low, high)]} from results.csv, or None when it lacks columns."""
    header, rows = read_table(path)
    needed = ("controller", "level", "t_min_mm", "t_max_mm", "r_min_deg", "r_max_deg", "rate")
    if any(name not in header for name in needed):
        return None
    curves = {}
    for row in rows:
        if row["level"].strip().lower() == "all":
            continue
        try:
            t_mid = 0.5 * (float(row["t_min_mm"]) + float(row["t_max_mm"]))
            r_mid = 0.5 * (float(row["r_min_deg"]) + float(row["r_max_deg"]))
            rate = float(row["rate"])
            low = float(row.get("rate_low95") or "nan")
            high = float(row.get("rate_high95") or "nan")
        except ValueError:
            raise PlotError(f"{path}: level {row['level']}: not numeric") from None
        curves.setdefault(row["controller"], []).append((t_mid, r_mid, rate, low, high))
    return curves


def sweep_from_trials(path):
    """The same curves binned from trials.csv (by its level column, else 8 bins of the translation norm)."""
    header, rows = read_table(path)
    needed = ("offset_t_norm_mm", "offset_r_norm_deg", "passed")
    missing = [name for name in needed if name not in header]
    if missing:
        raise PlotError(f"{path}: missing column(s) {', '.join(missing)}")
    trials = []
    for number, row in enumerate(rows, start=2):
        if row.get("outcome", "").strip() == "unreachable":
            continue
        try:
            trials.append((row.get("controller") or "run", float(row["offset_t_norm_mm"]),
                           float(row["offset_r_norm_deg"]), as_bool(row["passed"]),
                           row.get("level")))
        except ValueError:
            raise PlotError(f"{path}: line {number}: not a trial row") from None
    if not trials:
        raise PlotError(f"{path}: no trial that ran")
    if all(level not in (None, "") for *_, level in trials):
        def key(trial):
            return int(float(trial[4]))
    else:
        t_values = np.array([trial[1] for trial in trials])
        edges = np.linspace(t_values.min(), t_values.max(), 9)

        def key(trial):
            return int(np.clip(np.searchsorted(edges, trial[1], side="right") - 1, 0, 7))
    groups = {}
    for trial in trials:
        groups.setdefault(trial[0], {}).setdefault(key(trial), []).append(trial)
    curves = {}
    for controller, bins in groups.items():
        for _, members in sorted(bins.items()):
            n = len(members)
            passed = sum(1 for member in members if member[3])
            rate = passed / n
            # Wilson score interval, 95 %.
            z = 1.96
            centre = (rate + z * z / (2 * n)) / (1 + z * z / n)
            half = z * math.sqrt(rate * (1 - rate) / n + z * z / (4 * n * n)) / (1 + z * z / n)
            curves.setdefault(controller, []).append(
                (float(np.mean([m[1] for m in members])), float(np.mean([m[2] for m in members])), rate,
                 centre - half, centre + half))
    return curves


def plot_sweep(sweep_dir, out_path):
    curves = None
    results = os.path.join(sweep_dir, "results.csv")
    if os.path.isfile(results):
        curves = sweep_from_results(results)
    if not curves:
        trials = os.path.join(sweep_dir, "trials.csv")
        if not os.path.isfile(trials):
            raise PlotError(f"{results}: lacks the columns controller, level, t_min_mm, t_max_mm, r_min_deg, "
                            "r_max_deg, rate, and there is no trials.csv")
        curves = sweep_from_trials(trials)
    if not curves:
        raise PlotError(f"{sweep_dir}: no sweep level to plot")
    rates = np.array([point[2] for points in curves.values() for point in points], dtype=float)
    if not np.any(np.isfinite(rates)):
        raise PlotError(f"{sweep_dir}: no level has a convergence rate (no episode ran)")
    scale = 1.0 if np.nanmax(rates) > 1.0 + 1e-9 else 100.0  # rates given in [0, 1] are shown in %
    figure, (by_translation, by_rotation) = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for controller, points in sorted(curves.items()):
        points = sorted(points)
        t_mid, r_mid, rate, low, high = (np.array(values) for values in zip(*points))
        for axes, x in ((by_translation, t_mid), (by_rotation, r_mid)):
            line, = axes.plot(x, rate * scale, marker="o", label=controller)
            if np.all(np.isfinite(low)) and np.all(np.isfinite(high)):
                axes.fill_between(x, low * scale, high * scale, color=line.get_color(), alpha=0.15)
    by_translation.set_xlabel("start translation offset ‖t‖ (mm)")
    by_rotation.set_xlabel("start rotation offset ‖θu‖ (deg)")
    by_translation.set_ylabel("convergence rate (%)")
    for axes in (by_translation, by_rotation):
        axes.set_ylim(-2, 102)
        axes.grid(True, alpha=0.3)
    by_translation.legend(loc="best", fontsize=8)
    figure.suptitle(f"sweep {os.path.basename(os.path.normpath(sweep_dir))}: passed episodes (95 % interval)",
                    fontsize=10)
    figure.tight_layout()
    save(figure, out_path)


def main(argv):
    parser = argparse.ArgumentParser(prog=PROGRAM, description=__doc__.split("\n\n")[0])
    parser.add_argument("dirs", nargs="+", metavar="DIR", help="run or sweep directories")
    parser.add_argument("--out", help="comparison figure of several runs (default comparison.png), or the "
                                      "convergence figure of one sweep (default SWEEP_DIR/convergence.png)")
    arguments = parser.parse_args(argv)
    try:
        kinds = [(directory, classify(directory)) for directory in arguments.dirs]
        runs = [directory for directory, kind in kinds if kind == "run"]
        sweeps = [directory for directory, kind in kinds if kind == "sweep"]
        if arguments.out and len(sweeps) > 1 and len(runs) < 2:
            raise PlotError("--out names one figure; give one sweep directory at a time")
        loaded = [(directory, *plot_run(directory)) for directory in runs]
        if len(loaded) > 1:
            plot_comparison(loaded, arguments.out or "comparison.png")
        for directory in sweeps:
            use_out = arguments.out if len(runs) < 2 else None
            plot_sweep(directory, use_out or os.path.join(directory, "convergence.png"))
    except PlotError as error:
        fail(str(error))
    except OSError as error:
        fail(f"{error.filename or ''}: {error.strerror}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
