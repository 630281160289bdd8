"""The planar two-joint arm (MotorNet's arm26 skeleton): kinematics and rigid-body dynamics.

The physical model is ``envs/assets/arm26.xml`` (MuJoCo); this module holds its constants and
the closed-form two-link formulas that the arm environment and the analytic controllers use
(docs/science.md#the-two-joint-arm; Nijhof & Kouwenhoven 2000). ``tests/test_arm_model.py``
checks that every constant here equals what MuJoCo compiles from the XML, and that the formulas
agree with MuJoCo's own kinematics (``mj_kinematics``, ``mj_jacSite``) and inverse dynamics
(``mj_inverse``).

Conventions: the arm moves in the x-y plane with the shoulder at the origin. ``q = (q1, q2)``
(rad): q1 is the shoulder angle from the +x axis, q2 the elbow angle relative to the upper arm.
The hand is at

    x = l1 cos q1 + l2 cos(q1 + q2),    y = l1 sin q1 + l2 sin(q1 + q2).

Units are SI: m, kg, s, rad, N m. Shapes: joint and hand vectors have a trailing axis of
size 2 and every function broadcasts over leading batch axes (``(..., 2)``); Jacobians are
``(..., 2, 2)``.

MuJoCo is imported only inside ``load_model`` (and by callers), so importing this module is
cheap; it never imports torch.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from envs import checks

if TYPE_CHECKING:  # pragma: no cover
    import mujoco

__all__ = [
    "ACTIVATION_TIME_CONSTANT",
    "ACTUATOR_NAMES",
    "ASSET_PATH",
    "ELBOW_RANGE_DEG",
    "FOREARM_COM",
    "FOREARM_INERTIA",
    "FOREARM_LENGTH",
    "FOREARM_MASS",
    "HAND_SITE",
    "JOINT_DAMPING",
    "JOINT_NAMES",
    "MASS_M11",
    "MASS_M12",
    "MASS_M22",
    "MAX_TORQUE",
    "SHOULDER_RANGE_DEG",
    "START_ANGLES_DEG",
    "TARGET_BODY",
    "TIMESTEP",
    "UPPER_ARM_COM",
    "UPPER_ARM_INERTIA",
    "UPPER_ARM_LENGTH",
    "UPPER_ARM_MASS",
    "centre_out_targets",
    "forward_kinematics",
    "hand_acceleration",
    "hand_jacobian",
    "hand_velocity",
    "inverse_dynamics",
    "inverse_kinematics",
    "joint_acceleration_from_hand",
    "joint_limits",
    "joint_velocity_from_hand",
    "load_model",
    "mass_matrix",
    "mass_matrix_lowest_eigenvalue",
    "max_torque",
    "start_angles",
    "start_hand_position",
]

#: The MJCF model; shipped as package data (``envs/assets/*.xml``).
ASSET_PATH = Path(__file__).resolve().parent / "assets" / "arm26.xml"

# Segment table (docs/science.md#the-two-joint-arm). COM is measured from the proximal joint
# along the segment; inertias are about the segment's centre of mass and the z-axis.
UPPER_ARM_LENGTH = 0.309  # l1 (m)
FOREARM_LENGTH = 0.333  # l2 (m)
UPPER_ARM_MASS = 1.82  # m1 (kg)
FOREARM_MASS = 1.43  # m2 (kg)
UPPER_ARM_COM = 0.135  # c1 (m)
FOREARM_COM = 0.165  # c2 (m)
UPPER_ARM_INERTIA = 0.051  # I1 (kg m^2)
FOREARM_INERTIA = 0.057  # I2 (kg m^2)

SHOULDER_RANGE_DEG = (0.0, 135.0)  # q1 range (deg)
ELBOW_RANGE_DEG = (0.0, 155.0)  # q2 range (deg)
#: Centre-out start posture (deg); the hand is then at about (-0.134, 0.434) m.
START_ANGLES_DEG = (60.0, 90.0)

# Values of the XML that are not in the table; the tests check that the XML agrees.
#: Viscous damping at both joints (N m s / rad); passive torque -JOINT_DAMPING * qd.
JOINT_DAMPING = 0.05
#: Time constant tau of the first-order activation filter tau d(act)/dt = ctrl - act (s).
ACTIVATION_TIME_CONSTANT = 0.04
#: Joint torque at act = +-1 (N m), shoulder and elbow: gear * gainprm of each actuator.
#: At least 2.4x the peak torque of any minimum-jerk reach of 10-30 cm in 0.4-1 s from the
#: start posture (10.2 / 3.2 N m at 30 cm in 0.4 s; 1.8 / 0.7 N m at 10 cm in 0.5 s).
MAX_TORQUE = (25.0, 8.0)
#: Physics step of the XML (s); ``load_model(timestep=...)`` overrides it.
TIMESTEP = 0.002

JOINT_NAMES = ("shoulder", "elbow")
ACTUATOR_NAMES = ("shoulder", "elbow")
HAND_SITE = "hand"
#: Mocap body (with a sphere geom and a site of the same name) that shows the target.
TARGET_BODY = "target"

# Joint-space inertia M(q) = M0 + M1 cos q2 (kg m^2) of the segment table: the coefficients
# (M0, M1) of the entries of ``mass_matrix`` as Python floats, for code that evaluates M one
# posture at a time (the arm env's per-step kinetic energy).
#: M22 = I2 + m2 c2^2 (constant).
MASS_M22 = FOREARM_INERTIA + FOREARM_MASS * FOREARM_COM**2
#: M12 = M21 = I2 + m2 c2^2 + m2 l1 c2 cos q2: (M0, M1).
MASS_M12 = (MASS_M22, FOREARM_MASS * UPPER_ARM_LENGTH * FOREARM_COM)
#: M11 = I1 + m1 c1^2 + I2 + m2 (l1^2 + c2^2) + 2 m2 l1 c2 cos q2: (M0, M1).
MASS_M11 = (
    UPPER_ARM_INERTIA
    + UPPER_ARM_MASS * UPPER_ARM_COM**2
    + FOREARM_INERTIA
    + FOREARM_MASS * (UPPER_ARM_LENGTH**2 + FOREARM_COM**2),
    2 * FOREARM_MASS * UPPER_ARM_LENGTH * FOREARM_COM,
)

# Floating-point slack for the joint-range check of ``inverse_kinematics``: a target exactly on
# a joint limit must not be rejected because arccos/atan2 round-off put it 1 ulp outside.
_RANGE_SLACK = 1e-12
# Below this |sin q2| the Jacobian (det = l1 l2 sin q2) is treated as singular.
_SINGULAR_SIN = 1e-9


# --------------------------------------------------------------------------------------------
# Model and posture
# --------------------------------------------------------------------------------------------


def load_model(timestep: float | None = None) -> mujoco.MjModel:
    """Compile ``arm26.xml``; ``timestep`` (s, > 0) overrides ``opt.timestep`` (2 ms)."""
    import mujoco

    step = None if timestep is None else checks.positive("timestep", timestep)
    model = mujoco.MjModel.from_xml_path(str(ASSET_PATH))
    if step is not None:
        model.opt.timestep = step
    return model


def max_torque(model: mujoco.MjModel | None = None) -> np.ndarray:
    """Joint torques (N m) at full activation, shape (2,): ``gear * gainprm`` of each actuator.

    Without ``model`` this is ``MAX_TORQUE``; with a compiled model it is read back from it
    (``actuator_gear[:, 0] * actuator_gainprm[:, 0]``), in the order of ``ACTUATOR_NAMES``.
    """
    if model is None:
        return np.array(MAX_TORQUE, dtype=np.float64)
    import mujoco

    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in ACTUATOR_NAMES]
    return model.actuator_gear[ids, 0] * model.actuator_gainprm[ids, 0]


def joint_limits() -> np.ndarray:
    """Joint ranges (rad), shape (2, 2): rows shoulder, elbow; columns min, max."""
    return np.deg2rad(np.array([SHOULDER_RANGE_DEG, ELBOW_RANGE_DEG], dtype=np.float64))


def start_angles() -> np.ndarray:
    """The centre-out start posture ``START_ANGLES_DEG`` in radians, shape (2,)."""
    return np.deg2rad(np.array(START_ANGLES_DEG, dtype=np.float64))


def start_hand_position() -> np.ndarray:
    """Hand position (m) at the start posture, shape (2,): about (-0.134, 0.434)."""
    return forward_kinematics(start_angles())


def centre_out_targets(radius: float = 0.10, count: int = 8) -> np.ndarray:
    """Centre-out targets (m), shape (count, 2): ``radius`` from the start hand position.

    Target k lies at angle 2 pi k / count from the +x axis (k = 0..count-1; with the default
    8, every 45 deg starting at 0 deg). Raises ``ValueError`` naming ``radius`` when a target
    is out of the arm's reach (workspace annulus or joint ranges).
    """
    radius = checks.positive("radius", radius)
    count = checks.integer("count", count, 1)
    angles = 2.0 * np.pi * np.arange(count) / count
    targets = start_hand_position() + radius * np.stack([np.cos(angles), np.sin(angles)], -1)
    try:
        inverse_kinematics(targets)
    except ValueError as error:
        raise ValueError(
            f"radius={radius} m puts a centre-out target out of the arm's reach: {error}"
        ) from error
    return targets


# --------------------------------------------------------------------------------------------
# Kinematics
# --------------------------------------------------------------------------------------------


def _joint_array(name: str, value) -> np.ndarray:
    array = checks.finite_array(name, value)
    if array.ndim == 0 or array.shape[-1] != 2:
        raise ValueError(f"{name} must have a trailing axis of size 2, got shape {array.shape}")
    return array


def _broadcast(*named: tuple[str, np.ndarray]) -> list[np.ndarray]:
    try:
        return list(np.broadcast_arrays(*(a for _, a in named)))
    except ValueError as error:
        shapes = ", ".join(f"{n} {a.shape}" for n, a in named)
        raise ValueError(f"shapes do not broadcast: {shapes}") from error


def forward_kinematics(q) -> np.ndarray:
    """Hand position (m), shape (..., 2), from joint angles q (rad), shape (..., 2).

    x = l1 cos q1 + l2 cos(q1 + q2),  y = l1 sin q1 + l2 sin(q1 + q2).
    """
    q = _joint_array("q", q)
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    l1, l2 = UPPER_ARM_LENGTH, FOREARM_LENGTH
    return np.stack([l1 * np.cos(q1) + l2 * np.cos(q12), l1 * np.sin(q1) + l2 * np.sin(q12)], -1)


def hand_jacobian(q) -> np.ndarray:
    """J(q) = d hand / d q (m/rad), shape (..., 2, 2); rows x, y; columns q1, q2.

    J = [[-l1 sin q1 - l2 sin q12, -l2 sin q12],
         [ l1 cos q1 + l2 cos q12,  l2 cos q12]],   q12 = q1 + q2;  det J = l1 l2 sin q2.
    """
    q = _joint_array("q", q)
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    l1, l2 = UPPER_ARM_LENGTH, FOREARM_LENGTH
    s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(q12), np.cos(q12)
    row_x = np.stack([-l1 * s1 - l2 * s12, -l2 * s12], -1)
    row_y = np.stack([l1 * c1 + l2 * c12, l2 * c12], -1)
    return np.stack([row_x, row_y], -2)


def _jacobian_dot_times_qd(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """dJ/dt qd (m/s^2): (-l1 c1 qd1^2 - l2 c12 qd12^2, -l1 s1 qd1^2 - l2 s12 qd12^2)."""
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    w1, w12 = qd[..., 0], qd[..., 0] + qd[..., 1]
    l1, l2 = UPPER_ARM_LENGTH, FOREARM_LENGTH
    return np.stack(
        [
            -l1 * np.cos(q1) * w1**2 - l2 * np.cos(q12) * w12**2,
            -l1 * np.sin(q1) * w1**2 - l2 * np.sin(q12) * w12**2,
        ],
        -1,
    )


def hand_velocity(q, qd) -> np.ndarray:
    """Hand velocity (m/s), shape (..., 2): v = J(q) qd, with qd in rad/s."""
    q, qd = _broadcast(("q", _joint_array("q", q)), ("qd", _joint_array("qd", qd)))
    return np.einsum("...ij,...j->...i", hand_jacobian(q), qd)


def hand_acceleration(q, qd, qdd) -> np.ndarray:
    """Hand acceleration (m/s^2), shape (..., 2): a = J(q) qdd + dJ/dt qd (qdd in rad/s^2)."""
    q, qd, qdd = _broadcast(
        ("q", _joint_array("q", q)),
        ("qd", _joint_array("qd", qd)),
        ("qdd", _joint_array("qdd", qdd)),
    )
    return np.einsum("...ij,...j->...i", hand_jacobian(q), qdd) + _jacobian_dot_times_qd(q, qd)


def _solve_jacobian(q: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve J(q) x = rhs with the closed-form inverse; raise naming ``q`` at a singularity."""
    sin_q2 = np.sin(q[..., 1])
    if np.any(np.abs(sin_q2) < _SINGULAR_SIN):
        raise ValueError(
            "q is at a kinematic singularity (elbow straight or folded, sin q2 = 0): the hand "
            f"Jacobian is not invertible, got q={q!r}"
        )
    jac = hand_jacobian(q)
    det = jac[..., 0, 0] * jac[..., 1, 1] - jac[..., 0, 1] * jac[..., 1, 0]
    x0 = (jac[..., 1, 1] * rhs[..., 0] - jac[..., 0, 1] * rhs[..., 1]) / det
    x1 = (-jac[..., 1, 0] * rhs[..., 0] + jac[..., 0, 0] * rhs[..., 1]) / det
    return np.stack([x0, x1], -1)


def joint_velocity_from_hand(q, hand_vel) -> np.ndarray:
    """Joint velocity qd (rad/s), shape (..., 2), that moves the hand at ``hand_vel`` (m/s).

    qd = J(q)^-1 v. Raises ``ValueError`` naming ``q`` at a singular posture (sin q2 = 0).
    """
    q, hand_vel = _broadcast(
        ("q", _joint_array("q", q)), ("hand_vel", _joint_array("hand_vel", hand_vel))
    )
    return _solve_jacobian(q, hand_vel)


def joint_acceleration_from_hand(q, qd, hand_acc) -> np.ndarray:
    """Joint acceleration qdd (rad/s^2), shape (..., 2), giving hand acceleration ``hand_acc``.

    qdd = J(q)^-1 (a - dJ/dt qd), with qd in rad/s and a in m/s^2. Raises ``ValueError``
    naming ``q`` at a singular posture.
    """
    q, qd, hand_acc = _broadcast(
        ("q", _joint_array("q", q)),
        ("qd", _joint_array("qd", qd)),
        ("hand_acc", _joint_array("hand_acc", hand_acc)),
    )
    return _solve_jacobian(q, hand_acc - _jacobian_dot_times_qd(q, qd))


def inverse_kinematics(hand) -> np.ndarray:
    """Joint angles q (rad), shape (..., 2), that put the hand at ``hand`` (m), shape (..., 2).

    The elbow-flexed solution (q2 in (0, pi), the branch of the start posture):

        cos q2 = (x^2 + y^2 - l1^2 - l2^2) / (2 l1 l2),
        q1 = atan2(y, x) - atan2(l2 sin q2, l1 + l2 cos q2).

    Raises ``ValueError`` naming ``hand`` when a point lies outside the annulus
    |l1 - l2| <= r <= l1 + l2, or when its angles fall outside the joint ranges
    (``SHOULDER_RANGE_DEG``, ``ELBOW_RANGE_DEG``).
    """
    hand = _joint_array("hand", hand)
    l1, l2 = UPPER_ARM_LENGTH, FOREARM_LENGTH
    x, y = hand[..., 0], hand[..., 1]
    r2 = x**2 + y**2
    cos_q2 = (r2 - l1**2 - l2**2) / (2.0 * l1 * l2)
    if np.any(np.abs(cos_q2) > 1.0):
        raise ValueError(
            f"hand is out of reach: the distance from the shoulder must lie in "
            f"[{abs(l1 - l2):.3f}, {l1 + l2:.3f}] m, got hand={hand!r} "
            f"(distance {np.sqrt(r2)!r})"
        )
    q2 = np.arccos(cos_q2)
    q1 = np.arctan2(y, x) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    q1 = (q1 + np.pi) % (2.0 * np.pi) - np.pi  # wrap to [-pi, pi)
    q = np.stack([q1, q2], -1)
    limits = joint_limits()
    outside = (q < limits[:, 0] - _RANGE_SLACK) | (q > limits[:, 1] + _RANGE_SLACK)
    if np.any(outside):
        raise ValueError(
            f"hand is out of reach: its joint angles leave the ranges shoulder "
            f"{SHOULDER_RANGE_DEG} deg, elbow {ELBOW_RANGE_DEG} deg, got hand={hand!r} "
            f"(angles {np.rad2deg(q)!r} deg)"
        )
    return q


# --------------------------------------------------------------------------------------------
# Dynamics
# --------------------------------------------------------------------------------------------


def mass_matrix(q) -> np.ndarray:
    """Joint-space inertia M(q) (kg m^2), shape (..., 2, 2), from the segment table.

    M11 = I1 + m1 c1^2 + I2 + m2 (l1^2 + c2^2 + 2 l1 c2 cos q2)
    M12 = M21 = I2 + m2 (c2^2 + l1 c2 cos q2)
    M22 = I2 + m2 c2^2
    """
    q = _joint_array("q", q)
    m2, l1, c2 = FOREARM_MASS, UPPER_ARM_LENGTH, FOREARM_COM
    cos_q2 = np.cos(q[..., 1])
    m22 = np.full_like(cos_q2, FOREARM_INERTIA + m2 * c2**2)
    m12 = FOREARM_INERTIA + m2 * (c2**2 + l1 * c2 * cos_q2)
    m11 = (
        UPPER_ARM_INERTIA
        + UPPER_ARM_MASS * UPPER_ARM_COM**2
        + FOREARM_INERTIA
        + m2 * (l1**2 + c2**2 + 2.0 * l1 * c2 * cos_q2)
    )
    return np.stack([np.stack([m11, m12], -1), np.stack([m12, m22], -1)], -2)


def mass_matrix_lowest_eigenvalue() -> float:
    """The smallest eigenvalue of M(q) (kg m^2) over 2001 elbow angles spanning [0, pi].

    M depends on q2 only, through cos q2, so these postures cover every value it takes.
    """
    q2 = np.linspace(0.0, np.pi, 2001)
    eigenvalues = np.linalg.eigvalsh(mass_matrix(np.stack([np.zeros_like(q2), q2], -1)))
    return float(eigenvalues[:, 0].min())


def inverse_dynamics(q, qd, qdd, damping: float = JOINT_DAMPING) -> np.ndarray:
    """Joint torques (N m), shape (..., 2), that produce ``qdd`` at state (q, qd).

    tau = M(q) qdd + C(q, qd) qd + b qd, with h = m2 l1 c2 sin q2 and

        (C qd)_1 = -h (2 qd1 qd2 + qd2^2),   (C qd)_2 = h qd1^2,

    M from ``mass_matrix``; b = ``damping`` (N m s/rad), by default ``JOINT_DAMPING``, the
    constant the XML's joint damping is checked against. No gravity (horizontal plane), no joint
    limit forces (valid strictly inside the ranges). Units: q rad, qd rad/s, qdd rad/s^2. This
    is the torque the actuators must deliver, ``actuator_force`` of a model with gear 1.
    """
    q, qd, qdd = _broadcast(
        ("q", _joint_array("q", q)),
        ("qd", _joint_array("qd", qd)),
        ("qdd", _joint_array("qdd", qdd)),
    )
    damping = checks.nonnegative("damping", damping)
    h = FOREARM_MASS * UPPER_ARM_LENGTH * FOREARM_COM * np.sin(q[..., 1])
    w1, w2 = qd[..., 0], qd[..., 1]
    coriolis = np.stack([-h * (2.0 * w1 * w2 + w2**2), h * w1**2], -1)
    inertial = np.einsum("...ij,...j->...i", mass_matrix(q), qdd)
    return inertial + coriolis + damping * qd
