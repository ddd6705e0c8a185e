#!/usr/bin/python3
"""A small comparison plotted with matplotlib: pose error per iteration of three servos on one case.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/compare_laws.py [--out compare.png]

Classical PVS with the built-in Levenberg-Marquardt law, the same features under the numpy law of
numpy_pvs_law.py with Gauss-Newton steps (fixed gains, mu = 0: from this start they drive the camera away,
as the built-in `control.law: gn` does, which is why PVS damps), and pvsim's default LWT-PVS, each from
The small case (docs/cases.md) with a free-flying camera; the figure shows the translation and rotation
error norms per iteration on a log scale.
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend)
import numpy as np  # noqa: E402

import pvsim  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from numpy_pvs_law import lm_twist  # noqa: E402


def trajectory(spec, law=None):
    """(translation norms mm, rotation norms deg, result) of one episode, one entry per iteration."""
    translation, rotation = [], []
    with pvsim.Episode(spec) as ep:
        ep.reset()
        observation, outcome = ep.observe(depth=False), None
        while True:
            translation.append(np.linalg.norm(observation["translation_error_mm"]))
            rotation.append(np.linalg.norm(observation["rotation_error_deg"]))
            if outcome is not None:
                return np.array(translation), np.array(rotation), ep.result()
            twist = None if law is None else law(ep.features(), spec)
            observation, outcome = ep.step(twist)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="compare_laws.png", help="figure to write (PNG)")
    arguments = parser.parse_args()

    pvs = pvsim.load_spec("scenes/cases/small-pvs-camera.yaml")
    runs = {
        "PVS, built-in LM": trajectory(pvs),
        "PVS, numpy Gauss-Newton": trajectory(
            pvs.with_set({"control.gains": "fixed", "control.mu": 0.0}), lm_twist),
        "LWT-PVS (default), built-in": trajectory(pvsim.load_spec(
            "scenes/cases/small-lwt-camera.yaml")),
    }

    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for name, (translation, rotation, result) in runs.items():
        label = f"{name}: {result['outcome']}, {result['iterations']} it."
        left.semilogy(translation, label=label)
        right.semilogy(rotation, label=label)
        print(f"{label}; final |t| = {translation[-1]:.4f} mm, |theta-u| = {rotation[-1]:.5f} deg")
    left.set(xlabel="iteration", ylabel="|t| (mm)", title="translation error")
    right.set(xlabel="iteration", ylabel="|theta-u| (deg)", title="rotation error")
    left.legend(fontsize=8)
    figure.savefig(arguments.out, dpi=120)
    print(f"wrote {arguments.out}")


if __name__ == "__main__":
    main()
