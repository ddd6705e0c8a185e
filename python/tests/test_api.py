"""The Python API against the command line and the physics: laws, images, errors, memory, threads."""

import json
import math
import pathlib
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from PIL import Image

import pvsim
from bench import drive, drive_in_threads
from numpy_pvs_law import run_numpy_law

SMALL_PVS = "scenes/cases/small-pvs-camera.yaml"


def cli(binary, *arguments):
    return subprocess.run([binary, *arguments], capture_output=True, text=True, check=False)


def rotation_xyz(degrees):
    """Rx(rx) Ry(ry) Rz(rz) (docs/conventions.md#start-offsets, rotation: rxyz)."""
    rx, ry, rz = np.radians(degrees)
    cx, sx, cy, sy, cz, sz = (math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry),
                              math.cos(rz), math.sin(rz))
    return (np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
            @ np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
            @ np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]]))


def test_numpy_law_reaches_the_builtin_laws_final_pose():
    spec = pvsim.load_spec(SMALL_PVS)
    builtin = pvsim.run(spec)
    numpy_law = run_numpy_law(spec)
    assert builtin["outcome"] == "converged"
    assert numpy_law["outcome"] == builtin["outcome"]
    assert numpy_law["iterations"] == builtin["iterations"]
    np.testing.assert_allclose(numpy_law["final_error"]["translation_mm"],
                               builtin["final_error"]["translation_mm"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(numpy_law["final_error"]["rotation_deg"],
                               builtin["final_error"]["rotation_deg"], rtol=0, atol=1e-6)


def test_stepping_with_the_builtin_law_logs_what_pvsim_run_logs(pvsim_binary, tmp_path):
    result = cli(pvsim_binary, "run", SMALL_PVS, "--out", str(tmp_path / "run"), "--quiet")
    assert result.returncode == 0, result.stderr
    with pvsim.Episode(pvsim.load_spec(SMALL_PVS)) as ep:
        ep.reset()
        steps = 0
        while ep.step()[1] is None:
            steps += 1
        assert steps + 1 == ep.result()["iterations"]
        assert ep.log_csv() == (tmp_path / "run" / "log.csv").read_text()


def test_run_writes_the_run_directory_pvsim_run_writes(pvsim_binary, tmp_path):
    spec = pvsim.load_spec(SMALL_PVS, set={"stop.max_iterations": 20})
    summary = pvsim.run(spec, out=str(tmp_path / "api"))
    result = cli(pvsim_binary, "run", SMALL_PVS, "--set", "stop.max_iterations=20", "--out",
                 str(tmp_path / "cli"), "--quiet")
    assert result.returncode == 1, result.stderr  # max_iterations: ran, not passed
    assert summary["outcome"] == "max_iterations" and summary["iterations"] == 20
    assert summary["out_dir"] == str(tmp_path / "api")
    for name in ("log.csv", "spec.yaml"):
        assert (tmp_path / "api" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    written = json.loads((tmp_path / "api" / "summary.json").read_text())
    assert written["final_error"] == summary["final_error"]


def test_observed_image_is_the_image_pvsim_render_writes(pvsim_binary, tmp_path):
    # Both with the spec's point-spread function (camera.psf_sigma_px, 2 px): what the servo sees.
    png = tmp_path / "start.png"
    result = cli(pvsim_binary, "render", SMALL_PVS, "--pose", "start", "--out", str(png))
    assert result.returncode == 0, result.stderr
    written = np.asarray(Image.open(png))
    with pvsim.Episode(pvsim.load_spec(SMALL_PVS)) as ep:
        ep.reset()
        image = ep.observe()["image"]
        assert image.dtype == np.float32 and image.shape == written.shape == (240, 320)
        # pvsim render rounds the double image to 8 bits (cv::Mat::convertTo, half to even); the
        # float32 copy can only land on the other side of a tie, i.e. within 1e-4 of k + 0.5.
        tie = np.abs(image - np.floor(image) - 0.5) < 1e-4
        assert np.array_equal(np.rint(image)[~tie], written[~tie])
        assert np.all(np.abs(image - written) <= 0.5 + 1e-4)
        assert tie.mean() < 0.01
        assert np.array_equal(ep.render("start"), image)


def test_render_at_a_pose_matches_the_episodes_own_image():
    with pvsim.Episode(pvsim.load_spec(SMALL_PVS)) as ep:
        ep.reset()
        observation = ep.observe()
        assert np.array_equal(ep.render("start"), observation["image"])
        assert np.array_equal(ep.render(observation["camera_pose"]), observation["image"])
        desired = ep.render("desired")
        assert not np.array_equal(desired, observation["image"])


def test_observation_geometry_follows_the_spec():
    spec = pvsim.load_spec(SMALL_PVS)
    with pvsim.Episode(spec) as ep:
        ep.reset()
        observation = ep.observe()
        # frame: object (docs/conventions.md#start-offsets): the target in the start camera is
        # [R(r) | (t_xy, Z* + t_z)].
        rotation = rotation_xyz(spec["start.rotation_deg"])
        translation = np.array(spec["start.translation"]) + [0, 0, spec["target.depth"]]
        height, width = ep.image_shape
        fy = (height / 2) / math.tan(math.radians(spec["camera.fovy_deg"]) / 2)
        cx, cy = (width - 1) / 2, (height - 1) / 2
        normal = rotation[:, 2]
        for u, v in [(40, 30), (160, 120), (280, 200)]:
            ray = np.array([(u - cx) / fy, (v - cy) / fy, 1.0])
            expected = normal @ translation / (normal @ ray)
            assert observation["depth"][v, u] == pytest.approx(expected, abs=1e-3)
        # c*Tc of the start pose: the inverse of c0Tc* = c0To (c*To)^-1 with c*To = [I | (0, 0, Z*)].
        c0_T_o = np.eye(4)
        c0_T_o[:3, :3], c0_T_o[:3, 3] = rotation, translation
        o_T_cstar = np.eye(4)
        o_T_cstar[2, 3] = -spec["target.depth"]
        np.testing.assert_allclose(observation["pose_error"], np.linalg.inv(c0_T_o @ o_T_cstar),
                                   atol=1e-6)
        np.testing.assert_allclose(observation["translation_error_mm"],
                                   observation["pose_error"][:3, 3] * 1e3, atol=1e-9)
        assert observation["time"] == 0.0 and observation["iteration"] == 0
        assert observation["q"].shape == observation["qdot"].shape == (6,)
        features = ep.features()
        n = features["s"].size
        assert features["L"].shape == (n, 6)
        np.testing.assert_array_equal(features["e"], features["s"] - features["s_star"])


@pytest.mark.parametrize("mode,tolerance", [("camera", 1e-6), ("kinematic", 0.02), ("dynamic", 0.3)])
def test_a_callers_twist_moves_the_camera_through_the_motion_mode(mode, tolerance):
    spec = pvsim.load_spec(SMALL_PVS, set={"motion.mode": mode})
    period, steps, speed = spec["control.period"], 10, 0.02
    with pvsim.Episode(spec) as ep:
        ep.reset()
        w_T_c0 = ep.observe(depth=False)["camera_pose"]
        for _ in range(steps):
            observation, outcome = ep.step([0, 0, speed, 0, 0, 0])  # forward along the optical axis
            assert outcome is None
        c0_T_c = np.linalg.inv(w_T_c0) @ observation["camera_pose"]
        expected = speed * period * steps
        assert observation["time"] == pytest.approx(steps * period)
        assert c0_T_c[2, 3] == pytest.approx(expected, rel=tolerance)
        assert np.linalg.norm(c0_T_c[:2, 3]) <= max(tolerance, 1e-6) * expected
        if mode != "camera":
            assert np.any(observation["qdot"] != 0)


def test_a_bad_spec_raises_input_error_with_the_command_lines_message(pvsim_binary, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("control:\n  lambda: -3\n")
    result = cli(pvsim_binary, "run", str(bad), "--out", str(tmp_path / "run"))
    assert result.returncode == 2
    with pytest.raises(pvsim.InputError) as raised:
        pvsim.load_spec(str(bad))
    assert result.stderr == f"pvsim: {raised.value}\n"
    assert raised.value.file == str(bad) and raised.value.field == "control.lambda"
    assert str(raised.value) == f"{bad}: control.lambda: {raised.value.problem}"
    assert isinstance(raised.value, ValueError)

    result = cli(pvsim_binary, "run", "--set", "control.lamda=5", "--out", str(tmp_path / "run"))
    with pytest.raises(pvsim.InputError) as raised:
        pvsim.load_spec(set={"control.lamda": 5})
    assert result.returncode == 2 and result.stderr == f"pvsim: {raised.value}\n"
    assert raised.value.file == "--set" and "did you mean" in raised.value.problem
    with pytest.raises(pvsim.InputError) as raised:
        pvsim.load_spec(SMALL_PVS).with_set({"motion.mode": "teleport"})
    assert raised.value.field == "motion.mode"
    assert not (tmp_path / "run").exists()


def test_spec_values_and_overrides_read_back():
    spec = pvsim.load_spec(SMALL_PVS, set={"start.translation": np.array([0.02, 0.0, 0.01]),
                                           "control.chatter_damping": True, "seed": 7})
    assert spec["start.translation"] == [0.02, 0.0, 0.01]
    assert spec["control.chatter_damping"] is True and spec.seed == 7
    assert spec["features.type"] == "pvs" and spec["motion.mode"] == "camera"
    assert spec.to_dict()["control"]["gains"] == "visp"
    assert pvsim.load_spec(set=["seed=3"]).seed == 3
    with pytest.raises(KeyError):
        spec["control.nothing"]


def test_a_thousand_resets_keep_the_resident_memory(capsys):
    def resident_mb():
        pages = int(pathlib.Path("/proc/self/statm").read_text().split()[1])
        return pages * 4096 / 2**20

    with pvsim.Episode(pvsim.load_spec(SMALL_PVS)) as ep:
        for _ in range(20):  # warm-up: first-touch buffers, llvmpipe's shader cache
            ep.reset()
        before = resident_mb()
        for _ in range(1000):
            ep.reset()
        growth = resident_mb() - before
    with capsys.disabled():
        print(f"\n  1000 reset() calls: resident memory {before:.1f} MB, grew {growth:+.2f} MB")
    assert growth < 10.0


def test_stepping_releases_the_gil_and_two_episodes_run_in_parallel(capsys):
    spec = pvsim.load_spec(SMALL_PVS, set={"stop.max_iterations": 60})
    episodes = [pvsim.Episode(spec), pvsim.Episode(spec)]

    def drive_flagging(ep, inside):
        ep.reset()
        while True:
            inside[0] = True
            outcome = ep.step()[1]
            inside[0] = False
            if outcome is not None:
                return

    # While a thread is inside step() the main thread keeps waking: the GIL is free there.
    inside = [False]
    worker = threading.Thread(target=drive_flagging, args=(episodes[0], inside))
    wakeups_inside = 0
    worker.start()
    while worker.is_alive():
        time.sleep(0.0005)
        wakeups_inside += inside[0]
    worker.join()
    assert wakeups_inside >= 20

    start = time.perf_counter()
    for ep in episodes:
        drive(ep)
    sequential = time.perf_counter() - start
    parallel = drive_in_threads(episodes)
    logs = [ep.log_csv() for ep in episodes]
    for ep in episodes:
        ep.close()
    with capsys.disabled():
        print(f"\n  two 60-iteration episodes: sequential {sequential:.2f} s, two threads "
              f"{parallel:.2f} s (x{sequential / parallel:.2f}); python/bench.py measures it")
    assert logs[0] == logs[1]
    # Loose, so that a loaded machine cannot fail it: the GIL check above is the proof, bench.py the
    # measurement.
    assert parallel < 2.0 * sequential


def test_episodes_close_and_refuse_use_after():
    ep = pvsim.Episode(pvsim.load_spec(SMALL_PVS, set={"stop.max_iterations": 2}))
    with pytest.raises(RuntimeError, match="reset"):
        ep.step()
    ep.reset(seed=11)
    assert ep.spec.seed == 11
    while ep.step()[1] is None:
        pass
    assert ep.done and ep.result()["outcome"] == "max_iterations"
    with pytest.raises(RuntimeError, match="stopped"):
        ep.step()
    with pytest.raises(ValueError, match="6 real values"):
        ep.reset() or ep.step([1, 2, 3])
    ep.close()
    assert ep.closed
    with pytest.raises(RuntimeError, match="closed"):
        ep.reset()


def test_sweep_returns_the_records_pvsim_sweep_writes(pvsim_binary, tmp_path):
    spec_path = "scenes/sweeps/convergence.yaml"
    result = cli(pvsim_binary, "sweep", spec_path, "--trials", "2", "--seed", "5", "--set",
                 "stop.max_iterations=4", "--out", str(tmp_path / "cli"), "--quiet")
    assert result.returncode == 0, result.stderr
    written = [json.loads(line) for line in (tmp_path / "cli" / "trials.jsonl").read_text().splitlines()]
    records = pvsim.sweep(pvsim.load_spec(spec_path, set={"stop.max_iterations": 4}), trials=2,
                          seed=5)

    def result_of(record):
        return {key: value for key, value in record.items()
                if key not in ("wall_time_s", "timing_ms")}

    key = lambda record: (record["trial"], record["controller"])  # noqa: E731
    assert len(records) == len(written) == 2 * 3
    assert sorted(map(result_of, records), key=key) == sorted(map(result_of, written), key=key)


def test_ctrl_c_stops_a_run_as_it_stops_pvsim_run(tmp_path):
    # No stop rule can end this episode before the signal, however fast the machine: the camera
    # never counts as settled or stalled (thesis1-lwt-camera on its own now ends within a second).
    script = ("import sys, pvsim\n"
              "spec = pvsim.load_spec('scenes/cases/thesis1-lwt-camera.yaml', set={\n"
              "    'stop.min_step_mm': 0, 'stop.min_step_deg': 0,\n"
              "    'stop.stall_window': 1000000, 'stop.max_iterations': 1000000})\n"
              "print('running', flush=True)\n"
              "pvsim.run(spec, out=sys.argv[1])\n")
    run = subprocess.Popen([sys.executable, "-c", script, str(tmp_path / "run")],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert run.stdout.readline() == "running\n"
    time.sleep(1.0)  # into the episode
    run.send_signal(signal.SIGINT)
    _, err = run.communicate(timeout=60)
    assert run.returncode != 0 and err.rstrip().endswith("KeyboardInterrupt"), err
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["outcome"] == "interrupted" and not summary["passed"]
