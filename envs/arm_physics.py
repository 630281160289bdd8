"""MuJoCo side of the two-joint arm task (:class:`envs.arm_reach.ArmReachEnv`).

:func:`compile_model` builds the model that the environment simulates (``arm26.xml`` plus the
hand and joint sensors); :func:`stepper` picks how a control step of physics steps is run and
its hand jerk measured: :class:`FastStepper` (one MuJoCo call for the first physics step and
one for the others, the hand accelerations read back from the sensor's history buffer) or
the plain :class:`Stepper` (one ``mj_step`` call per physics step). Both give the same numbers
bit for bit (``tests/test_arm_env.py``).
:func:`joint_reach_bound` bounds how far a joint can move in a control step (when the
constraint solver may be skipped), and :func:`get_state` / :func:`set_state` copy MuJoCo's
integration state. Importing this module does not import MuJoCo: the functions take it as
an argument.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from envs import arm_model as am

if TYPE_CHECKING:  # pragma: no cover
    import mujoco

# Sensors added to the model, in sensordata order: the hand site's acceleration, position and
# velocity (world frame, 3 each), then the joint angles and joint velocities (2 each).
HAND_SENSORS = ("framelinacc", "framepos", "framelinvel")
JOINT_SENSORS = ("jointpos", "jointvel")
#: The body that the perturbation force is applied to.
FOREARM_BODY = "forearm"
# Lever arm (m) from the forearm's centre of mass to the hand, along the forearm.
_FOREARM_COM_TO_HAND = am.FOREARM_LENGTH - am.FOREARM_COM
#: Margin on the bound of how far a joint can move in a control step (the bound is exact for
#: the continuous dynamics; the margin covers the integrator's error, ~1e-9 relative).
REACH_SAFETY = 1.2


def compile_model(mujoco, path: str, physics_step: float, substeps: int) -> mujoco.MjModel:
    """The MJCF file ``path`` with hand and joint sensors, at ``physics_step``, contacts off.

    Nothing in the model can collide (every geom has contype 0), so disabling contacts
    changes no result; it only skips the empty collision pass. With ``substeps`` > 1 physics
    steps per control step, the acceleration sensor keeps a history of ``substeps`` samples
    (MuJoCo >= 3.3), which :class:`FastStepper` reads.
    """
    spec = mujoco.MjSpec.from_file(path)
    for name in HAND_SENSORS:
        spec.add_sensor(
            name=f"hand_{name}",
            type=getattr(mujoco.mjtSensor, f"mjSENS_{name.upper()}"),
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=am.HAND_SITE,
        )
    for name in JOINT_SENSORS:
        for joint in am.JOINT_NAMES:
            spec.add_sensor(
                name=f"{joint}_{name}",
                type=getattr(mujoco.mjtSensor, f"mjSENS_{name.upper()}"),
                objtype=mujoco.mjtObj.mjOBJ_JOINT,
                objname=joint,
            )
    acceleration = spec.sensors[0]
    if substeps > 1 and hasattr(acceleration, "nsample"):
        acceleration.nsample = substeps  # a history buffer (MuJoCo >= 3.3)
    model = spec.compile()
    model.opt.timestep = physics_step
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return model


def joint_reach_bound(model: mujoco.MjModel, control_step: float) -> tuple[float, float]:
    """(a, b) such that no joint moves more than a sqrt(2 KE) + b (rad) in ``control_step``.

    A joint moves by at most h sqrt(2 KE / lmin) + h^2 |tau| / (2 lmin) in a control step h
    (Coriolis forces do no work and damping only removes energy, so sqrt(2 KE) grows at most
    at |tau| / sqrt(lmin)), with KE the kinetic energy, lmin the smallest eigenvalue of M(q)
    over all postures and |tau| the largest torque; both terms carry the margin
    ``REACH_SAFETY``.
    """
    lowest = am.mass_matrix_lowest_eigenvalue()
    torque = float(np.linalg.norm(am.max_torque(model)))
    h = control_step
    return REACH_SAFETY * h / math.sqrt(lowest), REACH_SAFETY * h * h * torque / (2 * lowest)


# --------------------------------------------------------------------------------------------
# Control steps
# --------------------------------------------------------------------------------------------


class Stepper:
    """One control step of ``substeps`` physics steps of the arm, with the hand's jerk.

    ``advance`` runs one ``mj_step`` call per physics step. mj_step computes the sensors of
    the state it starts from: the hand acceleration of each post-step state inside a control
    step is read from the pre-step sensors of the next mj_step, and a final mj_forward gives
    the last (mj_step leaves the sensors, qacc and actuator_force of the state before the
    step). Every control step thus ends with the forward dynamics of its final state, which
    the next one starts from.

    ``advance`` and ``advance_pushed`` start from the hand acceleration (ax, ay) (m/s^2) of
    the current state and return the sum of the squared differences of the successive hand
    accelerations (m^2/s^4) over the control step, the last one to the final state's. The
    plain loop ignores the command and the activations, which :class:`FastStepper` uses to set
    the activation rate.
    """

    def __init__(self, mujoco, model: mujoco.MjModel, data: mujoco.MjData, substeps: int):
        self._model = model
        self._data = data
        self._mj_step = mujoco.mj_step
        self._mj_forward = mujoco.mj_forward
        # Views into mjData (stable for the data's lifetime): reading them is a C copy.
        self._acceleration = data.sensordata[0:2]
        self._qpos = data.qpos
        forearm = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, FOREARM_BODY)
        self._force = data.xfrc_applied[forearm]
        self._substeps = substeps

    def advance(
        self, u0: float, u1: float, activation: tuple[float, float], ax: float, ay: float
    ) -> float:
        """One control step of the command (u0, u1), already in ``ctrl``."""
        return self._run(None, (0.0, 0.0), ax, ay)

    def advance_pushed(
        self, forces: list[float], direction: tuple[float, float], ax: float, ay: float
    ) -> float:
        """One control step with the perturbation force set before every physics step.

        ``forces`` are the pulse's values (N) at the substeps + 1 physics-step boundaries, along
        the unit vector ``direction``. The force of a physics step is the pulse's value at its
        start; the final forward dynamics use the value at the step's end, so every sampled
        acceleration sees the force at its own time and the first differences are those of
        the continuous pulse.
        """
        return self._run(forces, direction, ax, ay)

    def _run(
        self, forces: list[float] | None, direction: tuple[float, float], ax: float, ay: float
    ) -> float:
        """The physics steps one ``mj_step`` call each, pushed by ``forces`` unless None."""
        model, data = self._model, self._data
        mj_step = self._mj_step
        acceleration = self._acceleration
        squares = 0.0
        for i in range(self._substeps):
            if forces is not None:
                self._apply_force(forces[i], direction)
            mj_step(model, data)
            if i > 0:
                bx, by = acceleration.tolist()
                dx = bx - ax
                dy = by - ay
                squares += dx * dx + dy * dy
                ax = bx
                ay = by
        if forces is not None:
            self._apply_force(forces[-1], direction)
        return self._finish(squares, ax, ay)

    def _finish(self, squares: float, ax: float, ay: float) -> float:
        """Run the final state's forward dynamics; ``squares`` plus the last difference.

        The last difference is that from (ax, ay) to the final state's hand acceleration.
        """
        self._mj_forward(self._model, self._data)
        bx, by = self._acceleration.tolist()
        dx = bx - ax
        dy = by - ay
        squares += dx * dx + dy * dy
        return squares

    def _apply_force(self, force: float, direction: tuple[float, float]) -> None:
        """xfrc_applied on the forearm equivalent to ``force`` N on the hand along ``direction``.

        MuJoCo applies xfrc_applied at the body's centre of mass; the torque r x F, with r the
        lever from the forearm's centre of mass to the hand, moves it to the hand.
        """
        q1, q2 = self._qpos.tolist()
        fx = force * direction[0]
        fy = force * direction[1]
        angle = q1 + q2
        rx = _FOREARM_COM_TO_HAND * math.cos(angle)
        ry = _FOREARM_COM_TO_HAND * math.sin(angle)
        wrench = self._force
        wrench[0] = fx
        wrench[1] = fy
        wrench[5] = rx * fy - ry * fx


class FastStepper(Stepper):
    """A control step as one ``mj_RungeKutta``, one ``mj_step(n - 1)`` and the sensor's history.

    The state's forward dynamics are those of the previous step's final mj_forward (qacc does
    not depend on ctrl; act_dot does, and is set as MuJoCo's filter does), so the first
    physics step is mj_RungeKutta alone; one mj_step call runs the others, and the
    acceleration sensor's history keeps the hand acceleration of every step's start state
    (``history``: the buffer and the offsets of :func:`history_reader`; None for one physics
    step per control step, which reads no samples). Needs the arm's model: first-order filter
    actuators integrated with RK4 (:func:`stepper` checks).
    """

    def __init__(
        self,
        mujoco,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        substeps: int,
        history: tuple[np.ndarray, list[int]] | None,
    ):
        super().__init__(mujoco, model, data, substeps)
        self._rk4 = mujoco.mj_RungeKutta
        self._act_dot = data.act_dot
        self._time_constants = model.actuator_dynprm[:, 0].tolist()
        self._history = history

    def advance(
        self, u0: float, u1: float, activation: tuple[float, float], ax: float, ay: float
    ) -> float:
        model, data = self._model, self._data
        e1, e2 = activation
        act_dot = self._act_dot
        tau1, tau2 = self._time_constants
        act_dot[0] = (u0 - e1) / tau1
        act_dot[1] = (u1 - e2) / tau2
        self._rk4(model, data, 4)
        squares = 0.0
        if self._history is not None:
            buffer, offsets = self._history
            self._mj_step(model, data, self._substeps - 1)
            samples = buffer.tolist()
            if samples[1] != len(offsets):  # MuJoCo reset the data (unstable): no samples
                offsets = ()
                squares = math.inf
            for i in offsets:
                bx = samples[i]
                by = samples[i + 1]
                dx = bx - ax
                dy = by - ay
                squares += dx * dx + dy * dy
                ax = bx
                ay = by
        # The final state's forward dynamics, and the last difference to its acceleration.
        self._mj_forward(model, data)
        bx, by = self._acceleration.tolist()
        dx = bx - ax
        dy = by - ay
        squares += dx * dx + dy * dy
        return squares


def _filters_with_runge_kutta(mujoco, model: mujoco.MjModel) -> bool:
    """Whether the model's actuators are the arm's two filters, integrated with RK4."""
    filters = all(t == mujoco.mjtDyn.mjDYN_FILTER for t in model.actuator_dyntype)
    return (
        filters
        and model.na == model.nu == 2
        and model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    )


def stepper(
    mujoco, model: mujoco.MjModel, data: mujoco.MjData, substeps: int, start_angles
) -> Stepper:
    """The fastest stepper that applies to ``model``; each gives the same numbers bit for bit.

    :class:`FastStepper` for one physics step per control step or where the sensor's history
    can be read (:func:`history_reader`), else the plain :class:`Stepper`.
    """
    if not _filters_with_runge_kutta(mujoco, model):
        return Stepper(mujoco, model, data, substeps)
    if substeps == 1:
        return FastStepper(mujoco, model, data, substeps, None)
    history = history_reader(mujoco, model, data, substeps, start_angles)
    if history is None:
        return Stepper(mujoco, model, data, substeps)
    return FastStepper(mujoco, model, data, substeps, history)


def history_reader(
    mujoco, model: mujoco.MjModel, data: mujoco.MjData, substeps: int, start_angles
) -> tuple[np.ndarray, list[int]] | None:
    """The acceleration sensor's history buffer in ``data``, and where a control step's samples lie.

    MuJoCo (>= 3.3) keeps a sensor's last ``nsample`` values in a ring [tick, cursor, times
    (n), values (n x 3)] whose newest sample sits at ``cursor``; each integration step
    records the value of the state it starts from. A control step's ``substeps`` physics
    steps refill it completely, so the cursor always comes back to slot n - 1 and the
    samples of the post-step states 1..n-1 lie at fixed offsets. Returns (a view of the
    buffer, the offsets of their x components, oldest first), or None where the model has
    no such buffer (older MuJoCo, fewer than 2 substeps) or another layout. The layout is
    checked on scratch data started at ``start_angles``.
    """
    n = substeps
    if not (n >= 2 and model.nhistory > 0 and model.sensor_history[0, 0] == n):
        return None
    start = int(model.sensor_historyadr[0])
    offsets = [2 + n + 3 * ((n + j) % n) for j in range(1, n)]
    # Check the layout on a scratch copy: the samples must be the sensor values that a
    # plain mj_step reports at the start of each physics step.
    scratch = mujoco.MjData(model)
    scratch.qpos[:] = start_angles
    scratch.ctrl[:] = 0.5
    mujoco.mj_forward(model, scratch)
    mujoco.mj_step(model, scratch, n)
    samples = scratch.history[start : start + 2 + 4 * n].tolist()
    plain = mujoco.MjData(model)
    plain.qpos[:] = start_angles
    plain.ctrl[:] = 0.5
    mujoco.mj_forward(model, plain)
    expected = []
    for _ in range(n):
        mujoco.mj_step(model, plain)
        expected.append(plain.sensordata[0:2].tolist())
    if samples[1] != n - 1 or [samples[i : i + 2] for i in offsets] != expected[1:]:
        return None  # pragma: no cover  (another MuJoCo's layout)
    return data.history[start : start + 2 + 4 * n], offsets


# --------------------------------------------------------------------------------------------
# Copies
# --------------------------------------------------------------------------------------------


def _state_spec(mujoco) -> int:
    spec = int(mujoco.mjtState.mjSTATE_INTEGRATION)
    return spec | int(getattr(mujoco.mjtState, "mjSTATE_HISTORY", 0))


def get_state(mujoco, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """MuJoCo's integration state of ``data`` (``mj_getState``).

    ``mjSTATE_INTEGRATION`` and ``mjSTATE_HISTORY``: time, qpos, qvel, act, ctrl, the
    solver's warm start, applied forces, mocap poses, and the sensor history where MuJoCo has
    one.
    """
    spec = _state_spec(mujoco)
    values = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, values, spec)
    return values


def set_state(mujoco, model: mujoco.MjModel, data: mujoco.MjData, values: np.ndarray) -> None:
    """Load ``values`` (of :func:`get_state`) into ``data`` and recompute the forward dynamics.

    ``mj_forward`` of the loaded state (with the model's options as they are) gives the
    sensors, accelerations and activation rates that the original's last step ended with; it
    leaves the sensor history as loaded.
    """
    mujoco.mj_setState(model, data, values, _state_spec(mujoco))
    mujoco.mj_forward(model, data)
