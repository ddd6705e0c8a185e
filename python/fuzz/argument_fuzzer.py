"""A fuzz target of the Python module's argument checks: every input is a byte string decoded into a
sequence of calls (load_spec and with_set with --set lines, spec lookups, Episode.reset, step, render
and observe, sweep), each with values drawn from the bytes: numbers of every size and sign, NaN and
infinities, arrays of the wrong shape, strings that are not keys. Every call must return, or raise one
of the exceptions the API documents: pvsim.InputError with one line, ValueError, TypeError, KeyError,
OverflowError, or RuntimeError with one of the episode's own rules. Anything else (an InternalError
surfacing as RuntimeError, a crash, a hang) is a finding.

  argument_fuzzer.py FILE...           replays each input (the corpus: python/fuzz/corpus/, one ctest
                                       each, label fuzz)
  argument_fuzzer.py --random N [SEED] runs N random inputs and prints the first failing one in hex
"""
import os
import random
import struct
import sys

import numpy as np

import pvsim

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SMALL = os.path.join(ROOT, "scenes", "cases", "small-pvs-camera.yaml")
# Keys of every kind of codec: integers, reals, enums, lists, strings, booleans.
KEYS = ["stop.max_iterations", "stop.stall_window", "control.lambda", "control.mu", "features.type",
        "features.levels", "features.border", "camera.width", "camera.height", "start.translation",
        "start.rotation_deg", "schedule.blur_sigma_px", "schedule.switch_patience", "target.depth",
        "lighting.preset", "seed", "motion.mode", "features.depth", "control.gains", "pass.translation_mm",
        "video.width", "camera.latency_periods", "arm_base.translation", "no.such_key", ""]
# The RuntimeErrors an Episode raises by its own rules; any other RuntimeError is a finding.
EPISODE_RULES = ("call reset() first", "the episode has stopped", "the episode is closed",
                 "used by one thread at a time")
EXPECTED = (pvsim.InputError, ValueError, TypeError, KeyError, OverflowError)


class Reader:
    """Values drawn from the input's bytes, zeros once they run out."""

    def __init__(self, data):
        self.data = data
        self.at = 0

    def take(self, count):
        chunk = self.data[self.at:self.at + count]
        self.at += count
        return chunk + bytes(count - len(chunk))

    def more(self):
        return self.at < len(self.data)

    def byte(self):
        return self.take(1)[0]

    def choice(self, options):
        return options[self.byte() % len(options)]

    def integer(self):
        kind = self.byte() % 4
        if kind == 0:
            return struct.unpack("<b", self.take(1))[0]
        if kind == 1:
            return struct.unpack("<i", self.take(4))[0]
        if kind == 2:
            return struct.unpack("<q", self.take(8))[0]
        return struct.unpack("<q", self.take(8))[0] * 2 ** 64 + 1  # beyond int64

    def real(self):
        kind = self.byte() % 3
        if kind == 0:
            return float(struct.unpack("<h", self.take(2))[0]) / 100.0
        if kind == 1:
            return struct.unpack("<d", self.take(8))[0]  # any double: NaN, inf, 1e308, -0
        return self.choice([float("nan"), float("inf"), -float("inf"), 0.0, -1.0, 1e-300])

    def text(self):
        return self.take(self.byte() % 24).decode("utf-8", "replace")

    def value_text(self):
        kind = self.byte() % 5
        if kind == 0:
            return str(self.integer())
        if kind == 1:
            return repr(self.real())
        if kind == 2:
            return "[" + ", ".join(repr(self.real()) for _ in range(self.byte() % 5)) + "]"
        if kind == 3:
            return self.choice(["pvs", "lwt", "dynamic", "camera", "estimated", "true", "nominal", "{a: 1}"])
        return self.text()

    def set_lines(self):
        return [f"{self.choice(KEYS)}={self.value_text()}" for _ in range(self.byte() % 3)]


def check_raised(error):
    """Re-raises what the API does not document."""
    if isinstance(error, UnicodeError):  # a message that is not UTF-8 (a ValueError to Python)
        raise AssertionError(f"an error message Python cannot decode: {error}") from error
    if isinstance(error, EXPECTED):
        if isinstance(error, pvsim.InputError) and "\n" in str(error).strip():
            raise AssertionError(f"an InputError of more than one line: {error!r}") from error
        return
    if isinstance(error, RuntimeError) and any(rule in str(error) for rule in EPISODE_RULES):
        return
    raise AssertionError(f"undocumented {type(error).__name__}: {error}") from error


def small_spec(reader):
    """A cheap episode spec: the small PVS case, one iteration a run (sweeps stay fast)."""
    return pvsim.load_spec(SMALL, set=["stop.max_iterations=1"] + reader.set_lines())


_episode = None


def episode():
    """One episode for every input (building one renders I*)."""
    global _episode
    if _episode is None:
        _episode = pvsim.Episode(pvsim.load_spec(SMALL, set=["stop.max_iterations=1000000"]))
    return _episode


def twist(reader):
    shape = reader.choice([(6,), (6,), (6,), (5,), (7,), (6, 1), (2, 3), (0,)])
    return np.array([reader.real() for _ in range(int(np.prod(shape)))], dtype=float).reshape(shape)


def pose(reader):
    kind = reader.byte() % 4
    if kind == 0:
        return reader.choice(["desired", "start"])
    if kind == 1:
        return reader.text()
    shape = (4, 4) if kind == 2 else reader.choice([(3, 3), (4,), (4, 5)])
    matrix = np.zeros(shape)
    if matrix.ndim == 2:
        np.fill_diagonal(matrix, 1.0)
        matrix[2, -1] = 0.8  # a camera 0.8 m up the optical axis's way
    flat = matrix.reshape(-1)
    for _ in range(reader.byte() % 4):
        flat[reader.byte() % flat.size] = reader.real()
    return matrix


def bounded_count(value, most):
    """A count the call would accept, made small (a valid million trials would run a million
    episodes); invalid ones (zero, negative, beyond int64) are passed as drawn."""
    return value % most + 1 if 1 <= value <= 1_000_000 else value


def one_call(reader):
    operation = reader.byte() % 8
    if operation == 0:
        pvsim.load_spec(reader.choice([None, SMALL, reader.text()]), set=reader.set_lines())
    elif operation == 1:
        pvsim.load_spec(SMALL).with_set(reader.set_lines())
    elif operation == 2:
        pvsim.load_spec(SMALL)[reader.choice(KEYS + [reader.text()])]
    elif operation == 3:
        episode().reset(seed=reader.choice([None, reader.integer()]))
    elif operation == 4:
        _, outcome = episode().step(reader.choice([None, twist(reader)]))
        if outcome is not None:
            episode().reset()
    elif operation == 5:
        episode().render(pose=pose(reader))
    elif operation == 6:
        episode().observe(depth=bool(reader.byte() % 2))
    else:
        pvsim.sweep(small_spec(reader), trials=bounded_count(reader.integer(), 2),
                    seed=reader.integer(), jobs=bounded_count(reader.integer(), 1),
                    shard=reader.choice(["0/1", "1/2", reader.text(), "0/0", "-1/2", "3/2"]))


def TestOneInput(data):  # noqa: N802 (libFuzzer's name for a target)
    reader = Reader(data)
    calls = 0
    while reader.more() and calls < 16:
        calls += 1
        try:
            one_call(reader)
        except Exception as error:  # every exception goes through check_raised
            check_raised(error)


def main(arguments):
    if arguments and arguments[0] == "--random":
        generator = random.Random(int(arguments[2]) if len(arguments) > 2 else 1)
        for _ in range(int(arguments[1])):
            data = bytes(generator.randrange(256) for _ in range(generator.randrange(1, 96)))
            try:
                TestOneInput(data)
            except AssertionError:
                print(data.hex())
                raise
        return 0
    for path in arguments:
        with open(path, "rb") as f:
            TestOneInput(f.read())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
