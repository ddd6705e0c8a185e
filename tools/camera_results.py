"""The camera benchmark's section of docs/RESULTS.md: convergence rates at levels 2-4 and final errors of the
controllers run by tools/run_camera_benchmark.sh under each effect of the camera model, read from its sweep
folders (one per effect and controller), and the figure beside them. Imported by tools/make_results.py."""
import os
import statistics

import texture_results

# The effects in table order: folder name, what it sets, and where it sits on the figure's axes (read
# noise in gray levels with shot noise at 10 000 e- and quantisation; latency in control periods).
SENSOR = "`camera.full_well_e: 10000`, `camera.quantize: true`, `camera.read_noise_gray: {}`"
EFFECTS = [
    ("clean", "none (the plain renderer)", {"noise": 0, "latency": 0}),
    ("noise-r1", SENSOR.format(1), {"noise": 1}),
    ("noise-r2", SENSOR.format(2), {"noise": 2}),
    ("noise-r4", SENSOR.format(4), {"noise": 4}),
    ("latency-1", "`camera.latency_periods: 1`", {"latency": 1}),
    ("latency-2", "`camera.latency_periods: 2`", {"latency": 2}),
    ("noise-r2-latency-1", SENSOR.format(2) + ", `camera.latency_periods: 1` (realistic)",
     {"realistic": 2}),
    ("auto-gain", "`camera.auto_gain_target: 128` (τ = 10 frames)", {}),
    ("occluder-20", "`occluder.share: 0.2` (a plate 0.3 m above the target, in from 1 to 2 s)", {}),
    ("occluder-40", "`occluder.share: 0.4`", {}),
    ("distortion-0.2", "`camera.distortion: [-0.2, 0, 0, 0, 0]` (features on the distorted image)", {}),
    ("distortion-0.6", "`camera.distortion: [-0.6, 0, 0, 0, 0]`", {}),
    ("distortion-0.6-undistort", "`camera.distortion: [-0.6, 0, 0, 0, 0]`, `camera.undistort: true`", {}),
    ("motion-blur-20ms", "`camera.exposure_s: 0.02`, `camera.exposure_subframes: 4`", {}),
    ("rolling-shutter-20ms", "`camera.readout_s: 0.02`, `camera.readout_bands: 8`", {}),
]
CONTROLLER_TITLES = {"lwt": "LWT-PVS, stages only", "pvs": "PVS",
                     "lwt-unfiltered": "stages without the noise filter, I* of one exposure",
                     "lwt-gain": "stages dividing out a gain", "lwt-robust": "stages, robust"}
CONTROLLER_ORDER = ["lwt", "pvs", "lwt-unfiltered", "lwt-gain", "lwt-robust"]
# The sweeps' three levels are the convergence sweep's levels 2, 3 and 4 (same ranges).
LEVEL_NAMES = {"0": "2", "1": "3", "2": "4"}


def read_folder(folder):
    """(sweep.json, reachable trial rows) of one finished sweep folder, or None (absent or unfinished)."""
    finished = texture_results.finished_sweep(folder)
    if finished is None:
        return None
    sweep, rows = finished
    return sweep, [row for row in rows if row["outcome"] != "unreachable"]


def read_benchmark(folder):
    """{effect: {controller: (sweep.json, rows)}} of the benchmark folder, finished sweeps only."""
    found = {}
    for effect, _, _ in EFFECTS:
        directory = os.path.join(folder, effect)
        if not os.path.isdir(directory):
            continue
        for controller in sorted(os.listdir(directory)):
            result = read_folder(os.path.join(directory, controller))
            if result is not None:
                found.setdefault(effect, {})[controller] = result
    return found


def rate(rows):
    """(ran, passed) of some trial rows."""
    return len(rows), sum(row["passed"] == "1" for row in rows)


def median_of(rows, column, digits=3):
    values = [float(row[column]) for row in rows]
    return f"{statistics.median(values):.{digits}g}" if values else "—"


def within(row, translation_mm, rotation_deg):
    """Whether a trial's final error is within the bounds on every axis."""
    return (all(abs(float(row[f"t_{axis}_mm"])) <= translation_mm for axis in "xyz")
            and all(abs(float(row[f"r_{axis}_deg"])) <= rotation_deg for axis in "xyz"))


def table_row(effect, controller, rows):
    """One markdown row: rate per level and over the levels, median final errors, median iterations."""
    cells = []
    for level in LEVEL_NAMES:
        cells.append(texture_results.rate_text(*rate([r for r in rows if r["level"] == level])))
    cells.append(texture_results.rate_text(*rate(rows)))
    cells.append(texture_results.rate_text(len(rows), sum(within(r, 5.0, 0.5) for r in rows)))
    passed = [r for r in rows if r["passed"] == "1"]
    counts = "/".join(str(sum(r["level"] == level for r in rows)) for level in LEVEL_NAMES)
    iterations = f"{statistics.median(int(r['iterations']) for r in passed):.0f}" if passed else "—"
    return (f"| {effect} | {CONTROLLER_TITLES.get(controller, controller)} | {counts} | "
            + " | ".join(cells)
            + f" | {median_of(passed, 't_norm_mm')} / {median_of(rows, 't_norm_mm')} | "
            f"{median_of(passed, 'r_norm_deg')} / {median_of(rows, 'r_norm_deg')} | {iterations} |")


def series(benchmark, axis, controller):
    """[(x, rows)] of one controller along one of the figure's axes (noise or latency), clean at 0."""
    points = []
    for effect, _, position in EFFECTS:
        if axis in position and controller in benchmark.get(effect, {}):
            points.append((position[axis], benchmark[effect][controller][1]))
    return sorted(points, key=lambda point: point[0])


def median_error(rows, passed_only=False):
    """Median final ‖t‖ (mm) of the rows (of the passed ones), None when there are none."""
    values = [float(r["t_norm_mm"]) for r in rows if not passed_only or r["passed"] == "1"]
    return statistics.median(values) if values else None


def plot_points(rate_panel, error_panel, points, color, label, marker, line=True):
    """One controller's rate (with its interval) and median final errors at some x values; `line` joins
    them, else each is a marker of its own."""
    x = [p[0] for p in points]
    tallies = [rate(rows) for _, rows in points]
    rates = [100 * passed / ran for ran, passed in tallies]
    style = {"marker": marker, "color": color, "linestyle": "-" if line else "none",
             "markersize": 12 if marker == "*" else 6}
    rate_panel.plot(x, rates, label=label, **style)
    near = [100 * sum(within(r, 5.0, 0.5) for r in rows) / len(rows) for _, rows in points]
    rate_panel.plot(x, near, marker=marker, color=color, linestyle="--" if line else "none",
                    markerfacecolor="none", markersize=style["markersize"])
    if line:
        intervals = [texture_results.wilson(passed, ran) for ran, passed in tallies]
        rate_panel.fill_between(x, [100 * i[0] for i in intervals], [100 * i[1] for i in intervals],
                                color=color, alpha=0.15)
    error_panel.plot(x, [median_error(rows) for _, rows in points], **style)
    passed = [(p[0], median_error(p[1], True)) for p in points if median_error(p[1], True) is not None]
    if passed:
        error_panel.plot([p[0] for p in passed], [p[1] for p in passed], marker=marker, color=color,
                         linestyle="--" if line else "none", markerfacecolor="none",
                         markersize=style["markersize"])


def plot_camera(benchmark, controllers, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, axes = plt.subplots(2, 2, figsize=(11, 7.4))
    for column, (axis, label) in enumerate([("noise", "read noise σ (gray levels), shot noise at 10 000 e⁻"),
                                            ("latency", "latency (control periods of 40 ms)")]):
        rate_panel, error_panel = axes[0][column], axes[1][column]
        for index, controller in enumerate(controllers):
            title = CONTROLLER_TITLES.get(controller, controller)
            points = series(benchmark, axis, controller)
            joined = len(points) >= 2
            if joined:
                plot_points(rate_panel, error_panel, points, f"C{index}", title, "o")
            if axis == "noise" and series(benchmark, "realistic", controller):
                plot_points(rate_panel, error_panel, series(benchmark, "realistic", controller), f"C{index}",
                            None if joined else f"{title} (★ only)", "*", line=False)
        rate_panel.set_ylim(-2, 102)
        rate_panel.set_ylabel("converged (%), levels 2–4, 95 % interval")
        error_panel.set_yscale("log")
        error_panel.axhline(0.5, color="gray", linestyle=":", linewidth=1)
        error_panel.set_ylabel("median final ‖t‖ (mm)")
        for panel in (rate_panel, error_panel):
            panel.set_xlabel(label)
            panel.grid(True, alpha=0.3)
        if rate_panel.get_legend_handles_labels()[0]:
            rate_panel.legend(loc="best", fontsize=7)
    axes[0][0].set_title("rate against sensor noise (★: with one period of latency)\n"
                         "solid: 0.5 mm / 0.05°; dashed, open: within 5 mm / 0.5°", fontsize=10)
    axes[0][1].set_title("rate against latency (noise-free)", fontsize=10)
    axes[1][0].set_title("final error: all episodes (solid), passed (dashed, open)", fontsize=10)
    axes[1][1].set_title("final error against latency (dotted: 0.5 mm)", fontsize=10)
    texture_results.save_figure(figure, path, 100)


def camera_section(folder, out_path, root):
    """The markdown lines of the camera benchmark, and writes its figure beside the output as
    sweeps/camera.png. No lines when the folder holds no finished sweep."""
    benchmark = read_benchmark(folder)
    if not benchmark:
        return []
    controllers = texture_results.ordered_controllers(benchmark, CONTROLLER_ORDER)
    sweep = texture_results.first_sweep(benchmark)
    starts = sorted({s["trials"] // 3 for by_controller in benchmark.values() for s, _ in by_controller.values()})
    figure_path, relative_figure = texture_results.figure_paths(out_path, "camera.png")
    plot_camera(benchmark, controllers, figure_path)
    lines = [
        "", "## Camera benchmark (`tools/run_camera_benchmark.sh`)", "",
        f"Levels 2–4 of the convergence sweep (level 2: 44–66 mm, 18.8–28.2°; level 3: 66–88 mm, 28.2–37.6°; "
        f"level 4: 88–110 mm, 37.6–47°; `{sweep['spec_path']}` with `--set sweep.levels=3` and those ranges: "
        f"chelsea, nominal light, free-flying camera), `--seed {sweep['seed']}`, "
        + ", ".join(str(s) for s in starts) + " starts a level (the draws depend only on the seed and "
        "the trial's number, so a folder of fewer starts holds the first of the others' starts; n: the "
        "reachable ones per level), every controller on the same draws, under each effect of the camera "
        "model ([camera.md](camera.md)). Controllers: *LWT-PVS, stages only* pvsim's default scale space "
        "without its registered start (`schedule.registration: false`: what the camera effects do to the "
        "stages; the registered start is not in this benchmark); *PVS* classical "
        "photometric visual servoing (the sharp image only, L at the current image, ViSP's gains, no noise "
        "filter); *stages without the noise filter, I\\* of one exposure* the stages with "
        "`control.noise_filter: off` and `camera.desired_frames: 1` (with a camera that adds noise the "
        "default filters its pose estimate over frames and takes I\\* as the mean of 16 exposures: "
        "[camera.md](camera.md#the-default-servo-under-realistic-noise-and-latency)); "
        "*stages dividing out a gain* with `features.illumination: gain`; *stages, robust* with "
        "`features.robust: tukey`. Pass: at most 0.5 mm and 0.05° per axis. Rate in % (95 % Wilson "
        "interval) per level and over the three, and over the three with the looser bounds of 5 mm and 0.5° per "
        "axis (the servo ended near the goal: what noise leaves of the basin); final errors are medians of ‖t‖ and ‖θu‖ over the "
        "passed episodes / over all of them; iterations: median of the passed episodes. The sweep folders "
        f"are under `{os.path.relpath(folder, root)}/<effect>/<controller>/`, each trials.csv with every "
        "episode's start offset, outcome and final error, and spec.yaml with the effect's keys; "
        "[sweeps.md](sweeps.md#what-a-trial-draws) gives the `pvsim run` line that repeats one episode.",
        "", f"![camera benchmark]({relative_figure})", "",
        "| effect | keys |", "|---|---|",
    ]
    lines += [f"| {effect} | {keys} |" for effect, keys, _ in EFFECTS if effect in benchmark]
    lines += ["", "| effect | controller | n (L2/L3/L4) | L2 | L3 | L4 | levels 2–4 | levels 2–4 within 5 mm / 0.5° | "
              "‖t‖ passed / all (mm) | ‖θu‖ passed / all (deg) | iterations |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for effect, _, _ in EFFECTS:
        by_controller = benchmark.get(effect, {})
        for controller in controllers:
            if controller in by_controller:
                lines.append(table_row(effect, controller, by_controller[controller][1]))
    lines.append("")
    return lines
