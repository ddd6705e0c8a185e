#!/usr/bin/python3
# The spread of the servo's one-frame pose estimate at the goal under camera noise (docs/camera.md).
"""The spread of the servo's one-frame pose estimate at the goal under camera noise.

Usage: python3 tools/noise_pose_spread.py CASE_SPEC [SEEDS] [--set key=value ...]
At the desired pose (no start offset, the sharp stage only) with shot noise at 10 000 e-, read noise
2 gray levels and quantisation, for each seed: delta = -(L^T L)^-1 L^T e, the Gauss-Newton
correction the servo's features give. Prints its standard deviation per axis (mm, deg) over the
seeds, that which sigma_e^2 (L^T L)^-1 predicts, and the weakest direction of L^T L.
Needs the Python module (build/python) and numpy.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build", "python"))
import pvsim  # noqa: E402


def main():
    args = sys.argv[1:]
    extra = [args[i + 1] for i, a in enumerate(args) if a == "--set"]
    plain = [a for i, a in enumerate(args) if a != "--set" and (i == 0 or args[i - 1] != "--set")]
    spec_path = plain[0]
    seeds = int(plain[1]) if len(plain) > 1 else 30
    sets = ["start.translation=[0,0,0]", "start.rotation_deg=[0,0,0]", "schedule.blur_sigma_px=[0]",
            "camera.full_well_e=10000", "camera.read_noise_gray=2", "camera.quantize=true"] + extra
    spec = pvsim.load_spec(spec_path, set=sets)
    deltas, predicted = [], []
    with pvsim.Episode(spec) as episode:
        for seed in range(1, seeds + 1):
            episode.reset(seed=seed)
            features = episode.features()
            L, e = np.asarray(features["L"]), np.asarray(features["e"])
            H = L.T @ L
            deltas.append(-np.linalg.solve(H, L.T @ e))
            predicted.append(np.sqrt(np.mean(e ** 2) * np.diag(np.linalg.inv(H))))
    scale = np.array([1e3] * 3 + [180 / np.pi] * 3)
    print("features", L.shape[0])
    print("std per axis (mm x3, deg x3):", np.round(np.std(deltas, axis=0) * scale, 4))
    print("predicted   (mm x3, deg x3):", np.round(np.mean(predicted, axis=0) * scale, 4))
    eigenvalues, vectors = np.linalg.eigh(H)
    print("weakest direction of L^T L (v, w):", np.round(vectors[:, 0], 3))


if __name__ == "__main__":
    main()
