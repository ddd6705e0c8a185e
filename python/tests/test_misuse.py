"""A careless script against the Python API: misuse from two threads raises naming the rule, the
interpreter exits while a thread still steps, and the argument checks match the command line's."""

import random
import subprocess
import sys
import threading

import numpy as np
import pytest

import pvsim

SMALL_PVS = "scenes/cases/small-pvs-camera.yaml"
RULE = "used by one thread at a time"


def cli(binary, *arguments):
    return subprocess.run([binary, *arguments], capture_output=True, text=True, check=False)


@pytest.fixture(scope="module")
def episode():
    spec = pvsim.load_spec(SMALL_PVS, set=["stop.max_iterations=100000",
                                           "stop.stall_window=100000",
                                           "stop.stagnation_window=100000"])
    with pvsim.Episode(spec) as ep:
        ep.reset()
        yield ep


def race(ep, second_call, rounds=200):
    """Steps `ep` on a thread while this one makes `second_call`; the exceptions of both sides."""
    errors = []
    stop = threading.Event()

    def stepper():
        try:
            while not stop.is_set():
                ep.step(np.zeros(6))
        except Exception as error:  # noqa: BLE001 - every kind is looked at below
            errors.append(error)

    thread = threading.Thread(target=stepper)
    thread.start()
    try:
        for _ in range(rounds):
            try:
                second_call()
            except Exception as error:  # noqa: BLE001
                errors.append(error)
            if not thread.is_alive():
                break
    finally:
        stop.set()
        thread.join()
    return errors


@pytest.mark.parametrize("call", ["observe", "features", "render", "step", "result"])
def test_a_call_from_a_second_thread_during_step_raises_naming_the_rule(episode, call):
    calls = {"observe": lambda: episode.observe(depth=False), "features": episode.features,
             "render": lambda: episode.render("desired"), "step": lambda: episode.step(np.zeros(6)),
             "result": episode.result}
    errors = race(episode, calls[call])
    assert errors, "no call ever overlapped a step"
    for error in errors:
        assert isinstance(error, RuntimeError) and RULE in str(error), repr(error)
    assert not episode.done  # zero twists: the episode runs on, its outcome untouched


def test_close_from_a_second_thread_during_step_raises_and_the_episode_lives_on():
    # In a child: a crash there fails this test instead of ending pytest.
    script = f"""
import threading, numpy as np, pvsim
spec = pvsim.load_spec({SMALL_PVS!r}, set=["stop.max_iterations=1000000",
    "stop.stall_window=1000000", "stop.stagnation_window=1000000"])
ep = pvsim.Episode(spec); ep.reset()
stop = threading.Event(); seen = []
def stepper():
    while not stop.is_set():
        try: ep.step(np.zeros(6))
        except RuntimeError as error: seen.append(str(error)); break
thread = threading.Thread(target=stepper); thread.start()
refused = 0
for _ in range(300):
    try:
        ep.close(); break
    except RuntimeError as error:
        assert {RULE!r} in str(error), error
        refused += 1
stop.set(); thread.join()
print("refused", refused, "closed", ep.closed)
"""
    for _ in range(3):
        run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                             timeout=120, check=False)
        assert run.returncode == 0, run.stderr
        refused = int(run.stdout.split()[1])
        assert refused > 0, run.stdout  # close() met a step in progress at least once


def test_the_interpreter_exits_while_a_daemon_thread_steps():
    script = f"""
import threading, numpy as np, pvsim
spec = pvsim.load_spec({SMALL_PVS!r}, set=["stop.max_iterations=1000000",
    "stop.stall_window=1000000", "stop.stagnation_window=1000000"])
episodes = [pvsim.Episode(spec) for _ in range(2)]
started = threading.Event()
def stepper(ep):
    ep.reset()
    started.set()
    while True:
        ep.step(np.zeros(6))
for ep in episodes:
    threading.Thread(target=stepper, args=(ep,), daemon=True).start()
started.wait()
print("exiting")
"""
    for _ in range(4):
        run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                             timeout=120, check=False)
        assert run.returncode == 0 and "exiting" in run.stdout, run.stderr


def test_shards_are_read_as_the_command_line_reads_them(pvsim_binary, tmp_path):
    """A property over generated shard texts: pvsim.sweep refuses exactly those `pvsim sweep`
    refuses (trials=0 makes both stop at their first check past the shard)."""
    spec = pvsim.load_spec(SMALL_PVS)
    generator = random.Random(32)
    shards = ["0/1", "0/1/2", "0/1abc", " 0/1", "+0/1", "-0/1", "1/2", "3/3", "0/", "/1", "01/4",
              "0//1", "4294967296/1", "0/4294967297"]
    shards += ["".join(generator.choice("0123/ab+- ") for _ in range(generator.randint(1, 6)))
               for _ in range(40)]
    for shard in shards:
        with pytest.raises(pvsim.InputError) as raised:
            pvsim.sweep(spec, trials=0, seed=1, shard=shard, out=str(tmp_path / "never"))
        command = cli(pvsim_binary, "sweep", SMALL_PVS, "--trials", "0", "--seed", "1",
                      f"--shard={shard}", "--out", str(tmp_path / "never"))
        assert command.returncode == 2, (shard, command.stderr)
        python_says_shard = "shard" in str(raised.value).split(":")[1]
        cli_says_shard = "--shard" in command.stderr.split(":")[2]
        assert python_says_shard == cli_says_shard, (shard, str(raised.value), command.stderr)
        assert not (tmp_path / "never").exists()


def random_rotation(generator):
    q = np.array([generator.gauss(0, 1) for _ in range(4)])
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def test_render_takes_only_a_rigid_pose(episode):
    generator = random.Random(7)
    desired = episode.observe(depth=False)["camera_pose"]
    for _ in range(20):
        rigid = np.eye(4)
        rigid[:3, :3] = random_rotation(generator)
        rigid[:3, 3] = desired[:3, 3]
        assert episode.render(rigid).shape == tuple(episode.image_shape)
        broken = rigid.copy()
        # An entry of the rotation or of the last row (the translation may be anything finite).
        index = generator.choice([(r, c) for r in range(4) for c in range(4) if c < 3 or r == 3])
        broken[index] = generator.choice([np.nan, np.inf, -np.inf, broken[index] + 0.5])
        with pytest.raises(ValueError, match="rigid|finite|orthonormal"):
            episode.render(broken)
    for bad in [np.zeros((4, 4)), np.full((4, 4), np.nan), np.eye(4) * 2, np.eye(3),
                np.eye(4).astype(complex)]:
        with pytest.raises(ValueError):
            episode.render(bad)


def test_step_takes_only_six_real_values(episode):
    generator = random.Random(11)
    for _ in range(30):
        shape = tuple(generator.randint(1, 6) for _ in range(generator.randint(1, 3)))
        values = np.zeros(shape)
        if shape == (6,):
            continue
        with pytest.raises(ValueError, match="6 real values"):
            episode.step(values)
    for bad in [np.zeros(6, dtype=complex), np.zeros((2, 3)), np.zeros((6, 1)), ["a"] * 6, "abcdef"]:
        with pytest.raises(ValueError, match="6 real values"):
            episode.step(bad)
    episode.step([0, 0, 0, 0, 0, 0])
    episode.step(np.zeros(6, dtype=np.float32))


def test_reset_refuses_the_seeds_load_spec_refuses(episode):
    generator = random.Random(3)
    for seed in [-1, -(2 ** 63)] + [-generator.randint(1, 2 ** 62) for _ in range(5)]:
        with pytest.raises(pvsim.InputError, match="seed: must be >= 0"):
            episode.reset(seed=seed)
        with pytest.raises(pvsim.InputError, match="seed: must be >= 0"):
            pvsim.load_spec(SMALL_PVS, set=[f"seed={seed}"])
    episode.reset(seed=episode.spec.seed)
