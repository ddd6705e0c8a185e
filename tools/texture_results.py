"""The texture benchmark's section of docs/RESULTS.md: per-texture convergence rates of the controllers
run by tools/run_texture_benchmark.sh, read from its sweep folders (one per mode, light, texture and
controller), and the figure beside them. Imported by tools/make_results.py."""
import csv
import json
import math
import os
import statistics

CONTROLLER_TITLES = {"pvs": "PVS", "pvs-scale-space": "PVS, default pipeline",
                     "lwt-visp": "LWT-PVS, stages, ViSP's gains", "lwt": "LWT-PVS (default)",
                     "lwt-stages": "LWT-PVS, stages only",
                     "lwt-normalized": "LWT-PVS, stages, normalised coarse stages",
                     "lwt-estimated-depth": "LWT-PVS, stages, estimated depth",
                     "lwt-rendered-depth": "LWT-PVS, stages, rendered depth"}
CONTROLLER_ORDER = ["pvs", "pvs-scale-space", "lwt", "lwt-stages", "lwt-visp", "lwt-normalized",
                    "lwt-estimated-depth", "lwt-rendered-depth"]
GROUP_TITLES = {"camera-nominal": "camera, nominal light", "camera-varying": "camera, varying light",
                "dynamic-nominal": "dynamic arm, nominal light", "dynamic-varying": "dynamic arm, varying light"}
# The benchmark's two levels are the convergence sweep's levels 3 and 4 (same ranges).
LEVEL_NAMES = {"0": "3", "1": "4"}


def wilson(passed, ran, z=1.96):
    """Wilson's score interval of passed / ran (the sweeps' own interval)."""
    if ran == 0:
        return 0.0, 1.0
    p = passed / ran
    centre = (p + z * z / (2 * ran)) / (1 + z * z / ran)
    half = z * math.sqrt(p * (1 - p) / ran + z * z / (4 * ran * ran)) / (1 + z * z / ran)
    return max(0.0, centre - half), min(1.0, centre + half)


def finished_sweep(folder):
    """(sweep.json, trials.csv rows) of a sweep folder, or None when it holds no finished sweep (a sweep
    still running, or cut short, is left out until every trial is recorded)."""
    trials = os.path.join(folder, "trials.csv")
    identity = os.path.join(folder, "sweep.json")
    if not (os.path.isfile(trials) and os.path.isfile(identity)):
        return None
    with open(identity) as f:
        sweep = json.load(f)
    with open(trials, newline="") as f:
        rows = list(csv.DictReader(f))
    if len(rows) != sweep["trials"] * len(sweep["controllers"]):
        return None
    return sweep, rows


def read_controller(folder):
    """{level: (ran, passed, [(iterations, wall s) of passed episodes])} of one controller's sweep folder, with
    its sweep.json, or None when the folder holds no finished sweep."""
    finished = finished_sweep(folder)
    if finished is None:
        return None
    sweep, rows = finished
    levels = {}
    for row in rows:
        if row["outcome"] == "unreachable":
            continue
        tally = levels.setdefault(row["level"], [0, 0, []])
        tally[0] += 1
        if row["passed"] == "1":
            tally[1] += 1
            tally[2].append((int(row["iterations"]), float(row["wall_time_s"])))
    return sweep, levels


def read_benchmark(folder):
    """{(group, texture): {controller: (sweep.json, levels)}} of the benchmark folder."""
    found = {}
    if not os.path.isdir(folder):
        return found
    for name in sorted(os.listdir(folder)):
        parts = name.split("-", 2)
        if len(parts) != 3:
            continue
        group, texture = parts[0] + "-" + parts[1], parts[2]
        for controller in CONTROLLER_ORDER + sorted(os.listdir(os.path.join(folder, name))):
            if controller in found.get((group, texture), {}):
                continue
            result = read_controller(os.path.join(folder, name, controller))
            if result is not None:
                found.setdefault((group, texture), {})[controller] = result
    return found


def rate_text(ran, passed):
    if ran == 0:
        return "—"
    low, high = wilson(passed, ran)
    return f"{100 * passed / ran:.0f} ({100 * low:.0f}–{100 * high:.0f})"


def median_text(episodes):
    """Median iterations and median wall time (s) of passed episodes, as "iterations / seconds"."""
    if not episodes:
        return "—"
    iterations = statistics.median(e[0] for e in episodes)
    seconds = statistics.median(e[1] for e in episodes)
    return f"{iterations:.0f} / {seconds:.1f}"


def group_table(group, textures, benchmark, controllers):
    """The markdown rows of one (mode, light) group: per texture, each controller's rate at each level
    and the median iterations and wall time of its passed episodes, and a row over all textures."""
    header = "| texture | n (L3 / L4) |"
    rule = "|---|---|"
    for controller in controllers:
        title = CONTROLLER_TITLES.get(controller, controller)
        header += f" {title} L3 | {title} L4 | {title} iter. / s |"
        rule += "---|---|---|"
    lines = [header, rule]
    totals = {c: {"0": [0, 0], "1": [0, 0], "iterations": []} for c in controllers}
    # The pooled row counts, for each controller, the textures it has run (the columns compare the
    # same starts only where every controller ran every texture).
    common = textures
    for texture in textures:
        by_controller = benchmark.get((group, texture), {})
        if not by_controller:
            continue
        counts = next(iter(by_controller.values()))[1]
        row = f"| {texture} | {counts.get('0', [0])[0]} / {counts.get('1', [0])[0]} |"
        for controller in controllers:
            if controller not in by_controller:
                row += " — | — | — |"
                continue
            levels = by_controller[controller][1]
            iterations = []
            for level in ("0", "1"):
                ran, passed, passed_iterations = levels.get(level, (0, 0, []))
                row += f" {rate_text(ran, passed)} |"
                iterations += passed_iterations
                if texture in common:
                    totals[controller][level][0] += ran
                    totals[controller][level][1] += passed
            if texture in common:
                totals[controller]["iterations"] += iterations
            row += f" {median_text(iterations)} |"
        lines.append(row)
    row = "| pooled over the textures each controller ran | |"
    for controller in controllers:
        total = totals[controller]
        row += (f" {rate_text(*total['0'])} | {rate_text(*total['1'])} | "
                f"{median_text(total['iterations'])} |")
    lines.append(row)
    return lines


def same_start_rows(folder, group, texture, controller="lwt"):
    """The markdown row comparing a dynamic group's controller with camera mode's on the starts both
    ran with the arm in I*'s posture, and the trials camera mode ran that the arm did not start in
    I*'s posture (refused: docs/arms.md#the-start-posture; or, in records written before the refusal,
    start_branch other); None when camera mode did not run the texture."""
    light = group.split("-", 1)[1]
    dynamic = finished_sweep(os.path.join(folder, f"{group}-{texture}", controller))
    camera = finished_sweep(os.path.join(folder, f"camera-{light}-{texture}", controller))
    if dynamic is None or camera is None:
        return None
    camera_passed = {row["trial"]: row["passed"] == "1" for row in camera[1]
                     if row["outcome"] != "unreachable"}
    row = f"| {texture} |"
    other = []
    for level in ("0", "1"):
        both = [r for r in dynamic[1] if r["level"] == level and r["trial"] in camera_passed]
        refused = [r for r in both
                   if r["outcome"] == "unreachable" or r.get("start_branch", "") == "other"]
        other += [r["trial"] for r in refused]
        ran = [r for r in both if r not in refused]
        dynamic_rate = sum(r["passed"] == "1" for r in ran)
        camera_rate = sum(camera_passed[r["trial"]] for r in ran)
        row += f" {len(ran)} | {dynamic_rate} | {camera_rate} |"
    row += f" {', '.join(other) if other else '—'} |"
    return row


def same_start_table(folder, group, textures):
    """The markdown lines of a dynamic group's comparison with camera mode (same_start_rows)."""
    rows = [r for r in (same_start_rows(folder, group, t) for t in textures) if r is not None]
    if not rows:
        return []
    return [f"*{GROUP_TITLES.get(group, group)}, against camera mode from the same starts (the arm's modes "
            "start in I*'s posture and refuse a start the IK reaches only in another posture, whose view at "
            "the goal holds the arm's own links: [arms.md](arms.md#the-start-posture)): LWT-PVS (default) "
            "passed*", "",
            "| texture | L3: starts | L3: dynamic | L3: camera | L4: starts | L4: dynamic | "
            "L4: camera | trials camera mode ran and the arm refused |",
            "|---|---|---|---|---|---|---|---|"] + rows + [""]


def plot_benchmark(groups, textures, benchmark, controllers, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, axes = plt.subplots(len(groups), 2, figsize=(13, 3.2 * len(groups)), sharey=True,
                                squeeze=False)
    width = 0.8 / len(controllers)
    for panel_row, group in zip(axes, groups):
        shown = [t for t in textures if (group, t) in benchmark]
        for panel, level in zip(panel_row, ("0", "1")):
            for index, controller in enumerate(controllers):
                x, rate, low, high = [], [], [], []
                for position, texture in enumerate(shown):
                    result = benchmark[(group, texture)].get(controller)
                    if result is None or result[1].get(level, (0,))[0] == 0:
                        continue
                    ran, passed, _ = result[1][level]
                    interval = wilson(passed, ran)
                    x.append(position + (index - (len(controllers) - 1) / 2) * width)
                    rate.append(100 * passed / ran)
                    low.append(100 * (passed / ran - interval[0]))
                    high.append(100 * (interval[1] - passed / ran))
                panel.bar(x, rate, width, yerr=[low, high], capsize=2,
                          label=CONTROLLER_TITLES.get(controller, controller))
            panel.set_xticks(range(len(shown)))
            panel.set_xticklabels(shown, rotation=35, ha="right", fontsize=8)
            panel.set_title(f"{GROUP_TITLES.get(group, group)}, level {LEVEL_NAMES[level]}", fontsize=10)
            panel.set_ylim(0, 102)
            panel.grid(True, axis="y", alpha=0.3)
        panel_row[0].set_ylabel("converged (%), 95 % interval")
    axes[0][0].legend(loc="lower left", fontsize=8)
    save_figure(figure, path, 100)


def save_figure(figure, path, dpi):
    """Lays out and writes a matplotlib figure under a temporary name, then renames it into place."""
    import matplotlib.pyplot as plt
    figure.tight_layout()
    temporary = path + ".partial.png"
    figure.savefig(temporary, dpi=dpi)
    plt.close(figure)
    os.replace(temporary, path)


def ordered_controllers(benchmark, order):
    """The controllers present in a {key: {controller: ...}} benchmark: those of `order` first, in its
    order, then the others by name."""
    present = {c for by_controller in benchmark.values() for c in by_controller}
    return [c for c in order if c in present] + sorted(present - set(order))


def first_sweep(benchmark):
    """The sweep.json of one folder of a {key: {controller: (sweep.json, ...)}} benchmark."""
    return next(iter(next(iter(benchmark.values())).values()))[0]


def figure_paths(out_path, name):
    """(the path of docs/sweeps/NAME beside the page at out_path, created; that path relative to the
    page)."""
    path = os.path.join(os.path.dirname(os.path.abspath(out_path)), "sweeps", name)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    return path, os.path.relpath(path, os.path.dirname(out_path))


def texture_section(folder, out_path, root):
    """The markdown lines of the texture benchmark, and writes its figure beside the output as
    sweeps/textures.png. No lines when the folder holds no finished sweep."""
    benchmark = read_benchmark(folder)
    if not benchmark:
        return []
    groups = [g for g in GROUP_TITLES if any(key[0] == g for key in benchmark)]
    textures = sorted({key[1] for key in benchmark})
    controllers = ordered_controllers(benchmark, CONTROLLER_ORDER)
    sweep = first_sweep(benchmark)
    most_starts = max(s["trials"] for by_controller in benchmark.values()
                      for s, _ in by_controller.values()) // 2
    figure_path, relative_figure = figure_paths(out_path, "textures.png")
    plot_benchmark(groups, textures, benchmark, controllers, figure_path)
    lines = [
        "", "## Texture benchmark (`tools/run_texture_benchmark.sh`)", "",
        f"The convergence sweep's two hardest levels (level 3: 66–88 mm, 28.2–37.6°; level 4: 88–110 mm, "
        f"37.6–47°; `{sweep['spec_path']}` with `--set sweep.levels=2` and those ranges) on every texture "
        f"of `textures/` (textures/README.md: what each one is and its licence), `--seed {sweep['seed']}`, "
        f"up to {most_starts} starts a level (n: the reachable ones of each row), every controller on the "
        "same draws. "
        "Controllers: *PVS* is classical photometric visual servoing (the sharp image only, L at the current "
        "image, no registered start); *LWT-PVS (default)* pvsim's default controller: a registered start "
        "(a global registration of the start image with I* and a pose-based move to the registered pose, "
        "docs/registration.md), then the Gaussian scale space from σ = 4 px, L the mean of the current and "
        "desired images'; *PVS, default pipeline* the same with the pixels as features (`features.type: "
        "pvs`); *LWT-PVS, stages only* the default's scale space alone, from its first stage "
        "(`schedule.registration: false`). The stages-only variants: *ViSP's gains* with `control.gains: "
        "visp`; *normalised coarse stages* with `schedule.normalize_contrast: true` (a zero-mean normalised "
        "cost at the blurred stages); *estimated depth* with `features.depth: estimated` (the target plane "
        "estimated online from the images and the commanded steps, docs/method.md); *rendered depth* with "
        "the renderer's true depth in L (`features.depth: rendered`: what a perfect depth gives, which a "
        "camera does not have). A dash: not run. Varying light: the thesis-variation preset with quintic illumination compensation for "
        "every controller. Rate in % (95 % Wilson interval) over the reachable starts, n per level; "
        "*iter. / s* is the median number of iterations and the median wall time (s, per episode, the "
        "sweep's own clock: two episodes at a time on the 2-core machine, under the load of the day) of the "
        "passed episodes at both levels. The sweep folders "
        f"are under `{os.path.relpath(folder, root)}/<mode>-<light>-<texture>/<controller>/`, each "
        "trials.csv with every episode's drawn offset and outcome; "
        "[sweeps.md](sweeps.md#what-a-trial-draws) gives the `pvsim run` line that repeats one episode. "
        "Why starts fail where they do (a periodic pattern's aliases, a few details on a uniform field, a "
        "view that holds too little for the varying light's bounds), measured: "
        "[registration.md](registration.md#where-it-does-not-help).",
        "", f"![texture benchmark]({relative_figure})", "",
    ]
    for group in groups:
        lines += [f"**{GROUP_TITLES.get(group, group)}**", ""]
        lines += group_table(group, textures, benchmark, controllers)
        lines.append("")
        if group.startswith("dynamic-"):
            lines += same_start_table(folder, group, textures)
    return lines
