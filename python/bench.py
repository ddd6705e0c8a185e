#!/usr/bin/python3
"""Benchmark of the Python API against pvsim run's own loop, side by side in one run.

    PYTHONPATH=build/python /usr/bin/python3 python/bench.py [--spec SPEC] [--repetitions N]

For each repetition, in turn: `build/pvsim run SPEC` (the command line; its summary's wall_time_s is the
loop Episode::Run, from the start pose to the outcome, and timing_ms.total the median iteration),
pvsim.run(spec) in this process (the same C++ loop) and an episode stepped from Python with the
built-in law (reset(), then step() until an outcome, each step returning its observation; the median
step() call). Medians over the repetitions and their ratios to pvsim run are printed with the machine's
load; then two episodes one after the other against two threads. Set LP_NUM_THREADS=1 (llvmpipe's
rasteriser threads) to let two threads share the cores.
"""

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import tempfile
import threading
import time

import pvsim

REPO = pathlib.Path(__file__).resolve().parents[1]


def load_average():
    return " ".join(pathlib.Path("/proc/loadavg").read_text().split()[:3])


def cli_summary(binary, spec_path, sets, folder):
    command = [binary, "run", spec_path, "--out", folder, "--quiet"]
    for key, value in sets.items():
        command += ["--set", f"{key}={value}"]
    subprocess.run(command, check=False, cwd=REPO)
    return json.loads((pathlib.Path(folder) / "summary.json").read_text())


def stepped_loop(episode):
    """Loop wall time, iterations, the median step() call and the C++ loop's own median iteration
    within it (timing_ms.total; what the call adds is the binding and the observation), s."""
    steps = []
    start = time.perf_counter()
    episode.reset()
    while True:
        before = time.perf_counter()
        outcome = episode.step()[1]
        steps.append(time.perf_counter() - before)
        if outcome is not None:
            break
    loop = time.perf_counter() - start
    # The last step only renders (the stop rule fires there): left out, as the C++ medians do.
    return (loop, episode.result()["iterations"], statistics.median(steps[:-1]),
            episode.result()["timing_ms"]["total"] / 1e3)


def drive(episode):
    """Runs `episode` from its start to its outcome with the built-in law."""
    episode.reset()
    while episode.step()[1] is None:
        pass


def drive_in_threads(episodes):
    """Drives each episode in a thread of its own; returns the wall time, s."""
    return in_threads([lambda ep=ep: drive(ep) for ep in episodes])


def in_threads(calls):
    """Runs each call in a thread of its own; returns the wall time, s."""
    threads = [threading.Thread(target=call) for call in calls]
    start = time.perf_counter()
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", default="scenes/cases/small-pvs-camera.yaml")
    parser.add_argument("--set", action="append", default=[], help="key=value override")
    parser.add_argument("--repetitions", type=int, default=5)
    parser.add_argument("--binary", default=str(REPO / "build" / "pvsim"))
    arguments = parser.parse_args()
    os.chdir(REPO)
    sets = dict(item.split("=", 1) for item in arguments.set)
    spec = pvsim.load_spec(arguments.spec, set=sets)

    print(f"pvsim {pvsim.__version__}, {arguments.spec} {sets or ''}, {arguments.repetitions} "
          f"repetitions; load average before: {load_average()}")
    loop = {"pvsim run (CLI)": [], "pvsim.run()": [], "Episode.step() from Python": []}
    iteration = {name: [] for name in loop}  # medians of one iteration within each episode
    iteration["  its C++ part"] = []
    iterations = None
    episode = pvsim.Episode(spec)
    with tempfile.TemporaryDirectory() as folder:
        for repetition in range(arguments.repetitions):
            summary = cli_summary(arguments.binary, arguments.spec, sets, f"{folder}/{repetition}")
            iterations = summary["iterations"]
            loop["pvsim run (CLI)"].append(summary["wall_time_s"] / (iterations + 1))
            iteration["pvsim run (CLI)"].append(summary["timing_ms"]["total"] / 1e3)
            summary = pvsim.run(spec)
            loop["pvsim.run()"].append(summary["wall_time_s"] / (summary["iterations"] + 1))
            iteration["pvsim.run()"].append(summary["timing_ms"]["total"] / 1e3)
            seconds, stepped, step_median, cxx_median = stepped_loop(episode)
            iteration["  its C++ part"].append(cxx_median)
            assert stepped == iterations, (stepped, iterations)
            loop["Episode.step() from Python"].append(seconds / (stepped + 1))
            iteration["Episode.step() from Python"].append(step_median)
    episode.close()
    loop_overheads = [step / cxx for step, cxx in zip(iteration["Episode.step() from Python"],
                                                       iteration["  its C++ part"])]
    for title, table in [("episode wall time / (iterations + 1)", loop),
                         ("one iteration (C++: timing_ms.total; Python: a step() call)", iteration)]:
        reference = statistics.median(table["pvsim run (CLI)"])
        print(f"{title}, median of {arguments.repetitions} ({iterations} iterations):")
        for name, values in table.items():
            median = statistics.median(values)
            print(f"  {name:28s} {median * 1e3:7.3f} ms   x{median / reference:.3f} of pvsim run"
                  f"   (min {min(values) * 1e3:.3f}, max {max(values) * 1e3:.3f})")

    print(f"a step() call / its own C++ iteration, same episode: x{statistics.median(loop_overheads):.3f}"
          f" (median of {len(loop_overheads)})")

    # Two episodes one after the other, then in two threads: stepped from Python, and as two whole
    # pvsim.run() calls (C++ throughout), the machine's own parallelism at this moment.
    episodes = [pvsim.Episode(spec), pvsim.Episode(spec)]
    times = {"stepped": ([], []), "pvsim.run()": ([], [])}
    for _ in range(max(3, arguments.repetitions)):
        start = time.perf_counter()
        for ep in episodes:
            drive(ep)
        times["stepped"][0].append(time.perf_counter() - start)
        times["stepped"][1].append(drive_in_threads(episodes))
        start = time.perf_counter()
        pvsim.run(spec)
        pvsim.run(spec)
        times["pvsim.run()"][0].append(time.perf_counter() - start)
        times["pvsim.run()"][1].append(in_threads([lambda: pvsim.run(spec)] * 2))
    for ep in episodes:
        ep.close()
    for name, (sequential, parallel) in times.items():
        s, p = statistics.median(sequential), statistics.median(parallel)
        print(f"two episodes, {name:11s}: one after the other {s:.3f} s, two threads {p:.3f} s "
              f"(median of {len(sequential)}): speed-up x{s / p:.2f}")
    print(f"LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS', 'unset')}")
    print(f"load average after: {load_average()}")


if __name__ == "__main__":
    main()
