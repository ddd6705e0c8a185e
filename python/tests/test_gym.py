"""The Gymnasium-style wrapper: the 5-tuple, the spaces, termination and truncation."""

import numpy as np

from numpy_pvs_law import lm_twist
from pvsim_gym import PvsimEnv

SMALL_PVS = "scenes/cases/small-pvs-camera.yaml"


def test_the_numpy_law_through_the_wrapper_converges_and_terminates():
    env = PvsimEnv(SMALL_PVS)
    observation, info = env.reset(seed=0)
    assert env.observation_space.contains(observation)
    assert info["outcome"] is None and info["iteration"] == 0
    rewards = []
    while True:
        action = lm_twist(env.episode.features(), env.spec)
        assert env.action_space.contains(action)
        observation, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        if terminated or truncated:
            break
    env.close()
    assert terminated and not truncated and info["outcome"] == "converged"
    assert rewards[-1] > 10 * rewards[0]  # rewards are -RMS(e): near 0 at the goal
    assert np.linalg.norm(info["translation_error_mm"]) < 0.1


def test_the_iteration_budget_truncates_and_actions_are_clipped():
    env = PvsimEnv(SMALL_PVS, set={"stop.max_iterations": 3})
    env.reset()
    speed = env.spec["control.max_linear_speed"]
    assert env.action_space.high[0] == speed
    for _ in range(3):
        observation, reward, terminated, truncated, info = env.step([10.0, 0, 0, 0, 0, 0])
    assert truncated and not terminated and info["outcome"] == "max_iterations"
    c0_T_c = np.linalg.inv(env.reset()[1]["camera_pose"]) @ info["camera_pose"]
    period = env.spec["control.period"]
    assert abs(c0_T_c[0, 3] - 3 * speed * period) < 1e-9  # clipped to the saturation speed
    sample = env.action_space.sample(np.random.default_rng(1))
    assert env.action_space.contains(sample) and sample.shape == (6,)
    env.close()
