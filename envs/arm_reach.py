"""Two-joint arm reaching in MuJoCo, scored by the jerk of the hand.

Jerk is measured on the hand at every physics step (docs/science.md#measuring-jerk,
docs/science.md#the-two-joint-arm).

The arm is ``envs/assets/arm26.xml`` (constants and closed-form kinematics and dynamics in
:mod:`envs.arm_model`); the reward terms, their weights and the episode draws are those of every
task of the suite (:mod:`envs.reaching`), and the episode metrics those of
:func:`envs.metrics.movement_metrics`.

MuJoCo is imported when the first :class:`ArmReachEnv` is built, not when this module is
imported (``import envs`` registers the ids without loading MuJoCo). Before that first import,
on Linux and when ``MUJOCO_GL`` is unset, :func:`select_gl_backend` sets ``MUJOCO_GL=egl``
(headless rendering; ``osmesa`` when only that library exists).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from envs import arm_model as am
from envs import arm_physics as physics
from envs import arm_render, checks
from envs.arm_config import (  # noqa: F401  (the configuration's names: re-exported)
    AMPLITUDE_RANGE,
    AMPLITUDE_SCALE,
    CONTROL_STEP,
    DURATION,
    HAND_ACCELERATION_LIMIT,
    JOINT_MARGIN,
    JOINT_SPEED_LIMIT,
    MIN_AMPLITUDE,
    OBS_ACTIVATION,
    OBS_AMPLITUDE,
    OBS_HAND_ACCELERATION,
    OBS_HAND_POSITION,
    OBS_HAND_VELOCITY,
    OBS_JOINT_ANGLE,
    OBS_JOINT_VELOCITY,
    OBS_SIZE,
    OBS_STEP_FRACTION,
    OBS_TIME_TO_GO,
    PERTURBATION_FORCE,
    PHYSICS_STEP,
    POSITION_TOLERANCE,
    TARGET_COUNT,
    TARGET_DISTANCE,
    TRAJECTORY_KEYS,
    ArmObservation,
    ArmReachConfig,
    arm_metrics,
    check_reachable,
    decode_observation,
    episode_metric_keys,
    episode_metrics,
    jerk_normaliser,
    segment,
    trajectory_arrays,
)
from envs.arm_render import (  # noqa: F401  (offscreen_renderer, select_gl_backend: re-exported)
    _mujoco,
    offscreen_renderer,
    select_gl_backend,
)
from envs.costs import arm_torque_change_norm, filter_torque_change_factor
from envs.reaching import (  # noqa: F401  (MAX_STEPS: re-exported)
    MAX_STEPS,
    SPEED_TOLERANCE,
    EpisodeMetrics,
    EpisodeTrajectory,
    HorizonSpec,
    RewardWeights,
    control_steps,
    cost_normaliser,
    draw_uniforms,
    reward_term_names,
    step_reward,
)
from envs.variants import Draws

# Entries of the observation that the sanity check bounds: the joint angles and speeds and the
# hand acceleration (every other entry lies within its bounds when these do).
_SANITY_ENTRIES = (
    *range(OBS_SIZE)[OBS_JOINT_ANGLE],
    *range(OBS_SIZE)[OBS_JOINT_VELOCITY],
    *range(OBS_SIZE)[OBS_HAND_ACCELERATION],
)
# The hand's position entries (read one by one: a slice would build a list at every step).
_HAND_X, _HAND_Y = range(OBS_SIZE)[OBS_HAND_POSITION]
# Joint-space inertia M(q2) = M0 + M1 cos q2 (kg m^2) of envs.arm_model, as float globals for
# the kinetic energy that each step's constraint switch computes.
(_M11_0, _M11_1), (_M12_0, _M12_1), _M22 = am.MASS_M11, am.MASS_M12, am.MASS_M22
#: The info key of the jerk term (the terms are named as in every task of the suite).
_JERK_TERM = reward_term_names(3)[0]
#: What ``__init__`` builds from MuJoCo: not copied with the env, rebuilt in a copy.
_MUJOCO_ATTRIBUTES = frozenset(
    {
        "_mujoco",
        "model",
        "data",
        "_act",
        "_ctrl",
        "_sensors",
        "_mocap",
        "_stepper",
        "_advance",
        "_advance_pushed",
        "_renderer",
        "_viewer",
    }
)


def _saturated(command: float, action) -> float:
    """The end of [-1, 1] beyond which ``command`` lies; rejects a non-finite ``action``."""
    if not math.isfinite(command):
        raise ValueError(f"action must be finite (no NaN or inf), got {action!r}")
    return 1.0 if command > 0 else -1.0


# --------------------------------------------------------------------------------------------
# The environment
# --------------------------------------------------------------------------------------------


class ArmReachEnv(HorizonSpec, gym.Env):
    """Reach with the hand of a two-joint arm (MuJoCo) along a straight minimum-jerk path.

    ## Description
    A planar two-joint arm (MotorNet's arm26 skeleton, ``envs/assets/arm26.xml``: upper arm
    0.309 m, forearm 0.333 m, no gravity, joint damping 0.05 N m s/rad) is driven by two
    torque actuators through a first-order activation filter (tau 0.04 s; 25 N m shoulder,
    8 N m elbow at full activation), so the torque and the hand's acceleration are continuous
    and the hand's jerk is finite. MuJoCo integrates it with RK4 at ``physics_step`` (2 ms);
    the action is held over each ``control_step`` (10 ms: 5 physics steps). Each episode asks
    for a reach of the hand from the start posture (shoulder 60 deg, elbow 90 deg; the hand at
    about (-0.134, 0.434) m from the shoulder) to a target in a movement time D (0.5 s). The
    reward scores the hand's integrated squared jerk against the analytic optimum 720 A^2/D^5
    of the straight reach (Flash & Hogan 1985) and the hand's final state, as in the
    point-mass tasks.

    Jerk is measured on the hand in Cartesian space at every physics step from post-step
    states: MuJoCo's hand acceleration a_i (a ``framelinacc`` sensor on the hand site, computed
    by the forward dynamics of each post-step state) gives the mean jerk (a_{i+1} - a_i) / h
    of physics step i, and the step's cost is sum |a_{i+1} - a_i|^2 / h over its physics
    steps. This is the exact integral of |jerk|^2 of the hand motion whose acceleration is
    piecewise linear through the samples; it converges to the integral of the true hand jerk at
    second order in the physics step (``tests/test_arm_env.py`` checks it against 720 A^2/D^5).

    ``model`` and ``data`` are MuJoCo's ``MjModel`` (the XML plus hand and joint sensors) and
    ``MjData``. Each step starts from the forward dynamics that the previous one ended with, so
    code that edits ``data`` between steps must call ``mujoco.mj_forward`` afterwards.

    ## Action Space
    ``Box(-1, 1, (2,), float32)``: the commands (ctrl) of the shoulder and elbow actuators;
    activation ``act`` follows ``tau d(act)/dt = ctrl - act`` and the joint torque is
    ``act * (25, 8)`` N m. Actions outside [-1, 1] are clipped (as MuJoCo's ``ctrlrange``
    would); ``info["clipped_actions"]`` counts the clipped components. A NaN or infinite
    action raises ``ValueError``.

    ## Observation Space
    ``Box(float32)`` of size 15 (slices ``OBS_*`` of this module): joint angles (rad) relative
    to the start posture (60, 90) deg; joint velocities times D (rad); the two activations
    (in [-1, 1]); the hand's position relative to the current target divided by A, its
    velocity times D / A and its acceleration times D^2 / A (the target is at rest; A is the
    episode's initial amplitude); the time to go as a fraction of D (1 at the start, 0 at the
    end of the movement, negative in the hold); the control step as a fraction of D (1/N);
    and A / 0.1 m (constant in an episode: the arm's dynamics are not scale-free, so a policy
    must know the reach's size). :func:`decode_observation` undoes the normalisation. The
    bounds are finite (``ArmReachConfig.observation_bounds``): they follow from the joint
    ranges and the sanity limits below, which a stable simulation never reaches.

    ## Rewards
    ``reward = reward_jerk + reward_terminal + reward_progress`` (the terms of
    :mod:`envs.reaching`):
    - ``reward_jerk = -cost_weight * (integral of |hand jerk|^2 over the step) / (720 A^2/D^5)``
      on every step of the movement window [0, D] (0 in the hold);
    - ``reward_terminal = -terminal_weight * sum_k |x^(k) - target^(k)|^2 (D^k/A)^2`` over the
      hand's position, velocity and acceleration (k = 0, 1, 2), at t = D only;
    - ``reward_progress = progress_weight * (Phi(s') - Phi(s))`` with
      ``Phi = -|hand - target| / A`` and ``Phi = 0`` from t = D on: potential-based shaping,
      which adds the constant ``progress_weight`` to every return and keeps the optimal policy.
    ``info`` carries the three terms, the raw costs of the step ``jerk_cost`` (m^2/s^5) and
    ``torque_change_cost`` (N^2 m^2/s), ``clipped_actions`` and ``unstable``. At the last step
    ``info["metrics"]`` holds the episode's metrics (:func:`envs.metrics.movement_metrics` of
    the hand sampled at the control steps: ``jerk_cost``, ``jerk_ratio``, ``endpoint_error``,
    ``terminal_speed``, ``success``, ``movement_time``, ``peak_speed``, ``peak_speed_ratio``,
    ``max_path_deviation``, ``ldlj``, ``sparc``, ``amplitude``, ``duration``, ``return``, plus
    ``clipped_actions``, ``unstable``, ``torque_change_cost`` and ``torque_change_ratio`` (over
    the episode's least torque change, solved when first read, about 0.3 s per reach) and, in
    the variants, ``jump_time`` or ``perturbation_time`` (s)), a dict of Python floats
    (JSON-serialisable), and ``info["trajectory"]``, a dict of arrays (``t``, ``pos``, ``vel``,
    ``acc``, ``jerk``: the mean jerk over each control step, ``target``; hand, per control step;
    ``max_steps + 1`` rows, NaN after the episode's end); both are computed when first read
    (:class:`envs.reaching.LazyDict`). ``success`` means an endpoint error <=
    ``position_tolerance`` (5 mm) and a terminal speed <= 5% of 1.875 A/D.

    ## Starting State
    At rest (zero velocity and activation) in the start posture. By default the target is one
    of ``target_count`` (8) centre-out targets ``target_distance`` (0.1 m) from the start hand
    position, every 45 deg from 0 deg, drawn uniformly; with ``random_targets=True`` it lies at
    a distance drawn uniformly in ``amplitude_range`` in a uniformly drawn direction. The
    duration is drawn uniformly (in whole control steps) from ``duration_range``. All draws
    come from ``self.np_random`` (:func:`envs.reaching.draw_uniforms`).
    ``reset(options={"start": ..., "target": ..., "duration": ...})`` fixes any of them: hand
    positions (m) relative to the shoulder, a duration (s) <= the longest of
    ``duration_range``; the start posture is then the elbow-flexed inverse kinematics of
    ``start``. The straight path must be reachable and at least 0.01 m long (``ValueError``).

    ## Episode End
    The episode terminates at t = D + ``hold_duration`` (default hold 0 s: it ends at D,
    where the terminal term scores the hand). In a hold, the arm keeps being simulated and
    recorded (``movement_time`` sees it) but every reward term is 0. The episode is truncated
    with ``info["unstable"] = True`` if the simulation becomes unstable: MuJoCo reset the state
    after a warning (NaN, Inf or huge values), a value is not finite, a joint is more than
    ``JOINT_MARGIN`` (1 rad) past its range, a joint is faster than ``JOINT_SPEED_LIMIT``
    (100 rad/s) or the hand accelerates faster than ``HAND_ACCELERATION_LIMIT`` (5000 m/s^2).
    That step's observation is clipped to the bounds (NaN read as 0), its jerk term counts
    only a finite cost, and its terminal term scores the clipped observation.
    ``max_episode_steps`` is the longest episode (longest duration plus hold: 50 steps for the
    registered tasks); the env's ``spec`` (set by ``gym.make``) carries it, and no time limit
    cuts an episode short.

    ## Arguments
    - ``control_step=0.01``: the control step (s), a whole number of physics steps.
    - ``physics_step=0.002``: MuJoCo's time step (s); jerk is measured at it.
    - ``duration_range=(0.5, 0.5)``: movement durations D (s), whole control steps.
    - ``hold_duration=0.0``: time (s) after D that the episode goes on (rewards 0).
    - ``target_distance=0.1``: distance (m) of the centre-out targets from the start hand.
    - ``target_count=8``: number of centre-out targets.
    - ``random_targets=False``: draw targets at a distance in ``amplitude_range`` instead.
    - ``amplitude_range=(0.05, 0.15)``: reach distances (m) of the random targets.
    - ``cost_weight=1.0``, ``terminal_weight=100.0``, ``progress_weight=1.0``: reward
      weights (>= 0).
    - ``position_tolerance=0.005``: success radius (m) around the target.
    - ``target_jump=False``: at a control step drawn uniformly in ``jump_window=(0.1, 0.4)``
      (fractions of D) the target jumps once: the start-target vector rotates about the start
      by an angle drawn from ``jump_angle_range_deg=(30.0, 90.0)``, either sign;
      ``info["target_jumped"]`` is True on that step, the mocap target moves, and
      ``info["metrics"]["jump_time"]`` (s) says when.
      ``jump_probability=1.0``: the fraction of episodes whose target jumps; the others keep
      it (``jump_time`` NaN) and look the same until the jump would have come.
    - ``perturbation=False``: a force on the hand (through ``xfrc_applied`` on the forearm, with
      the torque that moves its point of application to the hand) perpendicular to the
      start-target line, either sign: a trapezoid of ``perturbation_force=4.0`` N that ramps up
      over ``perturbation_ramp=0.02`` s, holds ``perturbation_hold=0.03`` s and ramps down
      (70 ms in all), from a control step drawn in ``perturbation_window=(0.1, 0.5)`` (fractions
      of D); ``info["metrics"]["perturbation_time"]`` (s) says when. Its jerk counts in the cost.
    - ``cost='jerk'``: what the cost term scores: ``'jerk'`` (the hand's jerk, above) or
      ``'torque_change'``: ``reward_torque_change = -cost_weight * (integral of
      |d tau / dt|^2 over the step) / TC*``, the joint torques' rate of change (Uno, Kawato &
      Suzuki 1989; exact for the activation filter) over the least torque change TC* of the
      episode's reach (``envs.costs``, docs/hypotheses.md). Needs no jump or pulse.
    - ``render_mode=None``: ``"rgb_array"`` (headless, MuJoCo's renderer) or ``"human"`` (MuJoCo's
      viewer; needs a display). The frame shows the arm, the target and the hand's path so far.
    - ``width=640``, ``height=480``: frame size (pixels) of ``rgb_array``, at most 640 x 480.

    ## Copies
    The environment pickles, deep-copies and cloudpickles (``gym.make``'s wrappers included).
    A copy is rebuilt from the constructor's arguments (a fresh ``MjModel`` and ``MjData``),
    then given the original's MuJoCo integration state and episode state (the draws, the
    target, the recorded trajectory, the random generator), so it continues the episode
    exactly. The renderer and viewer are not copied (the copy opens its own).

    ## Version History
    - v0: initial version.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 100}

    def __init__(
        self,
        control_step: float = CONTROL_STEP,
        physics_step: float = PHYSICS_STEP,
        duration_range: tuple[float, float] = (DURATION, DURATION),
        hold_duration: float = 0.0,
        target_distance: float = TARGET_DISTANCE,
        target_count: int = TARGET_COUNT,
        random_targets: bool = False,
        amplitude_range: tuple[float, float] = AMPLITUDE_RANGE,
        cost_weight: float = 1.0,
        terminal_weight: float = 100.0,
        progress_weight: float = 1.0,
        position_tolerance: float = POSITION_TOLERANCE,
        target_jump: bool = False,
        jump_window: tuple[float, float] = (0.1, 0.4),
        jump_angle_range_deg: tuple[float, float] = (30.0, 90.0),
        jump_probability: float = 1.0,
        perturbation: bool = False,
        perturbation_force: float = PERTURBATION_FORCE,
        perturbation_window: tuple[float, float] = (0.1, 0.5),
        perturbation_ramp: float = 0.02,
        perturbation_hold: float = 0.03,
        cost: str = "jerk",
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
    ):
        # The constructor's arguments, as given: what a copy is rebuilt from.
        self._init_kwargs = {key: value for key, value in locals().items() if key != "self"}
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.config = ArmReachConfig.from_env_kwargs(self._init_kwargs)
        cfg = self.config
        self._width = checks.integer("width", width, 1, 640)
        self._height = checks.integer("height", height, 1, 480)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / cfg.control_step)}
        self._initialize_spaces()
        self._initialize_simulation()
        self._initialize_task()
        self._renderer = None
        self._viewer = None
        self._needs_reset = True

    def _initialize_spaces(self) -> None:
        """The action and observation spaces, and the bounds that the sanity check reads."""
        low, high = self.config.observation_bounds()
        self.observation_space = spaces.Box(
            low.astype(np.float32), high.astype(np.float32), dtype=np.float32
        )
        self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self._low, self._high = low.tolist(), high.tolist()
        self._sanity_bounds = tuple((i, self._low[i], self._high[i]) for i in _SANITY_ENTRIES)

    def _initialize_task(self) -> None:
        """The configuration's numbers that every episode reads, as Python floats."""
        cfg = self.config
        self._h = cfg.physics_step
        self._half_physics_step = 0.5 * cfg.physics_step
        self._rate = 1.0 / cfg.control_step
        self._start_angles = cfg.start_angles
        weights = cfg.weights
        self._cost_weight = weights.cost_weight
        self._terminal_weight = weights.terminal_weight
        self._progress_weight = weights.progress_weight
        self._start_hand = cfg.start_hand
        self._start_posture = np.asarray(cfg.start_angles)
        self._centre_out_offsets = list(cfg.centre_out_targets() - self._start_hand)
        self._step_range = (
            cfg.steps_for(cfg.duration_range[0]),
            cfg.steps_for(cfg.duration_range[1]),
        )
        self._trajectory_rows = cfg.max_steps + 1
        # Torque change of a control step: sum_i gain_i (ctrl_i - act_i)^2 (envs.costs).
        tau = self.model.actuator_dynprm[:, 0]
        peak = am.max_torque(self.model)
        self._tc_gains = tuple(
            float(t * t * filter_torque_change_factor(c, cfg.control_step))
            for t, c in zip(peak, tau)
        )
        self._scores_torque_change = cfg.cost == "torque_change"
        joints = self.model.jnt_dofadr
        self._damping = float(self.model.dof_damping[joints].mean())
        self._cost_term = f"reward_{cfg.cost}" if self._scores_torque_change else _JERK_TERM

    def _initialize_simulation(self) -> None:
        """MuJoCo's model and data, the views into them that a step reads, the physics path."""
        cfg = self.config
        mujoco = _mujoco()
        self._mujoco = mujoco
        self.model = physics.compile_model(mujoco, cfg.model_path, cfg.physics_step, cfg.substeps)
        self.data = mujoco.MjData(self.model)
        # Views into mjData (stable for the data's lifetime): reading them is a C copy.
        data = self.data
        self._act, self._ctrl, self._sensors = data.act, data.ctrl, data.sensordata
        self._mocap = data.mocap_pos[0]
        # The physics path, chosen once: the fastest stepper that applies to this model (each
        # gives the same numbers); the pushed path runs on the steps of a pulse only.
        self._stepper = physics.stepper(mujoco, self.model, data, cfg.substeps, cfg.start_angles)
        self._advance = self._stepper.advance
        self._advance_pushed = self._stepper.advance_pushed
        self._limits = am.joint_limits().ravel().tolist()
        self._reach_per_speed, self._reach_at_rest = physics.joint_reach_bound(
            self.model, cfg.control_step
        )
        self._constraint_bit = int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        self._toggle_constraints = True
        self._constraints_on = True

    @property
    def max_episode_steps(self) -> int:
        """Control steps of the longest episode (movement plus hold): the horizon."""
        return self.config.max_steps

    # ---- copies ------------------------------------------------------------------------------

    def __getstate__(self) -> dict[str, Any]:
        """Everything but MuJoCo's objects and the views into them, plus MjData's state.

        The state is MuJoCo's integration state (:func:`envs.arm_physics.get_state`); the
        renderer and viewer are not copied.
        """
        state = {
            key: value for key, value in self.__dict__.items() if key not in _MUJOCO_ATTRIBUTES
        }
        state["_mujoco_state"] = physics.get_state(self._mujoco, self.model, self.data)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Rebuild the env from its constructor arguments, then load the episode's state.

        The constraint solver is switched as the original had it before the loaded state's
        forward dynamics are computed, so the copy continues the episode exactly: its next
        steps give the same observations, rewards and infos, bit for bit, as the original's
        (tested).
        """
        state = dict(state)
        mujoco_state = state.pop("_mujoco_state")
        self.__init__(**state["_init_kwargs"])
        self.__dict__.update(state)
        if not self._constraints_on:
            self._switch_constraints(True)
        physics.set_state(self._mujoco, self.model, self.data, mujoco_state)

    # ---- stepping ----------------------------------------------------------------------------

    def step(self, action):
        # The hot path: plain Python floats and cached mjData views; the only arrays made per
        # step are the observation and the sensor reads (the speed is reported in
        # tests/test_arm_env.py's docstring).
        if self._needs_reset:
            raise RuntimeError("call reset() before step(); the episode has ended")
        u0, u1, clipped = self._apply_action(action)
        e0, e1 = self._activation
        g0, g1 = self._tc_gains
        torque_change = g0 * (u0 - e0) ** 2 + g1 * (u1 - e1) ** 2
        forces = self._pulse_forces.get(self._k)
        if self._toggle_constraints:
            self._update_constraints(forces is not None)
        if forces is None:
            squares = self._advance(u0, u1, self._activation, self._ax, self._ay)
        else:
            squares = self._advance_pushed(forces, self._pulse_direction, self._ax, self._ay)
        k = self._k = self._k + 1
        jumped = k == self._jump_step
        if jumped:
            self._target = self._jump_target
            self._mocap[0], self._mocap[1] = self._target
        obs, row = self._observe(k)
        # Sane: MuJoCo did not reset the state (its time restarts at 0), the cost is finite and
        # the joint angles and speeds and the hand acceleration are within bounds (not NaN).
        stable = (
            abs(self.data.time - k * self._control_step) < self._half_physics_step
            and squares < math.inf
        )
        if stable:
            for i, low, high in self._sanity_bounds:
                if not low <= obs[i] <= high:
                    stable = False
                    break
        if not stable:
            obs = np.clip(np.nan_to_num(np.asarray(obs), nan=0.0), self._low, self._high).tolist()
        reward, info = self._reward(obs, squares, torque_change, stable, k)
        info["clipped_actions"] = clipped
        info["unstable"] = not stable
        if clipped:
            self._clipped += clipped
        if stable:
            self._trajectory.append(row)
        if self._jump_step >= 0:
            info["target_jumped"] = jumped
        terminated = stable and k >= self._steps + self._hold_steps
        if terminated or not stable:
            self._end_episode(info, stable)
        observation = np.array(obs, dtype=np.float32)
        if self.render_mode == "human":
            self.render()
        return observation, reward, terminated, not stable, info

    def _apply_action(self, action) -> tuple[float, float, int]:
        """Write ``action``, clipped to [-1, 1], to ctrl; the commands and how many were clipped.

        Raises ``ValueError`` for an action of another size, or with a NaN or infinite command.
        """
        if type(action) is np.ndarray and action.shape == (2,):
            u0, u1 = action.tolist()
        else:
            values = np.asarray(action, dtype=np.float64).ravel().tolist()
            if len(values) != 2:
                raise ValueError(f"action must have 2 components, got {len(values)}")
            u0, u1 = values
        clipped = 0
        if not -1.0 <= u0 <= 1.0:
            u0 = _saturated(u0, action)
            clipped += 1
        if not -1.0 <= u1 <= 1.0:
            u1 = _saturated(u1, action)
            clipped += 1
        ctrl = self._ctrl
        ctrl[0] = u0
        ctrl[1] = u1
        return u0, u1, clipped

    def _update_constraints(self, pushed: bool) -> None:
        """Switch the constraint solver for this control step (see :meth:`_switch_constraints`).

        Off while no joint can reach a limit within the step; on otherwise, and while a pulse
        pushes.
        """
        q1, q2, w1, w2 = self._joint_state
        c2 = math.cos(q2)
        m12 = _M12_0 + _M12_1 * c2
        kinetic = (_M11_0 + _M11_1 * c2) * w1 * w1 + (2.0 * m12 * w1 + _M22 * w2) * w2
        reach = self._reach_per_speed * math.sqrt(max(kinetic, 0.0)) + self._reach_at_rest
        lo1, hi1, lo2, hi2 = self._limits
        clear = not pushed and lo1 + reach < q1 < hi1 - reach and lo2 + reach < q2 < hi2 - reach
        if clear == self._constraints_on:
            self._switch_constraints(clear)

    def _switch_constraints(self, clear: bool) -> None:
        """Switch MuJoCo's constraint solver off (``clear``) or on again.

        The joint limits are the model's only constraints. Far from them the constraint stage
        finds nothing active and returns the unconstrained acceleration, so skipping it changes
        no result (tested bit for bit) and saves about 10% of a physics step. ``step`` keeps
        the solver off while no joint can reach a limit within the control step: the solver
        stays on when the bound of :func:`envs.arm_physics.joint_reach_bound` on how far a
        joint can move (with 2 KE = qd^T M(q) qd) comes within a joint's range, and while a
        pulse pushes.
        """
        options = self.model.opt
        if clear:
            options.disableflags |= self._constraint_bit
        else:
            options.disableflags &= ~self._constraint_bit
        self._constraints_on = not clear

    def terminal_errors(self) -> np.ndarray:
        """The scaled hand errors that the terminal term scores, now, in float64: position
        minus target over A, velocity times D / A, acceleration times D^2 / A (the
        observation's ``OBS_HAND_*`` entries before their float32 cast)."""
        ax, ay, _, px, py, _, vx, vy = self._sensors.tolist()[:8]
        tx, ty = self._target
        inv_a = self._inv_amplitude
        vs = self._duration * inv_a
        acs = self._duration * vs
        errors = [(px - tx) * inv_a, (py - ty) * inv_a, vx * vs, vy * vs, ax * acs, ay * acs]
        return np.array(errors)

    def _observe(self, k: int) -> tuple[list[float], tuple[float, ...]]:
        """Read the simulated state after ``k`` control steps (by ``reset`` and ``step``).

        Returns the observation (the ``OBS_*`` layout) and the trajectory's row: the hand's
        position, velocity and acceleration, its mean jerk since the previous reading
        (x, y each; m, m/s, m/s^2, m/s^3) and the target (m). Keeps the joint state, the
        activations and the hand acceleration, which the next step starts from.
        """
        ax, ay, _, px, py, _, vx, vy, _, q1, q2, w1, w2 = self._sensors.tolist()
        e1, e2 = self._act.tolist()
        self._joint_state = (q1, q2, w1, w2)
        self._activation = (e1, e2)
        tx, ty = self._target
        inv_a = self._inv_amplitude
        duration = self._duration
        vs = duration * inv_a
        acs = duration * vs
        s1, s2 = self._start_angles
        fraction = self._step_fraction
        observation = [
            q1 - s1,  # OBS_JOINT_ANGLE
            q2 - s2,
            w1 * duration,  # OBS_JOINT_VELOCITY
            w2 * duration,
            e1,  # OBS_ACTIVATION
            e2,
            (px - tx) * inv_a,  # OBS_HAND_POSITION
            (py - ty) * inv_a,
            vx * vs,  # OBS_HAND_VELOCITY
            vy * vs,
            ax * acs,  # OBS_HAND_ACCELERATION
            ay * acs,
            1.0 - k * fraction,  # OBS_TIME_TO_GO
            fraction,  # OBS_STEP_FRACTION
            self._amplitude_obs,  # OBS_AMPLITUDE
        ]
        rate = self._rate
        jx = (ax - self._ax) * rate
        jy = (ay - self._ay) * rate
        self._ax = ax
        self._ay = ay
        return observation, (px, py, vx, vy, ax, ay, jx, jy, tx, ty)

    def _reward(
        self, obs: list[float], squares: float, torque_change: float, stable: bool, k: int
    ) -> tuple[float, dict[str, Any]]:
        """The step's reward and an info of its three terms and its jerk (m^2/s^5) and
        torque-change (N^2 m^2/s) costs.

        ``squares`` is the step's sum of squared acceleration differences; only a finite cost
        counts, in the movement window only; ``torque_change`` is the step's torque change.
        The terminal term scores ``obs`` at t = D, or at the step in the movement that went
        unstable. Adds the reward to the return.
        """
        steps = self._steps
        moving = k <= steps
        step_cost = squares / self._h if moving and squares < math.inf else 0.0
        self._cost += step_cost
        if not moving:
            torque_change = 0.0
        self._torque_change += torque_change
        ex = obs[_HAND_X]
        ey = obs[_HAND_Y]
        potential = -math.sqrt(ex * ex + ey * ey) if k < steps and stable else 0.0
        if self._scores_torque_change:
            reward_cost = -self._cost_weight * torque_change / self._tc_norm
        else:
            reward_cost = -self._cost_weight * step_cost / self._cost_norm
        reward_progress = self._progress_weight * (potential - self._potential)
        self._potential = potential
        if k == steps or (moving and not stable):
            vx, vy = obs[OBS_HAND_VELOCITY]
            ax, ay = obs[OBS_HAND_ACCELERATION]
            reward_terminal = -self._terminal_weight * (
                ex * ex + ey * ey + vx * vx + vy * vy + ax * ax + ay * ay
            )
        else:
            reward_terminal = 0.0
        reward = step_reward(reward_cost, reward_terminal, reward_progress)
        self._return += reward
        return reward, {
            self._cost_term: reward_cost,
            "reward_terminal": reward_terminal,
            "reward_progress": reward_progress,
            "jerk_cost": step_cost,
            "torque_change_cost": torque_change,
        }

    def _end_episode(self, info: dict[str, Any], stable: bool) -> None:
        """Add the episode's trajectory and metrics (lazy) to the last step's ``info``."""
        self._needs_reset = True
        trajectory = EpisodeTrajectory(
            TRAJECTORY_KEYS,
            partial(
                trajectory_arrays,
                self._trajectory,
                self._control_step,
                self._trajectory_rows,
            ),
        )
        info["trajectory"] = trajectory
        info["metrics"] = self._metrics(trajectory, stable)

    # ---- reset -------------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        cfg = self.config
        u = draw_uniforms(self.np_random)
        start = self._start_hand
        offset, steps = self._draw_reach(u)
        start_angles = self._start_posture
        if options:
            start, target, steps, start_angles = cfg.reach_from_options(options, offset, steps)
        else:
            target = start + offset
        amplitude = self._set_reach(start, target, steps)
        # The least torque change of this reach (before any jump), solved when first asked
        # for (the metrics are lazy) and kept per reach: at once where the reward needs it.
        self._tc_optimum = partial(
            arm_torque_change_norm,
            tuple(float(a) for a in start_angles),
            tuple(target.tolist()),
            self._duration,
            self._steps,
            self._damping,
        )
        self._tc_norm = self._tc_optimum() if self._scores_torque_change else math.nan
        if cfg.target_jump or cfg.perturbation:
            self._draw_variants(Draws(u), start, target, steps, bool(options))
        self._reset_simulation(start_angles)
        obs = np.array(self._start_recording(), dtype=np.float32)
        info = {
            "start": np.array(start, dtype=np.float64),
            "target": np.array(target, dtype=np.float64),
            "duration": self._duration,
            "amplitude": amplitude,
        }
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _draw_reach(self, u: np.ndarray) -> tuple[np.ndarray, int]:
        """The target's offset (m) from the start and the movement's control steps, drawn."""
        cfg = self.config
        if cfg.random_targets:
            lo, hi = cfg.amplitude_range
            distance = lo + (hi - lo) * float(u[0])
            angle = 2 * math.pi * float(u[1])
            offset = np.array([distance * math.cos(angle), distance * math.sin(angle)])
        else:
            offset = self._centre_out_offsets[
                min(int(u[0] * cfg.target_count), cfg.target_count - 1)
            ]
        n_lo, n_hi = self._step_range
        steps = n_lo + min(int(u[3] * (n_hi - n_lo + 1)), n_hi - n_lo)
        return offset, steps

    def _set_reach(self, start: np.ndarray, target: np.ndarray, steps: int) -> float:
        """Set the episode's reach from ``start`` to ``target`` (m) in ``steps`` control steps.

        Sets the normalisers of the observation and the jerk term, and no jump or push (the
        variants' draws follow). Returns the amplitude A (m).
        """
        cfg = self.config
        duration = steps * cfg.control_step
        amplitude = math.hypot(*(target - start).tolist())
        self._start = start
        self._steps = steps
        self._hold_steps = cfg.hold_steps
        self._duration = duration
        self._control_step = cfg.control_step
        self._step_fraction = 1.0 / steps
        self._inv_amplitude = 1.0 / amplitude
        self._amplitude_obs = amplitude / cfg.amplitude_scale
        self._cost_norm = jerk_normaliser(amplitude, duration)
        self._target = tuple(target.tolist())
        self._jump_step = -1
        self._jump_target = self._target
        self._pulse_forces: dict[int, list[float]] = {}
        self._pulse_step = -1
        self._pulse_direction = (0.0, 0.0)
        return amplitude

    def _start_recording(self) -> list[float]:
        """Zero the episode's counts and sums and record the reset state; its observation."""
        self._needs_reset = False
        self._k = 0
        self._cost = 0.0
        self._torque_change = 0.0
        self._return = 0.0
        self._clipped = 0
        self._potential = -1.0
        self._ax = self._ay = math.nan  # no jerk at the reset
        obs, row = self._observe(0)
        self._trajectory = [row]
        return obs

    def _draw_variants(self, draws: Draws, start, target, steps: int, checked: bool) -> None:
        """The episode's jump and push from its draws (``checked``: the reach came from options)."""
        events = self.config.draw_events(draws, start, target, steps, checked)
        if events.jump_step >= 0:
            self._jump_step, self._jump_target = events.jump_step, events.jump_target
        if events.pulse_step >= 0:
            self._pulse_step, self._pulse_direction = events.pulse_step, events.pulse_direction
            self._pulse_forces = events.pulse_forces

    def _reset_simulation(self, angles: np.ndarray) -> None:
        """MuJoCo's data at rest in the posture ``angles`` (rad), the target shown, solver on."""
        mujoco = self._mujoco
        model, data = self.model, self.data
        mujoco.mj_resetData(model, data)
        data.qpos[:] = angles
        self._mocap[:] = (*self._target, 0.0)
        self._switch_constraints(False)
        mujoco.mj_forward(model, data)

    # ---- episode summary ---------------------------------------------------------------------

    def _trajectory_arrays(self) -> dict[str, np.ndarray]:
        """The current episode's trajectory so far (as ``info["trajectory"]`` at its end)."""
        return trajectory_arrays(self._trajectory, self._control_step, len(self._trajectory))

    def _metrics(self, trajectory: Mapping, stable: bool) -> EpisodeMetrics:
        events = {"target_jump": self._jump_step, "perturbation": self._pulse_step}
        return arm_metrics(
            self.config,
            trajectory,
            np.array(self._start, dtype=np.float64),
            np.array(self._target, dtype=np.float64),
            self._duration,
            (self._cost, self._return, self._clipped, not stable),
            events,
            (self._torque_change, self._tc_optimum),
        )

    # ---- rendering ---------------------------------------------------------------------------

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' or 'human'"
            )
            return None
        if self.render_mode == "rgb_array":
            return arm_render.render_rgb(self)
        return arm_render.render_human(self)

    def close(self) -> None:
        arm_render.close(self)
