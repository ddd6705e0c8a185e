#!/usr/bin/python3
"""Runs case specs with pvsim and writes docs/RESULTS.md from their run directories and sweep results.

The tables are generated from each run's summary.json and each sweep's results.csv, never typed by hand,
next to the thesis's published numbers (docs/cases.md). Usage:

  tools/make_results.py [--pvsim build/pvsim] [--runs runs/results] [--out docs/RESULTS.md]
                        [--sweeps docs/sweeps] [--textures docs/texture-benchmark]
                        [--camera docs/camera-benchmark] [--no-run] [--jobs 2] [SPEC.yaml ...]

Without SPEC arguments it takes every scenes/cases/*.yaml. --no-run tabulates existing run directories.
The convergence section comes from the sweep folders under --sweeps (tools/run_convergence_sweeps.sh
makes them; they are kept in the repository because they take about 25 minutes to run); its figure is written
beside the output as sweeps/convergence.png (docs/sweeps/convergence.png for docs/RESULTS.md). The texture
benchmark's section (tools/texture_results.py) and the camera benchmark's (tools/camera_results.py) come from
the sweep folders of tools/run_texture_benchmark.sh and tools/run_camera_benchmark.sh.
"""
import argparse
import concurrent.futures
import csv
import datetime
import glob
import json
import os
import re
import platform
import subprocess
import sys

import camera_results
import texture_results

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))

# The thesis's LWT-PVS final errors under illumination variation (mm, deg; docs/cases.md).
THESIS = {
    "thesis1": ([-0.069, -0.112, -0.186], [-1.119, -0.274, 0.011]),
    "thesis2": ([0.027, -0.038, -0.574], [0.408, -0.548, 0.006]),
}


def run_case(pvsim, spec, run_dir):
    """Runs one spec; returns the exit code (0 passed, 1 failed, 2 bad input)."""
    result = subprocess.run([pvsim, "run", spec, "--out", run_dir, "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if result.returncode == 2:
        sys.stderr.write(f"make_results: {spec}: {result.stderr.strip()}\n")
    return result.returncode


def fmt_vector(values, digits):
    return "[" + ", ".join(f"{v:.{digits}f}" for v in values) + "]"


def row_for(name, run_dir):
    path = os.path.join(run_dir, "summary.json")
    if not os.path.isfile(path):
        return f"| {name} | — | not run | | | | |"
    with open(path) as f:
        summary = json.load(f)
    error = summary["final_error"]
    return (f"| {name} | {'yes' if summary['passed'] else 'no'} | {summary['outcome']} | "
            f"{summary['iterations']} | {fmt_vector(error['translation_mm'], 3)} | "
            f"{fmt_vector(error['rotation_deg'], 4)} | {summary['wall_time_s']:.1f} |")


# The convergence sweeps (tools/run_convergence_sweeps.sh), in table order: chelsea at 100 trials per level,
# the other textures and the other modes on fewer.
SWEEPS = [
    ("camera-nominal-chelsea", "camera, nominal light, chelsea"),
    ("camera-nominal-astronaut", "camera, nominal light, astronaut"),
    ("camera-nominal-procedural", "camera, nominal light, procedural"),
    ("camera-varying-chelsea", "camera, varying light, chelsea"),
    ("dynamic-nominal-chelsea", "dynamic arm, nominal light, chelsea"),
]
CONTROLLER_TITLES = {"pvs": "PVS", "lwt-thesis": "LWT-PVS (thesis)", "lwt": "LWT-PVS (default)"}


def read_sweep(folder):
    """(sweep.json, {(controller, level): results.csv row}) of one sweep folder, or None if it is absent."""
    results = os.path.join(folder, "results.csv")
    if not os.path.isfile(results):
        return None
    with open(os.path.join(folder, "sweep.json")) as f:
        identity = json.load(f)
    with open(results, newline="") as f:
        rows = {(row["controller"], row["level"]): row for row in csv.DictReader(f)}
    return identity, rows


def passed_by_trial(trials_csv):
    """{trial: {controller: passed}} over the reachable starts of a sweep's trials.csv."""
    passed = {}
    if os.path.isfile(trials_csv):
        with open(trials_csv, newline="") as f:
            for row in csv.DictReader(f):
                if row["outcome"] != "unreachable":
                    passed.setdefault(row["trial"], {})[row["controller"]] = row["passed"] == "1"
    return passed


def paired(trials_csv, a, b):
    """(trials a passed and b failed, trials b passed and a failed), from the same starts."""
    only_a = only_b = 0
    for by_controller in passed_by_trial(trials_csv).values():
        if a in by_controller and b in by_controller:
            only_a += by_controller[a] and not by_controller[b]
            only_b += by_controller[b] and not by_controller[a]
    return only_a, only_b


def rate_cell(row):
    if row is None or int(row["ran"]) == 0:
        return "—"
    return (f"{100 * float(row['rate']):.0f} ({100 * float(row['rate_low95']):.0f}–"
            f"{100 * float(row['rate_high95']):.0f})")


def level_label(row):
    return (f"{float(row['t_min_mm']):.0f}–{float(row['t_max_mm']):.0f} mm, "
            f"{float(row['r_min_deg']):.1f}–{float(row['r_max_deg']):.1f}°")


def plot_convergence(sweeps, controllers, levels, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    columns = min(2, len(sweeps))
    rows_of_panels = (len(sweeps) + columns - 1) // columns
    figure, axes = plt.subplots(rows_of_panels, columns, figsize=(5 * columns, 3.6 * rows_of_panels),
                                sharex=True, sharey=True, squeeze=False)
    for panel in axes.flat[len(sweeps):]:
        panel.set_visible(False)
    for panel, (name, title, (_, rows)) in zip(axes.flat, sweeps):
        for controller in controllers:
            points = [rows.get((controller, level)) for level in levels]
            x = [0.5 * (float(p["t_min_mm"]) + float(p["t_max_mm"])) for p in points if p]
            rate = [100 * float(p["rate"]) for p in points if p]
            low = [100 * float(p["rate_low95"]) for p in points if p]
            high = [100 * float(p["rate_high95"]) for p in points if p]
            line, = panel.plot(x, rate, marker="o", label=CONTROLLER_TITLES.get(controller, controller))
            panel.fill_between(x, low, high, color=line.get_color(), alpha=0.15)
        panel.set_title(title, fontsize=10)
        panel.set_xlabel("start offset ‖t‖ (mm); ‖θu‖ grows with it")
        panel.set_ylim(-2, 102)
        panel.grid(True, alpha=0.3)
    for row in axes:
        row[0].set_ylabel("converged (%), 95 % interval")
    axes[0][0].legend(loc="best", fontsize=8)
    texture_results.save_figure(figure, path, 110)


def gains_note(sweeps_dir, names):
    """Which gain schedule the sweeps ran with, read from their own spec.yaml (the resolved spec): the
    sweeps outlive a change of the default, and their folders, not today's default, say how they ran."""
    gains = set()
    for name in names:
        with open(os.path.join(sweeps_dir, name, "spec.yaml")) as f:
            found = re.search(r"^control:\n(?:  .*\n)*?  gains: (\w+)", f.read(), re.M)
        gains.add(found.group(1) if found else "?")
    if gains == {"adaptive"}:
        return ""
    return ("These sweeps ran with `control.gains: " + ", ".join(sorted(gains)) + "` for every "
            "controller, the default gains when they were made; docs/time-to-converge.md compares them "
            "with today's default on the same draws.")


def convergence_section(sweeps_dir, out_path):
    """The markdown lines of the PVS / LWT-PVS convergence comparison, and writes its figure."""
    sweeps = []
    for name, title in SWEEPS:
        sweep = read_sweep(os.path.join(sweeps_dir, name))
        if sweep is not None:
            sweeps.append((name, title, sweep))
    if not sweeps:
        return []
    identity = sweeps[0][2][0]
    controllers = identity["controllers"]
    levels = [str(level) for level in range(identity["sweep"]["levels"])]
    figure_path = os.path.join(os.path.dirname(os.path.abspath(out_path)), "sweeps", "convergence.png")
    os.makedirs(os.path.dirname(figure_path), exist_ok=True)
    plot_convergence(sweeps, controllers, levels, figure_path)
    relative_figure = os.path.relpath(figure_path, os.path.dirname(out_path))
    lines = [
        "", "## Convergence against the start offset (`pvsim sweep`)", "",
        f"`{identity['spec_path']}` with `--seed {identity['seed']} --trials {identity['trials']}`: "
        f"{identity['sweep']['levels']} levels of the start offset (‖t‖ and the rotation angle ‖θu‖ both "
        "uniform in the level's bin, directions uniform; the last level is thesis-1-sized), every trial run "
        "by each controller from the same draw. Made by `tools/run_convergence_sweeps.sh`; the sweep folders "
        f"are under `{os.path.relpath(sweeps_dir, ROOT)}/` (trials.csv holds every episode with the "
        "`pvsim run` line that repeats it). Rate = passed (≤ 0.5 mm and ≤ 0.05° per axis) / episodes whose "
        "start the arm can reach, with its 95 % Wilson interval. Varying light: the thesis-variation preset "
        "with pvsim's cubic illumination compensation for every controller; λ = 15 everywhere. "
        + gains_note(sweeps_dir, [name for name, _, _ in sweeps]),
        "", f"![convergence rate]({relative_figure})", "",
    ]
    def title(controller):
        return CONTROLLER_TITLES.get(controller, controller)

    lines += ["Convergence rate in % (95 % interval) per level; n = reachable starts of the level (the same "
              "draws, so the same n, for every controller). *Paired* counts, from the same starts, the trials the "
              "default LWT-PVS passed and PVS failed / PVS passed and the default LWT-PVS failed.", ""]
    for name, sweep_title, (sweep_identity, rows) in sweeps:
        lines += [f"### {sweep_title} (`{name}`: --trials {sweep_identity['trials']}, --seed "
                  f"{sweep_identity['seed']})", "",
                  "| level | start offset | n | " + " | ".join(title(c) for c in controllers) + " |",
                  "|---|---|---|" + "---|" * len(controllers)]
        for level in levels + ["all"]:
            first = rows.get((controllers[0], level))
            if first is None:
                continue
            label = "all levels" if level == "all" else level_label(first)
            cells = [rate_cell(rows.get((c, level))) for c in controllers]
            lines.append(f"| {level} | {label} | {first['ran']} | " + " | ".join(cells) + " |")
        lines.append("")
    lines += ["Median final error of the passed and failed episodes together, median iterations and wall time "
              "per episode, per sweep and controller (all levels):", "",
              "| sweep | controller | paired (LWT default / PVS) | ‖t‖ median / p95 (mm) | ‖θu‖ median / p95 (deg) | "
              "iterations median | wall median (s) | outcomes |", "|---|---|---|---|---|---|---|---|"]
    for name, _, (_, rows) in sweeps:
        lwt_only, pvs_only = paired(os.path.join(sweeps_dir, name, "trials.csv"), "lwt", "pvs")
        for controller in controllers:
            row = rows.get((controller, "all"))
            if row is None:
                continue
            pair = f"{lwt_only} / {pvs_only}" if controller == "lwt" else ""
            lines.append(f"| {name} | {title(controller)} | {pair} | "
                         f"{float(row['t_err_median_mm']):.3g} / {float(row['t_err_p95_mm']):.3g} | "
                         f"{float(row['r_err_median_deg']):.3g} / {float(row['r_err_p95_deg']):.3g} | "
                         f"{float(row['iterations_median']):.0f} | {float(row['wall_median_s']):.2f} | "
                         f"{row['outcomes']} |")
    return lines


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("specs", nargs="*")
    parser.add_argument("--pvsim", default=os.path.join(ROOT, "build", "pvsim"))
    parser.add_argument("--runs", default=os.path.join(ROOT, "runs", "results"))
    parser.add_argument("--out", default=os.path.join(ROOT, "docs", "RESULTS.md"))
    parser.add_argument("--sweeps", default=os.path.join(ROOT, "docs", "sweeps"))
    parser.add_argument("--textures", default=os.path.join(ROOT, "docs", "texture-benchmark"))
    parser.add_argument("--camera", default=os.path.join(ROOT, "docs", "camera-benchmark"))
    parser.add_argument("--no-run", action="store_true")
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args()

    specs = args.specs or sorted(glob.glob(os.path.join(ROOT, "scenes", "cases", "*.yaml")))
    if not specs:
        sys.exit("make_results: no case specs found")
    names = [os.path.splitext(os.path.basename(s))[0] for s in specs]
    run_dirs = [os.path.join(args.runs, n) for n in names]
    if not args.no_run:
        if not os.access(args.pvsim, os.X_OK):
            sys.exit(f"make_results: {args.pvsim}: not an executable (build first: bash tools/setup.sh)")
        os.makedirs(args.runs, exist_ok=True)
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            codes = list(pool.map(lambda p: run_case(args.pvsim, *p), zip(specs, run_dirs)))
        if any(code == 2 for code in codes):
            sys.exit("make_results: some specs were rejected (see above)")

    lines = [
        "# Results",
        "",
        f"Generated by `tools/make_results.py` on {datetime.date.today().isoformat()} "
        f"({platform.machine()}, {os.cpu_count()} cores) from the run directories under "
        f"`{os.path.relpath(args.runs, ROOT)}/`; do not edit by hand.",
        "Errors are the final pose error c*Tc ([conventions.md](conventions.md#pose-error)): "
        "translation in mm and θu in degrees, per axis.",
        "Cases are `scenes/cases/<case>-<features>-<mode>[-varying|-occluded|-relief].yaml`; "
        "`-varying` runs the thesis-variation lighting preset (key light ×1.3, a moving spot), "
        "`-occluded` a moving occluder over 30 % of the view, `-relief` the relief scene.",
        "",
        "| case | passed | outcome | iterations | translation (mm) | rotation (deg) | wall (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [row_for(n, d) for n, d in zip(names, run_dirs)]
    lines += ["", "## The thesis's published LWT-PVS results under illumination variation "
              "([cases.md](cases.md#the-thesiss-published-figures))", "",
              "| case | translation (mm) | rotation (deg) |", "|---|---|---|"]
    for case, (t, r) in THESIS.items():
        lines.append(f"| {case} | {fmt_vector(t, 3)} | {fmt_vector(r, 3)} |")
    lines += convergence_section(args.sweeps, args.out)
    lines += texture_results.texture_section(args.textures, args.out, ROOT)
    lines += camera_results.camera_section(args.camera, args.out, ROOT)
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    temporary = args.out + ".partial"
    with open(temporary, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(temporary, args.out)
    print(f"make_results: wrote {os.path.relpath(args.out)} ({len(specs)} cases)")


if __name__ == "__main__":
    main()
