"""A Gymnasium-style environment over pvsim.Episode that does not need the gymnasium package.

    env = PvsimEnv("scenes/cases/small-pvs-camera.yaml")
    observation, info = env.reset(seed=0)
    while True:
        action = policy(observation)              # camera twist (v, w), camera frame
        observation, reward, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    env.close()

The observation is the wrist camera's gray image (H x W float32 in [0, 255]); the action is the camera
twist (v_x, v_y, v_z in m/s, w_x, w_y, w_z in rad/s, camera frame), clipped to the spec's saturation
speeds and mapped through the arm's Jacobian and the spec's motion mode. The reward is minus the RMS
of the feature error e = s - s* (gray levels for PVS), so it rises to 0 as the image reaches I*.
`terminated` is true when a stop rule other than the iteration budget fired (converged, stalled,
diverged, target lost, ...); `truncated` when stop.max_iterations ran out. `info` holds the outcome
(None while running), the pose error, the joint state and the time.
"""

import math

import numpy as np

import pvsim


class Box:
    """A box-shaped space as Gymnasium's spaces.Box describes it: low, high, shape and dtype."""

    def __init__(self, low, high, shape, dtype):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()

    def contains(self, x):
        """Whether `x` has the space's shape and lies within its bounds."""
        x = np.asarray(x)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    def sample(self, rng=None):
        """A uniform draw from the box (every bound must be finite)."""
        rng = rng if rng is not None else np.random.default_rng()
        return rng.uniform(self.low, self.high).astype(self.dtype)

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


class PvsimEnv:
    """One pvsim episode as a Gymnasium-style environment (reset, step, close; the two spaces)."""

    metadata = {"render_modes": []}

    def __init__(self, spec=None, set=None):
        """`spec`: a pvsim.Spec, a spec path or None (the embedded default); `set`: overrides."""
        if not isinstance(spec, pvsim.Spec):
            spec = pvsim.load_spec(spec, set=set)
        elif set:
            spec = spec.with_set(set)
        self.spec = spec
        self.episode = pvsim.Episode(spec)
        height, width = self.episode.image_shape
        self.observation_space = Box(0.0, 255.0, (height, width), np.float32)
        linear = spec["control.max_linear_speed"]
        angular = math.radians(spec["control.max_angular_speed_deg"])
        self.action_space = Box([-linear] * 3 + [-angular] * 3, [linear] * 3 + [angular] * 3, (6,),
                                np.float64)

    def reset(self, seed=None, options=None):
        """Starts the episode again at its start pose; returns (observation, info)."""
        del options  # no reset options
        self.episode.reset(seed=seed)
        observation = self.episode.observe(depth=False)
        return observation["image"], self._info(observation, None)

    def step(self, action):
        """Applies one camera twist for one control period; returns the Gymnasium 5-tuple."""
        action = np.clip(np.asarray(action, dtype=np.float64).reshape(6), self.action_space.low,
                         self.action_space.high)
        observation, outcome = self.episode.step(action)
        features = self.episode.features()
        reward = -float(np.sqrt(np.mean(features["e"] ** 2)))
        truncated = outcome == "max_iterations"
        terminated = outcome is not None and not truncated
        return observation["image"], reward, terminated, truncated, self._info(observation, outcome)

    def close(self):
        """Frees the episode's renderer and state."""
        self.episode.close()

    @staticmethod
    def _info(observation, outcome):
        return {
            "outcome": outcome,
            "translation_error_mm": observation["translation_error_mm"],
            "rotation_error_deg": observation["rotation_error_deg"],
            "camera_pose": observation["camera_pose"],
            "q": observation["q"],
            "qdot": observation["qdot"],
            "time": observation["time"],
            "iteration": observation["iteration"],
        }
