#!/usr/bin/python3
"""Classical PVS with a Levenberg-Marquardt law written in numpy, driving pvsim step by step.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/numpy_pvs_law.py [SPEC.yaml]

The law of docs/method.md, v = -lambda (H + mu diag(H))^-1 L^T e with H = L^T L, ViSP's gain schedule
(mu drops to 1e-4 from the 90th update of a phase) or fixed gains, and the twist saturation of the
spec: pvsim's built-in law, so both reach the same final pose (tests/test_api.py checks it).
"""

import math
import sys

import numpy as np

import pvsim


def lm_twist(features, spec):
    """The camera twist (v, w) of one Levenberg-Marquardt update from ep.features()."""
    L, e = features["L"], features["e"]
    H = L.T @ L
    mu = spec["control.mu"]
    if spec["control.gains"] == "visp" and features["law_iteration"] >= 90:
        mu = 1e-4
    v = -spec["control.lambda"] * np.linalg.solve(H + mu * np.diag(np.diag(H)), L.T @ e)
    scale = 1.0  # saturation: one factor for the whole twist
    linear, angular = np.linalg.norm(v[:3]), np.linalg.norm(v[3:])
    if linear > spec["control.max_linear_speed"]:
        scale = spec["control.max_linear_speed"] / linear
    if angular * scale > math.radians(spec["control.max_angular_speed_deg"]):
        scale = math.radians(spec["control.max_angular_speed_deg"]) / angular
    return v * scale


def run_numpy_law(spec):
    """Runs one episode of `spec` under lm_twist; returns ep.result()."""
    if spec["control.gains"] not in ("visp", "fixed") or spec["control.law"] != "lm":
        raise ValueError("this example implements lm with visp or fixed gains only")
    with pvsim.Episode(spec) as ep:
        ep.reset()
        outcome = None
        while outcome is None:
            _, outcome = ep.step(lm_twist(ep.features(), spec))
        return ep.result()


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "scenes/cases/small-pvs-camera.yaml"
    result = run_numpy_law(pvsim.load_spec(path))
    error = result["final_error"]
    print(f"{result['outcome']} after {result['iterations']} iterations: "
          f"t = {np.round(error['translation_mm'], 4)} mm, "
          f"theta-u = {np.round(error['rotation_deg'], 5)} deg, passed {result['passed']}")


if __name__ == "__main__":
    main()
