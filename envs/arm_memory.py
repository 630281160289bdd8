"""Event features of the arm variants, derived from past observations only.

The arm's observation, like the point mass's, is Markov on the plain reach but not on its
variants: whether the target has already jumped, or where in a force pulse the hand is, cannot
be read off the current observation. :class:`ArmEventMemory` keeps that memory for a policy,
and the ``informed`` agent (``agents.arm_baselines``) acts on the same memory. It reads the
observations and the arm's published model (``envs.arm_model``: kinematics, inverse dynamics,
peak torques and damping) plus the task's published statistics (the pulse's shape); never the
env's state or the actions (the observation holds the activations the actions made).

- A target jump shows as a move of the observed target, the hand's position minus its error
  (forward kinematics of the observed joint angles).
- A push shows as the external force's share of the hand acceleration: the observed hand
  acceleration minus the one the arm model gives for the observed posture, speeds and
  activations (about 1e-5 m/s^2 without a push, while the joints stay off their limits).
  Once its first step is seen, the pulse's published shape gives the share at each coming step.

The features, appended after the arm's observation by :class:`ArmEventFeatures`, per task:

============  ============  ===================================================================
feature       shape         value
============  ============  ===================================================================
``hedge``     2             the reach's unit direction at the start (start to target), until
                            the jump is seen; then 0
``push``      2             the external share of the hand acceleration expected at the coming
                            step, in the observation's units of A/D^2; cancelling it is
                            commanding its negative
``jumped``    1             1 once the jump is seen, else 0
============  ============  ===================================================================

Layout: the arm's observation (``envs.arm_config.OBS_SIZE`` entries), then the per-axis
features (``hedge``, then ``push``), then the global ones (``jumped``), as
``agents.policies.ArmGainPolicy(memory=...)`` reads them.

Importing this module imports neither torch nor MuJoCo.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from envs import arm_model as am
from envs.arm_config import ArmObservation, ArmReachConfig, decode_observation
from envs.memory import MemoryFeatures, event_layout, reach_direction

__all__ = ["ArmEventFeatures", "ArmEventMemory", "external_share"]

#: External share of the hand acceleration that marks a push's start, per newton of the
#: pulse's peak force (m/s^2/N): the first step of the 4 N push gives about 1 m/s^2, the arm
#: model's own mismatch under smooth commands is below 1e-5 m/s^2.
PUSH_DETECTION = 0.0125
#: Move (m) of the observed target that marks the jump (float32 observations resolve the
#: target to about 1e-7 m; a jump moves it by centimetres).
JUMP_DETECTION = 1e-6
#: Bound (A/D^2) of the ``push`` feature in the observation space: the hand acceleration's.
PUSH_BOUND = 1.25e5


def external_share(obs: ArmObservation, max_torque: np.ndarray, damping: float) -> np.ndarray:
    """The external force's share of the observed hand acceleration (B, 2), m/s^2: observed
    minus the arm model's for the observed posture, speeds and activations (peak torques
    ``max_torque`` (2,) N m, joint damping ``damping`` N m s/rad)."""
    q, qd = obs.joint_angle, obs.joint_velocity
    bias = am.inverse_dynamics(q, qd, np.zeros_like(q), damping=damping)
    torque = obs.activation * max_torque
    qdd = np.linalg.solve(am.mass_matrix(q), (torque - bias)[..., None])[..., 0]
    return obs.hand_acceleration - am.hand_acceleration(q, qd, qdd)


class ArmEventMemory:
    """The event memory of ``rows`` arm episodes run side by side (rows of a batch).

    :meth:`observe` takes each row's observation (B, obs) and returns its features (B, F). A row
    starts afresh at an observation with time to go 1 (an episode's first). Met mid-episode
    without the previous step (a gap), it takes the jump as seen, and a push under way then as
    starting at that step.
    Observing the same step twice answers the same. :meth:`act` takes the actions and ignores
    them (the activations they make are observed), so the memory fits any agent's loop.

    ``max_torque`` (N m, (2,)) and ``damping`` (N m s/rad) default to the arm model's
    (``envs.arm_model``); an agent that reads them from the compiled model passes its own.
    """

    def __init__(
        self,
        config: ArmReachConfig,
        rows: int,
        max_torque: np.ndarray | None = None,
        damping: float | None = None,
    ):
        if int(rows) < 1:
            raise ValueError(f"rows must be >= 1, got {rows!r}")
        self.config = config
        self.rows = int(rows)
        self.blocks, self.globals = event_layout(config)  # the point mass's, per variant
        self.max_torque = am.max_torque() if max_torque is None else np.asarray(max_torque)
        self.damping = am.JOINT_DAMPING if damping is None else float(damping)
        pulse = config.perturbation
        if pulse:
            self.detection = PUSH_DETECTION * pulse.force
            h = config.control_step
            count = int(np.ceil(pulse.duration / h - 1e-9)) + 2
            self.pulse_shape = np.array([pulse.force_at(j * h) for j in range(count)])
        rows = self.rows
        self.k = np.full(rows, -2, dtype=np.int64)  # the step each row was last observed at
        self.first_target = np.zeros((rows, 2))
        self.reach = np.zeros((rows, 2))
        self.jumped = np.zeros(rows, dtype=bool)
        self.push_start = np.full(rows, -1, dtype=np.int64)  # -1: no push seen

    @property
    def size(self) -> int:
        """The number of features a row gets."""
        return 2 * len(self.blocks) + len(self.globals)

    def bounds(self) -> np.ndarray:
        """Finite bounds (F,) on |feature|."""
        out = []
        for name in self.blocks:
            out += [1.0, 1.0] if name == "hedge" else [PUSH_BOUND, PUSH_BOUND]
        out += [1.0] * len(self.globals)
        return np.asarray(out, dtype=np.float64)

    def observe_decoded(self, obs: ArmObservation, rows: np.ndarray | None = None) -> dict:
        """Update the rows' memory from decoded observations; the features by name, in SI
        units for ``push`` (m/s^2): ``{"hedge": (B, 2), "push": (B, 2), "jumped": (B,)}``
        (the task's features only)."""
        rows = np.arange(self.rows) if rows is None else np.asarray(rows, dtype=np.int64)
        if len(rows) != len(obs.steps):
            raise ValueError(f"{len(obs.steps)} observations for {len(rows)} rows")
        k = obs.steps - obs.steps_left
        first = obs.steps_left == obs.steps
        again = self.k[rows] == k
        follows = ((self.k[rows] == k - 1) | again) & ~first
        gap = ~follows & ~first
        out = {}
        if self.config.target_jump:
            target = am.forward_kinematics(obs.joint_angle) - obs.hand_error
            start, missed = rows[first], rows[gap]
            self.first_target[start] = target[first]
            self.reach[start] = reach_direction(obs.hand_error[first])
            self.jumped[start] = False
            self.jumped[missed] = True
            self.reach[missed] = 0.0
            moved = np.abs(target - self.first_target[rows]).max(axis=1) > JUMP_DETECTION
            self.jumped[rows[follows & moved & ~first]] = True
            jumped = self.jumped[rows]
            out["hedge"] = np.where(jumped[:, None], 0.0, self.reach[rows])
            out["jumped"] = jumped.astype(np.float64)
        if self.config.perturbation:
            external = external_share(obs, self.max_torque, self.damping)
            start = self.push_start[rows]
            start = np.where(first | gap | (start > k), -1, start)
            new = (start < 0) & ~first & (np.linalg.norm(external, axis=1) > self.detection)
            start = np.where(new, k, start)
            self.push_start[rows] = start
            # the share at step k + 1 from the one at step k, along the pulse's shape
            index = k - start + 1  # the pulse's step now (its first step showed at ``start``)
            shape = self.pulse_shape
            inside = (start >= 0) & (index + 1 < len(shape))
            now = shape[np.clip(index, 0, len(shape) - 1)]
            coming = shape[np.clip(index + 1, 0, len(shape) - 1)]
            ratio = np.where(inside & (now > 0.0), coming / np.where(now > 0, now, 1.0), 0.0)
            out["push"] = np.where((start >= 0)[:, None], external * ratio[:, None], external)
        self.k[rows] = k
        return out

    def observe(self, observation: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The features (B, F) of the rows' observations (B, obs), after updating their memory
        (``push`` in the observation's units, A/D^2)."""
        obs = decode_observation(self.config, observation)
        named = self.observe_decoded(obs, rows)
        features = []
        for name in self.blocks:
            if name == "hedge":
                features.append(named["hedge"])
            else:
                scale = obs.duration**2 / obs.amplitude
                features.append(named["push"] * scale[:, None])
        for name in self.globals:
            features.append(named[name][:, None])
        return np.concatenate(features, axis=1)

    def act(self, action: np.ndarray, rows: np.ndarray | None = None) -> None:
        """The actions given (ignored: their activations are observed at the next step)."""

    def augment(self, observation: np.ndarray, features: np.ndarray) -> np.ndarray:
        """The observation (B, obs) with the features appended (float32)."""
        return np.concatenate([np.asarray(observation), features], axis=1).astype(np.float32)

    def observation_space(self, space: spaces.Box) -> spaces.Box:
        """The augmented observation's space, from the env's."""
        bounds = self.bounds()
        low = np.concatenate([space.low, -bounds]).astype(np.float32)
        high = np.concatenate([space.high, bounds]).astype(np.float32)
        return spaces.Box(low, high, dtype=np.float32)


class ArmEventFeatures(MemoryFeatures):
    """The arm's observation with the event features of :class:`ArmEventMemory` appended (see
    the module docstring). Rewards, ``info`` and the env's dynamics are untouched:
    ``info["metrics"]`` scores the same movement.

    ``rl_zoo3`` applies it from a hyperparameter block:
    ``env_wrapper: envs.arm_memory.ArmEventFeatures``.
    """

    memory_class = ArmEventMemory
    config_class = ArmReachConfig
    family = "an arm task"
