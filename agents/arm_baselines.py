"""Baseline agents of the arm tasks: ``min_jerk``, ``feedback``, ``informed``, ``zero`` and
``min_torque_change``.

They drive the real arm from observations and the model file alone (never the environment's
state). Each control step follows one pipeline (docs/science.md#minimum-jerk-movement,
docs/science.md#the-hoff-arbib-feedback-law, docs/science.md#the-two-joint-arm):

1. plan the hand in Cartesian space: the straight minimum-jerk reach (``min_jerk``, planned once
   from the first observation) or the discrete stable Hoff-Arbib law re-planned from the
   observed hand state at every step (``feedback``, :func:`agents.controllers.replanning_control`);
   either gives the hand's position, velocity and acceleration wanted at the next control step;
2. map them to joint angles, velocities and accelerations by the arm's inverse kinematics
   (:func:`envs.arm_model.inverse_kinematics` and the Jacobian);
3. compute the joint torques by the two-link inverse dynamics
   (:func:`envs.arm_model.inverse_dynamics`, with the model file's damping) and add joint-space
   feedback (below), divided by the model file's peak torques: the activations wanted;
4. invert the activation filter: with the command held over the step h, the filter
   ``tau d(act)/dt = ctrl - act`` lands exactly on ``act'`` from ``act`` when
   ``ctrl = (act' - d act) / (1 - d)``, d = exp(-h / tau) (tau read from the model file).

Joint-space feedback: ``min_jerk`` adds ``M(q) (kp (q_plan - q) + kd (qd_plan - qd))`` to the
planned torque, with ``kp = omega^2``, ``kd = 2 omega`` (critically damped, omega
``TRACKING_BANDWIDTH`` rad/s), which keeps the arm on its planned joint path against the small
errors of holding the command over each step (and against pushes, which it rejects in joint
space). ``feedback`` re-plans from the observed state every step, so its plan starts where the
arm is and its tracking error at the current step is zero by construction: its feedback is
the re-planning itself (on the hand's position, velocity and acceleration).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.controllers import replanning_control
from agents.point_baselines import episode_starts, jump_solution
from envs import arm_model as am
from envs.analytic import chain_integrator, min_jerk
from envs.arm_memory import ArmEventMemory, external_share
from envs.arm_reach import ArmObservation, ArmReachConfig, decode_observation
from envs.costs import arm_torque_change_plan

#: Bandwidth (rad/s) of the joint-space tracking feedback of ``min_jerk``.
TRACKING_BANDWIDTH = 20.0


class ArmAgent:
    """Common part: decode observations, joint targets to commands, SB3's ``predict``."""

    name = "base"

    def __init__(self, config: ArmReachConfig):
        import mujoco

        self.config = config
        model = mujoco.MjModel.from_xml_path(config.model_path)
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in am.ACTUATOR_NAMES]
        joints = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in am.JOINT_NAMES]
        self.max_torque = am.max_torque(model)  # N m at act = 1
        self.time_constant = model.actuator_dynprm[ids, 0].copy()  # s
        self.damping = float(model.dof_damping[model.jnt_dofadr[joints]].mean())  # N m s/rad
        self.step = config.control_step
        self.decay = np.exp(-self.step / self.time_constant)  # filter factor over one step
        self.kp = TRACKING_BANDWIDTH**2
        self.kd = 2.0 * TRACKING_BANDWIDTH

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3's interface: actions for one observation (15,) or a batch (B, 15)."""
        observation = np.asarray(observation)
        single = observation.ndim == 1
        decoded = decode_observation(self.config, observation)
        if episode_start is not None:
            episode_start = np.atleast_1d(np.asarray(episode_start, dtype=bool))
        wanted = self.activation_targets(decoded, episode_start)
        command = (wanted - self.decay * decoded.activation) / (1.0 - self.decay)
        actions = np.clip(command, -1.0, 1.0)
        return (actions[0] if single else actions), state

    def activation_targets(self, obs: ArmObservation, episode_start) -> np.ndarray:
        """Activations (B, 2) wanted at the end of the coming control step."""
        raise NotImplementedError

    # ---- shared pieces ---------------------------------------------------------------------

    def joint_targets(self, q_now, hand, hand_vel, hand_acc):
        """(q, qd, qdd) that put the hand at (hand, hand_vel, hand_acc); rows (B, 2).

        Inverse kinematics in closed form (the elbow-flexed branch); a row whose point lies out
        of reach takes one Newton step from the current posture instead.
        """
        try:
            q = am.inverse_kinematics(hand)
        except ValueError:
            q = np.empty_like(hand)
            for i in range(len(hand)):
                try:
                    q[i] = am.inverse_kinematics(hand[i])
                except ValueError:
                    gap = hand[i] - am.forward_kinematics(q_now[i])
                    q[i] = (
                        q_now[i] + np.linalg.lstsq(am.hand_jacobian(q_now[i]), gap, rcond=None)[0]
                    )
        qd = am.joint_velocity_from_hand(q, hand_vel)
        qdd = am.joint_acceleration_from_hand(q, qd, hand_acc)
        return q, qd, qdd

    def torque_to_activation(self, q, qd, qdd) -> np.ndarray:
        return am.inverse_dynamics(q, qd, qdd, damping=self.damping) / self.max_torque

    def tracking_torque(self, q, qd, q_ref, qd_ref) -> np.ndarray:
        """M(q) (kp (q_ref - q) + kd (qd_ref - qd)) (N m), rows (B, 2)."""
        correction = self.kp * (q_ref - q) + self.kd * (qd_ref - qd)
        return np.einsum("bij,bj->bi", am.mass_matrix(q), correction)


class ZeroAgent(ArmAgent):
    """Commands nothing: the arm stays at rest at the start (the floor of the score)."""

    name = "zero"

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        observation = np.asarray(observation)
        actions = np.zeros(observation.shape[:-1] + (2,))
        return actions, state


class MinJerkAgent(ArmAgent):
    """The straight minimum-jerk hand reach, planned from the first observation, tracked.

    At an episode's first step (time to go 1, or ``episode_start``) it plans the hand path
    x(t) = x_i + (x_f - x_i)(10 s^3 - 15 s^4 + 6 s^5) from the observed hand position to the
    observed target over the episode's duration, maps it to joints (inverse kinematics) and
    torques (inverse dynamics) at every control step, and then plays it back, tracking its joint
    path with feedback. It is the feed-forward controller that Hoff & Arbib (1993) turned into
    feedback (docs/science.md#the-hoff-arbib-feedback-law): it does not see target jumps.
    """

    name = "min_jerk"

    def __init__(self, config: ArmReachConfig):
        super().__init__(config)
        self._plans: dict[int, dict[str, np.ndarray]] = {}

    def plan(self, q: np.ndarray, hand_error: np.ndarray, steps: int) -> dict[str, np.ndarray]:
        """Joint path and activations at control steps 0..N (+ the hold) of one reach."""
        start = am.forward_kinematics(q)
        target = start - hand_error
        duration = steps * self.step
        t = self.step * np.arange(steps + self.config.hold_steps + 2)
        pos, vel, acc, _ = min_jerk(start, target, duration, t)
        joint_q, joint_qd, joint_qdd = self.joint_targets(
            np.broadcast_to(q, pos.shape), pos, vel, acc
        )
        return {
            "q": joint_q,
            "qd": joint_qd,
            "act": self.torque_to_activation(joint_q, joint_qd, joint_qdd),
        }

    def activation_targets(self, obs, episode_start):
        rows = len(obs.steps)
        out = np.zeros((rows, 2))
        first = episode_starts(obs.steps_left, obs.steps, episode_start)
        for i in range(rows):
            if first[i] or i not in self._plans:
                self._plans[i] = self.plan(obs.joint_angle[i], obs.hand_error[i], int(obs.steps[i]))
            plan = self._plans[i]
            last = len(plan["q"]) - 1
            k = min(int(obs.steps[i] - obs.steps_left[i]), last)
            feedback = self.tracking_torque(
                obs.joint_angle[i : i + 1],
                obs.joint_velocity[i : i + 1],
                plan["q"][k : k + 1],
                plan["qd"][k : k + 1],
            )[0]
            out[i] = plan["act"][min(k + 1, last)] + feedback / self.max_torque
        return out


class MinTorqueChangeAgent(MinJerkAgent):
    """Uno, Kawato & Suzuki's (1989) reach: the least torque change, planned once, tracked.

    At an episode's first step it solves the minimum torque-change reach of the arm's model
    from the observed posture to the observed target over the episode's duration
    (``envs.hypotheses.arm_torque_change_optimum``: a direct transcription, about 0.3 s, kept
    per reach), and plays its joint path and torques back with :class:`MinJerkAgent`'s
    tracking. It applies to the torque-change tasks, whose cost it minimises.
    """

    name = "min_torque_change"

    def plan(self, q: np.ndarray, hand_error: np.ndarray, steps: int) -> dict[str, np.ndarray]:
        start = am.forward_kinematics(q)
        optimum = arm_torque_change_plan(
            q, start - hand_error, steps * self.step, steps, self.damping
        )
        rows = steps + self.config.hold_steps + 2
        joints = np.zeros((3, rows, 2))
        joints[:, : steps + 1] = optimum.joints
        joints[0, steps + 1 :] = optimum.joints[0, -1]  # at rest on the target
        torque = np.zeros((rows, 2))
        torque[: steps + 1] = optimum.torque
        return {"q": joints[0], "qd": joints[1], "act": torque / self.max_torque}


class FeedbackAgent(ArmAgent):
    """Hoff & Arbib's law in its exact discrete form, re-planned from every observed hand state.

    Each step takes the hand's observed position, velocity and acceleration relative to the
    current target, applies the first jerk of the least-cost piecewise-constant plan that lands
    at rest on the target when the movement time runs out, and commands the hand state that
    jerk gives at the next step (through inverse kinematics, inverse dynamics and the inverted
    filter). It follows target jumps and recovers from pushes. In a hold after the movement it
    holds the target with the joint-space feedback of ``min_jerk``.

    Inverse dynamics knows no external force, so on tasks with pushes (``perturbation``) the
    agent estimates one (a disturbance observer): the observed hand acceleration minus the one
    the arm model gives for the observed posture, speeds and activations is the external
    force's share (to 1e-5 m/s^2 here, whatever command was applied, while the joints stay
    off their limits, whose forces it would count too), and the next
    command subtracts what that share will be at the next step (the same, for ``feedback``).
    So the hand follows the plan, and a push acts on it as on the point mass (through its
    change over each step). Without the observer the plan, which starts from the observed
    acceleration, had the push's share added again at every step (median 41.9 J* on
    ``ArmReach-Perturbed-v0``, against 10.1 with it; 100 held-out episodes). Elsewhere no
    external force acts, and the commands are those of the plain law.
    """

    name = "feedback"

    def __init__(self, config: ArmReachConfig):
        super().__init__(config)
        self.phi, self.gamma = chain_integrator(3, self.step)

    def hand_jerk(self, obs: ArmObservation, state, moving, events) -> np.ndarray:
        """The hand jerk (B, 2) of the coming step: the re-planned law's first move.

        ``state`` is the hand's (error, velocity, acceleration) (3, B, 2), ``moving`` (B,) the
        rows in the movement, ``events`` what :meth:`events` returned.
        """
        jerk = np.zeros((len(obs.steps), 2))
        for left in np.unique(obs.steps_left[moving]):
            chosen = obs.steps_left == left
            jerk[chosen] = replanning_control(3, state[:, chosen], 0.0, self.step, int(left))
        return jerk

    def events(self, obs: ArmObservation) -> dict[str, np.ndarray]:
        """What the agent knows of the rows' events: ``push``, the external force's share of
        the hand acceleration (m/s^2, (B, 2)) it expects at the coming step; for ``feedback``
        the share observed now (on a task with pushes)."""
        if not self.config.perturbation:
            return {}
        return {"push": external_share(obs, self.max_torque, self.damping)}

    def activation_targets(self, obs, episode_start):
        target = am.forward_kinematics(obs.joint_angle) - obs.hand_error
        state = np.stack([obs.hand_error, obs.hand_velocity, obs.hand_acceleration])  # (3, B, 2)
        moving = obs.steps_left >= 1
        events = self.events(obs)  # an episode starts where the time to go is 1
        jerk = self.hand_jerk(obs, state, moving, events)
        # The hand state the jerk gives after one step (exact for the chain of integrators).
        following = np.einsum("ij,jbd->ibd", self.phi, state) + self.gamma[:, None, None] * jerk
        following[:, ~moving] = 0.0  # in the hold: at rest on the target
        commanded = following[2].copy()
        if "push" in events:
            commanded -= events["push"]
        q, qd, qdd = self.joint_targets(
            obs.joint_angle, target + following[0], following[1], commanded
        )
        wanted = self.torque_to_activation(q, qd, qdd)
        if np.any(~moving):
            hold = ~moving
            feedback = self.tracking_torque(
                obs.joint_angle[hold], obs.joint_velocity[hold], q[hold], np.zeros_like(q[hold])
            )
            wanted[hold] += feedback / self.max_torque
        return wanted


class InformedAgent(FeedbackAgent):
    """``feedback`` that also knows the task's published statistics: it hedges before a target
    jump and cancels the rest of a push, from the event memory of the observations
    (:class:`envs.arm_memory.ArmEventMemory`, the one an arm policy with memory reads).

    - ``ArmReach-TargetJump-v0``: until it sees the jump (the target it observes moves), the
      hand's jerk is the point-mass optimum under the task's jump statistics
      (:func:`agents.point_baselines.jump_lq_solution`, in units of the reach, with the
      terminal weight ``HARD_TERMINAL_WEIGHT`` that makes landing at rest a constraint): it
      heads for where the target is expected to be. From the jump on, ``feedback``'s law.
    - ``ArmReach-Perturbed-v0``: the push is a trapezoid of fixed size and timing that starts
      at a control step. Its first step shows in the external share of the hand acceleration;
      from then on the memory knows where in the pulse it is and predicts the share at each
      coming step from the latest one, scaled by the pulse's shape, so the hand keeps to the
      re-planned law and only the unforeseeable first step of the push costs jerk (the floor
      of ``agents.floors.push_onset_floor``).

    The arm's counterpart of the point-mass ``optimal`` (which does both exactly); on the plain
    task it is ``feedback``.
    """

    name = "informed"

    #: Terminal weight of the hedged pre-jump law (landing at rest, as ``feedback`` does).
    HARD_TERMINAL_WEIGHT = 1e6

    def __init__(self, config: ArmReachConfig):
        super().__init__(config)
        self.memory: ArmEventMemory | None = None

    def _hedge(self, steps: int):
        cfg = self.config
        return jump_solution(3, steps, 1.0, self.HARD_TERMINAL_WEIGHT, cfg.target_jump)

    def events(self, obs):
        if not (self.config.target_jump or self.config.perturbation):
            return {}
        rows = len(obs.steps)
        if self.memory is None or self.memory.rows != rows:
            self.memory = ArmEventMemory(self.config, rows, self.max_torque, self.damping)
        return self.memory.observe_decoded(obs)

    def hand_jerk(self, obs, state, moving, events):
        jerk = super().hand_jerk(obs, state, moving, events)
        if "hedge" not in events:
            return jerk
        for i in np.flatnonzero(moving & (events["jumped"] == 0)):
            steps, k = int(obs.steps[i]), int(obs.steps[i] - obs.steps_left[i])
            amplitude, duration = obs.amplitude[i], obs.duration[i]
            scale = np.array([1.0, duration, duration**2])[:, None] / amplitude
            error = state[:, i] * scale  # units of A and D
            gains, offsets, *_ = self._hedge(steps)
            normalised = -gains[k] @ error - offsets[k] * events["hedge"][i]
            jerk[i] = normalised * amplitude / duration**3
        return jerk


ARM_AGENTS = {cls.name: cls for cls in (MinJerkAgent, FeedbackAgent, InformedAgent, ZeroAgent)}
