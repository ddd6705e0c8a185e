#!/usr/bin/python3
"""Runs pvsim_bench's performance-table benchmarks and prints or rewrites docs/performance.md's table.

One command regenerates the table of docs/performance.md's "The performance table" section: the render,
vision and closed-loop benchmarks and, when the build has it, the ViSP peer (BM_VispPeerIteration),
with medians over repetitions (wall and CPU), the machine, the load average and the date of the run,
and the ratio of the ViSP peer's iteration to pvsim's closed-loop iteration measured in the same run.
Usage:

  tools/perf_table.py [--bench build/tests/pvsim_bench] [--repetitions 5] [--json-out FILE.json]
                      [--no-run FILE.json] [--write [docs/performance.md]]

Without --write it prints the block; --write replaces the block between the page's perf_table
markers and nothing else. --no-run FILE.json tabulates a saved run (this tool's --json-out, or any
`pvsim_bench --benchmark_format=json` output of these benchmarks) instead of running. Run it on an
idle machine: the load average is printed beside the numbers because a loaded one inflates wall times.
"""
import argparse
import datetime
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
BEGIN = "<!-- perf_table: begin"
END = "<!-- perf_table: end -->"

# The table's rows: benchmark, what it measures, the counters of its parts (closed-loop rows: the
# episode's per-iteration medians, in ms), and its target (ms, or None).
ROWS = [
    ("BM_RenderCameraModel/1/0/0",
     "render, wrist camera, as the episode renders: gray with the 2-px PSF, nominal light", None, 1.0),
    ("BM_RenderGrayAndDepth/320/0/2", "render gray + depth, the renderer's defaults", None, None),
    ("BM_RenderGrayAndDepth/320/0/1",
     "render gray + depth, without the uniform-light planes and the front-to-back order", None, None),
    ("BM_RenderGrayAndDepth/320/0/0",
     "render gray + depth, without the coarse plane grid and the culling either", None, None),
    ("BM_VisionPvsCurrent/320",
     "(a) PVS, L at the current image: s, e, L, H, g, LM solve", None, 0.30),
    ("BM_VisionLwtCurrentJ2All/320",
     "(b) LWT-PVS J = 2, all subbands, seven transforms", None, 0.40),
    ("BM_VisionPvsDesired/320", "(c) PVS with L, H fixed at I*", None, None),
    ("BM_ClosedLoopIteration/0",
     "whole closed-loop iteration, LWT-PVS (L at the current image), dynamic mode",
     ("render_ms", "features_ms", "physics_ms"), 2.0),
    ("BM_ClosedLoopIteration/1", "whole closed-loop iteration, PVS, dynamic mode",
     ("render_ms", "features_ms", "physics_ms"), None),
    ("BM_ClosedLoopIteration/3",
     "the default episode as `pvsim run` runs it: LWT-PVS through the scale space, L the mean "
     "½(L + L*), dynamic mode, every iteration to its stop",
     ("render_ms", "features_ms", "physics_ms"), None),
    ("BM_VispPeerIteration/1",
     "ViSP 3.5 peer iteration: vpImageSimulator image, vpFeatureLuminance (L at the current image), "
     "LM step with ViSP's in-place calls, pose update",
     ("image_ms", "features_ms", "control_ms"), None),
    ("BM_VispPeerIteration/0",
     "the same, LM step as ViSP's example writes it (new Lᵀ and 6×N product every iteration)",
     ("image_ms", "features_ms", "control_ms"), None),
]
PVSIM_LOOP = "BM_ClosedLoopIteration/0"
DEFAULT_EPISODE = "BM_ClosedLoopIteration/3"
# The peer the ratio is taken against: ViSP's loop without the example's per-iteration temporaries,
# whose cost depends on the process's malloc history (docs/performance.md, "The ViSP peer").
VISP_PEER = "BM_VispPeerIteration/1"
VISP_EXAMPLE = "BM_VispPeerIteration/0"
RATIO_TARGET = 2.5  # pvsim's iteration at least 2.5× faster than the ViSP peer's
DEFAULT_RATIO_TARGET = 3.0  # the default episode's iteration at least 3× faster than the peer's
TO_MS = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}


def bench_filter():
    """The --benchmark_filter regex that selects exactly the table's rows."""
    names = "|".join(re.escape(name) for name, *_ in ROWS)
    return f"^({names})(/real_time)?$"


def machine_context():
    """CPU model, cores and logical CPUs from /proc/cpuinfo, and nproc (this process's CPUs)."""
    model, cores, logical = "unknown CPU", None, 0
    try:
        with open("/proc/cpuinfo") as cpuinfo:
            for line in cpuinfo:
                key, _, value = line.partition(":")
                key, value = key.strip(), value.strip()
                if key == "model name" and model == "unknown CPU":
                    model = value
                elif key == "cpu cores" and cores is None:
                    cores = value
                elif key == "processor":
                    logical += 1
    except OSError:
        pass
    return {"cpu_model": model, "cpu_cores": str(cores or "?"), "cpu_logical": str(logical or "?"),
            "nproc": str(len(os.sched_getaffinity(0)))}


def build_type(bench):
    """CMAKE_BUILD_TYPE of the build tree that holds the benchmark binary, or "" if not found."""
    folder = os.path.dirname(os.path.abspath(bench))
    for candidate in (folder, os.path.dirname(folder)):
        try:
            with open(os.path.join(candidate, "CMakeCache.txt")) as cache:
                for line in cache:
                    if line.startswith("CMAKE_BUILD_TYPE:"):
                        return line.split("=", 1)[1].strip()
        except OSError:
            continue
    return ""


def run_benchmarks(bench, repetitions, json_out):
    """Runs the table's benchmarks into json_out and adds the run's facts to its context."""
    load_before = os.getloadavg()
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M")
    options = [f"--benchmark_filter={bench_filter()}", f"--benchmark_repetitions={repetitions}",
               # Interleaved repetitions: pvsim and the ViSP peer meet the same load drift.
               "--benchmark_enable_random_interleaving=true"]
    command = [bench] + options + ["--benchmark_display_aggregates_only=true",
                                   f"--benchmark_out={json_out}", "--benchmark_out_format=json"]
    result = subprocess.run(command, stdout=sys.stderr)
    if result.returncode != 0:
        sys.exit(f"perf_table: {bench} exited with {result.returncode}")
    with open(json_out) as file:
        data = json.load(file)
    shown = [os.path.relpath(bench, ROOT)] + options
    shown[1] = shown[1].replace("=", "='", 1) + "'"
    data["context"].update(machine_context(), pvsim_build_type=build_type(bench), date_utc=date,
                           command=" ".join(shown),
                           load_avg_before=" ".join(f"{x:.2f}" for x in load_before),
                           load_avg_after=" ".join(f"{x:.2f}" for x in os.getloadavg()))
    with open(json_out, "w") as file:
        json.dump(data, file, indent=2)


def base_name(run_name):
    return run_name[: -len("/real_time")] if run_name.endswith("/real_time") else run_name


def medians(data):
    """{benchmark: {"wall": ms, "cpu": ms, counter: value, "repetitions": n}} of the table's rows.

    Medians of the repetitions when the JSON holds them, else its median aggregate, else its one run.
    """
    runs, aggregates = {}, {}
    for entry in data.get("benchmarks", []):
        name = base_name(entry.get("run_name", entry["name"]))
        scale = TO_MS[entry.get("time_unit", "ns")]
        values = {key: value for key, value in entry.items() if isinstance(value, (int, float))}
        values["wall"] = entry["real_time"] * scale
        values["cpu"] = entry["cpu_time"] * scale
        if entry.get("run_type") == "aggregate":
            if entry.get("aggregate_name") == "median":
                aggregates[name] = values
        else:
            runs.setdefault(name, []).append(values)
    result = {}
    for name, *_ in ROWS:
        if name in runs:
            keys = set.intersection(*(set(run) for run in runs[name]))
            result[name] = {key: statistics.median(run[key] for run in runs[name]) for key in keys}
            result[name]["repetitions"] = len(runs[name])
        elif name in aggregates:
            result[name] = dict(aggregates[name], repetitions=None)
    return result


def ms(value):
    """A time in ms with about three significant digits."""
    if value < 1:
        return f"{value:.3f} ms"
    return f"{value:.2f} ms" if value < 10 else f"{value:.1f} ms"


def target_cell(value, target):
    if target is None:
        return ""
    return f"≤ {target:g} ms: {'met' if value <= target else 'missed'}"


def machine_line(context, table):
    reps = sorted({row["repetitions"] for row in table.values() if row["repetitions"]})
    what = (f"Medians of {'/'.join(str(n) for n in reps)} repetitions" if reps
            else "The median aggregates")
    date = context.get("date_utc")
    if not date and "date" in context:  # Google Benchmark's own: ISO 8601 with the local offset
        try:
            stamp = datetime.datetime.fromisoformat(context["date"])
            date = stamp.astimezone(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M")
        except ValueError:
            date = context["date"]
    if "cpu_model" in context:
        machine = (f"{context['cpu_model']}, {context['cpu_cores']} cores / "
                   f"{context['cpu_logical']} logical CPUs, nproc {context['nproc']}")
    else:
        machine = f"{context.get('num_cpus', '?')} CPUs (CPU model not recorded in the JSON)"
    if "load_avg_before" in context:
        load = f"load average {context['load_avg_before']} (1, 5, 15 min) before the run"
        if "load_avg_after" in context:
            load += f", {context['load_avg_after']} after"
    elif "load_avg" in context:
        load = "load average " + " ".join(f"{x:.2f}" for x in context["load_avg"]) + " (1, 5, 15 min)"
    else:
        load = "load average not recorded"
    build = context.get("pvsim_build_type")
    build = f", {build} build" if build else ""
    return (f"{what} of `pvsim_bench` (Google Benchmark), {date or 'date not recorded'} UTC, on "
            f"{machine}{build}; {load}.")


def ratio_line(table):
    if PVSIM_LOOP not in table:
        return f"No `{PVSIM_LOOP}` in this run: no ratio to the ViSP peer."
    if VISP_PEER not in table:
        return ("The ViSP peer (`BM_VispPeerIteration`) is not in this run: its build needs ViSP 3.5 "
                "(`PVSIM_WITH_VISP=1 bash tools/setup.sh`).")
    pvsim = table[PVSIM_LOOP]["ms_per_iteration"]
    visp = table[VISP_PEER]["ms_per_iteration"]
    ratio = visp / pvsim
    verdict = "met" if ratio >= RATIO_TARGET else "missed"
    line = (f"pvsim's closed-loop iteration (`{PVSIM_LOOP}`) against the ViSP peer's "
            f"(`{VISP_PEER}`), same run: {ms(visp)} / {ms(pvsim)} = **{ratio:.2f}×** "
            f"(target ≥ {RATIO_TARGET:g}×: {verdict})")
    if VISP_EXAMPLE in table:
        example = table[VISP_EXAMPLE]["ms_per_iteration"]
        line += f"; against the example's own form (`{VISP_EXAMPLE}`) {example / pvsim:.2f}×"
    line += "."
    if DEFAULT_EPISODE in table:
        default = table[DEFAULT_EPISODE]["ms_per_iteration"]
        ratio = visp / default
        verdict = "met" if ratio >= DEFAULT_RATIO_TARGET else "missed"
        line += (f" The default episode's iteration (`{DEFAULT_EPISODE}`) against the same peer: "
                 f"{ms(visp)} / {ms(default)} = **{ratio:.2f}×** "
                 f"(target ≥ {DEFAULT_RATIO_TARGET:g}×: {verdict}).")
    return line


def make_block(data):
    """The generated markdown block (between the markers) for one benchmark JSON."""
    context = data.get("context", {})
    table = medians(data)
    lines = [machine_line(context, table), ""]
    if "command" in context:
        lines += ["```sh", "tools/perf_table.py --write   # runs:", context["command"], "```", ""]
    lines += ["| what (320×240, 10-px border) | benchmark | median wall | median CPU | target |",
              "|---|---|---|---|---|"]
    for name, what, parts, target in ROWS:
        if name not in table:
            continue
        row = table[name]
        if parts:
            wall = row.get("ms_per_iteration", float("nan"))
            shown = ", ".join(f"{part[:-3]} {row[part]:.2f}" for part in parts if part in row)
            cells = [f"{ms(wall)} ({shown})", ""]
        else:
            wall = row["wall"]
            cells = [ms(wall), ms(row["cpu"])]
        lines.append(f"| {what} | `{name}` | {cells[0]} | {cells[1]} | {target_cell(wall, target)} |")
    lines += ["",
              "Closed-loop rows: the median over repetitions of the time per iteration "
              "(`ms_per_iteration`: each episode's median, of 40 iterations or, for the default "
              "episode, all of them), its parts in brackets (ms); they are wall clock only, hence "
              "no CPU column.",
              "",
              ratio_line(table)]
    return "\n".join(lines) + "\n"


def rewrite(path, block):
    """Replaces the block between the perf_table markers of `path`; exits 2 if they are missing."""
    with open(path) as file:
        text = file.read()
    begin = text.find(BEGIN)
    end = text.find(END)
    if begin < 0 or end < begin:
        sys.stderr.write(f"perf_table: {path}: no '{BEGIN} ... -->' ... '{END}' block\n")
        sys.exit(2)
    begin_end = text.index("\n", begin) + 1
    with open(path, "w") as file:
        file.write(text[:begin_end] + block + text[end:])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bench", default=os.path.join(ROOT, "build", "tests", "pvsim_bench"))
    parser.add_argument("--repetitions", type=int, default=5)
    parser.add_argument("--json-out", help="keep the run's JSON here")
    parser.add_argument("--no-run", metavar="FILE.json", help="tabulate a saved run")
    parser.add_argument("--write", nargs="?", const=os.path.join(ROOT, "docs", "performance.md"),
                        metavar="docs/performance.md", help="rewrite the file's perf_table block")
    args = parser.parse_args()
    if args.no_run:
        json_path = args.no_run
    else:
        if not os.access(args.bench, os.X_OK):
            sys.stderr.write(f"perf_table: no benchmark binary {args.bench} (bash tools/setup.sh)\n")
            sys.exit(2)
        json_path = args.json_out or os.path.join(tempfile.mkdtemp(prefix="perf_table_"), "run.json")
        run_benchmarks(args.bench, args.repetitions, json_path)
    try:
        with open(json_path) as file:
            data = json.load(file)
    except (OSError, ValueError) as error:
        sys.stderr.write(f"perf_table: {json_path}: {error}\n")
        sys.exit(2)
    block = make_block(data)
    if args.write:
        rewrite(args.write, block)
    else:
        sys.stdout.write(block)


if __name__ == "__main__":
    main()
