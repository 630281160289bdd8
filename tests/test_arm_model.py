"""Oracles for the two-joint arm (docs/science.md#the-two-joint-arm): envs/assets/arm26.xml and
envs/arm_model.

The XML is checked against the segment table as MuJoCo compiles it; the closed-form
kinematics and dynamics of ``envs.arm_model`` are checked against MuJoCo's own
(``mj_kinematics``, ``mj_jacSite``, ``mj_inverse``), finite differences and round trips.

Tolerances:
- ``EXACT`` 1e-12: the same trigonometric / polynomial expression evaluated two ways in float64
  (round-off of a few ulps of O(1) numbers).
- ``INVERSE_DYNAMICS`` 1e-9 relative: MuJoCo's recursive Newton-Euler vs the closed-form
  two-link equations, both exact up to round-off (measured ~1e-15).
- ``FINITE_DIFFERENCE`` 1e-8: central differences with step 1e-6 have truncation error
  ~ step^2 |f'''| / 6 ~ 1e-13 and round-off ~ eps / step ~ 1e-10.
- The activation filter and the open-loop reach: bounds derived from the integrator's error
  (see those tests).
"""

from __future__ import annotations

import subprocess
import sys

import mujoco
import numpy as np
import pytest

from envs import arm_model as am
from envs.analytic import min_jerk

EXACT = 1e-12
INVERSE_DYNAMICS = 1e-9
FINITE_DIFFERENCE = 1e-8
FD_STEP = 1e-6

TABLE_LENGTHS = (0.309, 0.333)  # m
TABLE_MASSES = (1.82, 1.43)  # kg
TABLE_COMS = (0.135, 0.165)  # m from the proximal joint
TABLE_INERTIAS = (0.051, 0.057)  # kg m^2 about the COM
TABLE_RANGES_DEG = ((0.0, 135.0), (0.0, 155.0))
START_HAND_APPROX = (-0.134, 0.434)  # m (docs/science.md#the-two-joint-arm)

# Centre-out reach of the benchmark: 10 cm in 0.5 s.
REACH_DURATION = 0.5


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return am.load_model()


def _id(model, kind, name: str) -> int:
    index = mujoco.mj_name2id(model, kind, name)
    assert index >= 0, f"{name} missing from arm26.xml"
    return index


def _interior_states(count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random (q, qd, qdd) strictly inside the joint ranges (no limit constraint active)."""
    rng = np.random.default_rng(seed)
    limits = am.joint_limits()
    q = rng.uniform(limits[:, 0] + 0.05, limits[:, 1] - 0.05, size=(count, 2))
    qd = rng.normal(0.0, 3.0, size=(count, 2))  # rad/s, beyond reaching speeds
    qdd = rng.normal(0.0, 30.0, size=(count, 2))  # rad/s^2
    return q, qd, qdd


def _min_jerk_joint_path(target: np.ndarray, duration: float, t: np.ndarray):
    """Joint path (q, qd, qdd) of the straight minimum-jerk hand reach from the start."""
    pos, vel, acc, _ = min_jerk(am.start_hand_position(), target, duration, t)
    q = am.inverse_kinematics(pos)
    qd = am.joint_velocity_from_hand(q, vel)
    qdd = am.joint_acceleration_from_hand(q, qd, acc)
    return pos, q, qd, qdd


# --------------------------------------------------------------------------------------------
# The XML against the table and the module constants
# --------------------------------------------------------------------------------------------


def test_link_lengths(model):
    forearm = _id(model, mujoco.mjtObj.mjOBJ_BODY, "forearm")
    hand = _id(model, mujoco.mjtObj.mjOBJ_SITE, am.HAND_SITE)
    assert model.site_bodyid[hand] == forearm
    np.testing.assert_array_equal(model.body_pos[forearm], [TABLE_LENGTHS[0], 0, 0])
    np.testing.assert_array_equal(model.site_pos[hand], [TABLE_LENGTHS[1], 0, 0])
    assert (am.UPPER_ARM_LENGTH, am.FOREARM_LENGTH) == TABLE_LENGTHS


@pytest.mark.parametrize("segment, index", [("upper_arm", 0), ("forearm", 1)])
def test_mass_com_inertia(model, segment, index):
    body = _id(model, mujoco.mjtObj.mjOBJ_BODY, segment)
    assert model.body_mass[body] == TABLE_MASSES[index]
    np.testing.assert_array_equal(model.body_ipos[body], [TABLE_COMS[index], 0, 0])
    np.testing.assert_array_equal(model.body_iquat[body], [1, 0, 0, 0])  # principal = body axes
    inertia = model.body_inertia[body]
    assert inertia[2] == TABLE_INERTIAS[index]
    assert np.all(inertia > 0)
    assert np.all(2 * inertia <= inertia.sum())  # triangle inequality: I_k <= sum of the others
    constants = [
        (am.UPPER_ARM_MASS, am.UPPER_ARM_COM, am.UPPER_ARM_INERTIA),
        (am.FOREARM_MASS, am.FOREARM_COM, am.FOREARM_INERTIA),
    ]
    assert constants[index] == (TABLE_MASSES[index], TABLE_COMS[index], TABLE_INERTIAS[index])


def test_geoms_carry_no_mass_and_nothing_collides(model):
    # Only the two segments have mass: the capsule geoms and the mocap target add none.
    assert model.body_mass.sum() == pytest.approx(sum(TABLE_MASSES), rel=EXACT)
    assert np.all(model.geom_contype == 0)
    assert np.all(model.geom_conaffinity == 0)


@pytest.mark.parametrize("joint, index", [("shoulder", 0), ("elbow", 1)])
def test_joints(model, joint, index):
    j = _id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
    assert model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
    np.testing.assert_array_equal(model.jnt_axis[j], [0, 0, 1])
    assert model.jnt_limited[j]
    np.testing.assert_allclose(
        model.jnt_range[j], np.deg2rad(TABLE_RANGES_DEG[index]), rtol=EXACT, atol=0
    )
    assert model.dof_damping[model.jnt_dofadr[j]] == am.JOINT_DAMPING
    assert (am.SHOULDER_RANGE_DEG, am.ELBOW_RANGE_DEG)[index] == TABLE_RANGES_DEG[index]
    assert am.JOINT_NAMES[index] == joint


def test_options(model):
    np.testing.assert_array_equal(model.opt.gravity, [0, 0, 0])
    assert model.opt.timestep <= 0.002
    assert model.opt.timestep == am.TIMESTEP
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert model.nq == model.nv == 2


def test_load_model_timestep_override():
    assert am.load_model(timestep=0.0005).opt.timestep == 0.0005
    with pytest.raises(ValueError, match="timestep"):
        am.load_model(timestep=-0.001)
    with pytest.raises(ValueError, match="timestep"):
        am.load_model(timestep=float("nan"))


@pytest.mark.parametrize("index", [0, 1])
def test_actuators(model, index):
    a = _id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, am.ACTUATOR_NAMES[index])
    assert model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
    assert model.actuator_trnid[a, 0] == _id(
        model, mujoco.mjtObj.mjOBJ_JOINT, am.JOINT_NAMES[index]
    )
    assert model.actuator_dyntype[a] == mujoco.mjtDyn.mjDYN_FILTER
    assert model.actuator_dynprm[a, 0] == am.ACTIVATION_TIME_CONSTANT
    assert model.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
    assert model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE
    assert model.actuator_ctrllimited[a]
    np.testing.assert_array_equal(model.actuator_ctrlrange[a], [-1, 1])
    assert am.max_torque(model)[index] == am.MAX_TORQUE[index] == am.max_torque()[index]
    assert model.actuator_actnum[a] == 1


def test_target_and_camera(model):
    target = _id(model, mujoco.mjtObj.mjOBJ_BODY, am.TARGET_BODY)
    assert model.body_mocapid[target] >= 0
    geom = _id(model, mujoco.mjtObj.mjOBJ_GEOM, "target")
    assert model.geom_bodyid[geom] == target
    assert model.geom_rgba[geom, 3] > 0  # visible
    camera = _id(model, mujoco.mjtObj.mjOBJ_CAMERA, "top")
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    # A MuJoCo camera looks along its -z axis: straight down at the x-y plane, from above it.
    view_axis = data.cam_xmat[camera].reshape(3, 3)[:, 2]
    np.testing.assert_allclose(view_axis, [0, 0, 1], atol=EXACT)
    assert data.cam_xpos[camera, 2] > 0


# --------------------------------------------------------------------------------------------
# Kinematics
# --------------------------------------------------------------------------------------------


def test_start_posture_hand(model):
    data = mujoco.MjData(model)
    data.qpos[:] = am.start_angles()
    mujoco.mj_kinematics(model, data)
    site = data.site_xpos[_id(model, mujoco.mjtObj.mjOBJ_SITE, am.HAND_SITE)]
    hand = am.forward_kinematics(am.start_angles())
    np.testing.assert_allclose(site[:2], hand, rtol=0, atol=EXACT)
    assert site[2] == 0.0
    np.testing.assert_allclose(hand, START_HAND_APPROX, atol=1e-3)
    np.testing.assert_array_equal(am.start_hand_position(), hand)
    np.testing.assert_array_equal(am.start_angles(), np.deg2rad([60.0, 90.0]))


def test_forward_kinematics_matches_mujoco_at_random_postures(model):
    data = mujoco.MjData(model)
    site = _id(model, mujoco.mjtObj.mjOBJ_SITE, am.HAND_SITE)
    q, _, _ = _interior_states(50, seed=1)
    hands = am.forward_kinematics(q)
    assert hands.shape == (50, 2)
    for qi, hand in zip(q, hands):
        data.qpos[:] = qi
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(data.site_xpos[site, :2], hand, rtol=0, atol=EXACT)


def test_centre_out_targets():
    targets = am.centre_out_targets()
    assert targets.shape == (8, 2)
    offsets = targets - am.start_hand_position()
    np.testing.assert_allclose(np.linalg.norm(offsets, axis=-1), 0.10, rtol=EXACT)
    angles = np.rad2deg(np.arctan2(offsets[:, 1], offsets[:, 0])) % 360
    np.testing.assert_allclose(angles, np.arange(0, 360, 45), atol=1e-9)


def test_inverse_kinematics_round_trip_on_centre_out_targets():
    targets = am.centre_out_targets()
    q = am.inverse_kinematics(targets)
    np.testing.assert_allclose(am.forward_kinematics(q), targets, rtol=0, atol=EXACT)
    limits = am.joint_limits()
    assert np.all((q > limits[:, 0]) & (q < limits[:, 1]))
    assert np.all((q[:, 1] > 0) & (q[:, 1] < np.pi))  # the elbow-flexed branch


def test_inverse_kinematics_recovers_the_start_posture_and_random_postures():
    np.testing.assert_allclose(
        am.inverse_kinematics(am.start_hand_position()), am.start_angles(), atol=EXACT
    )
    q, _, _ = _interior_states(200, seed=2)
    np.testing.assert_allclose(am.inverse_kinematics(am.forward_kinematics(q)), q, atol=EXACT)


def test_hand_jacobian_matches_mujoco_and_finite_differences(model):
    data = mujoco.MjData(model)
    site = _id(model, mujoco.mjtObj.mjOBJ_SITE, am.HAND_SITE)
    jacp = np.zeros((3, model.nv))
    q, _, _ = _interior_states(20, seed=3)
    jacobians = am.hand_jacobian(q)
    assert jacobians.shape == (20, 2, 2)
    for qi, jac in zip(q, jacobians):
        data.qpos[:] = qi
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, jacp, None, site)
        np.testing.assert_allclose(jacp[:2], jac, rtol=0, atol=EXACT)
        np.testing.assert_allclose(jacp[2], 0.0, atol=EXACT)
        columns = [
            (am.forward_kinematics(qi + FD_STEP * e) - am.forward_kinematics(qi - FD_STEP * e))
            / (2 * FD_STEP)
            for e in np.eye(2)
        ]
        np.testing.assert_allclose(np.stack(columns, -1), jac, atol=FINITE_DIFFERENCE)


def test_hand_velocity_and_acceleration_are_time_derivatives():
    # Along a smooth joint path q(t), v = d hand/dt and a = dv/dt (central differences).
    t0 = 0.3
    path = [
        lambda t: np.stack([1.0 + 0.4 * np.sin(2 * t), 1.2 + 0.5 * np.cos(3 * t)], -1),
        lambda t: np.stack([0.8 * np.cos(2 * t), -1.5 * np.sin(3 * t)], -1),
        lambda t: np.stack([-1.6 * np.sin(2 * t), -4.5 * np.cos(3 * t)], -1),
    ]
    q, qd, qdd = (f(t0) for f in path)

    def fd(f):
        return (f(t0 + FD_STEP) - f(t0 - FD_STEP)) / (2 * FD_STEP)

    np.testing.assert_allclose(
        am.hand_velocity(q, qd), fd(lambda t: am.forward_kinematics(path[0](t))), atol=1e-8
    )
    np.testing.assert_allclose(
        am.hand_acceleration(q, qd, qdd),
        fd(lambda t: am.hand_velocity(path[0](t), path[1](t))),
        atol=1e-8,
    )


def test_joint_rates_from_hand_round_trip():
    q, qd, qdd = _interior_states(100, seed=4)
    hand_vel = am.hand_velocity(q, qd)
    hand_acc = am.hand_acceleration(q, qd, qdd)
    np.testing.assert_allclose(am.joint_velocity_from_hand(q, hand_vel), qd, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(
        am.joint_acceleration_from_hand(q, qd, hand_acc), qdd, rtol=1e-10, atol=1e-8
    )


# --------------------------------------------------------------------------------------------
# Dynamics
# --------------------------------------------------------------------------------------------


def test_inverse_dynamics_matches_mj_inverse(model):
    data = mujoco.MjData(model)
    q, qd, qdd = _interior_states(100, seed=5)
    torques = am.inverse_dynamics(q, qd, qdd)
    assert torques.shape == (100, 2)
    for qi, qdi, qddi, tau in zip(q, qd, qdd, torques):
        data.qpos[:], data.qvel[:], data.qacc[:] = qi, qdi, qddi
        mujoco.mj_inverse(model, data)
        # qfrc_inverse = M qacc + bias - passive: it includes the joint damping b qd.
        np.testing.assert_allclose(
            data.qfrc_inverse, tau, rtol=INVERSE_DYNAMICS, atol=INVERSE_DYNAMICS
        )


def test_mass_matrix_matches_mujoco(model):
    data = mujoco.MjData(model)
    q, _, _ = _interior_states(10, seed=6)
    full = np.zeros((2, 2))
    for qi, mass in zip(q, am.mass_matrix(q)):
        data.qpos[:] = qi
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)  # MuJoCo >= 4: (m, d, dst)
        np.testing.assert_allclose(full, mass, rtol=INVERSE_DYNAMICS)


def test_mass_matrix_coefficients_and_lowest_eigenvalue():
    """MASS_M* are mass_matrix's entries as M0 + M1 cos q2; its lowest eigenvalue bounds M."""
    q2 = np.linspace(-np.pi, np.pi, 101)
    cos_q2 = np.cos(q2)
    mass = am.mass_matrix(np.stack([np.zeros_like(q2), q2], -1))
    np.testing.assert_allclose(mass[:, 0, 0], am.MASS_M11[0] + am.MASS_M11[1] * cos_q2, rtol=EXACT)
    np.testing.assert_allclose(mass[:, 0, 1], am.MASS_M12[0] + am.MASS_M12[1] * cos_q2, rtol=EXACT)
    np.testing.assert_allclose(mass[:, 1, 1], am.MASS_M22, rtol=EXACT)
    assert all(type(value) is float for value in (*am.MASS_M11, *am.MASS_M12, am.MASS_M22))
    lowest = am.mass_matrix_lowest_eigenvalue()
    assert 0 < lowest <= np.linalg.eigvalsh(mass)[:, 0].min() * (1 + EXACT)


def test_damping_term_is_viscous():
    q, qd, qdd = _interior_states(5, seed=7)
    difference = am.inverse_dynamics(q, qd, qdd) - am.inverse_dynamics(q, qd, qdd, damping=0.0)
    np.testing.assert_allclose(difference, am.JOINT_DAMPING * qd, rtol=EXACT, atol=EXACT)


def test_activation_filter_step_response(model):
    """ctrl = 1 from rest: act(t) = 1 - exp(-t / tau).

    RK4 advances the linear filter by the factor g = 1 - x + x^2/2 - x^3/6 + x^4/24 per step
    (x = h / tau = 0.05), whose local error against exp(-x) is below x^5 / 120 = 2.6e-9; the
    errors do not grow (|g| < 1), so after N steps |act - (1 - exp(-t/tau))| <= N x^5 / 120.
    The act sequence must also equal 1 - g^N to round-off, which pins down the integrator.
    """
    data = mujoco.MjData(model)
    data.qpos[:] = am.start_angles()
    data.ctrl[:] = 1.0
    steps, h, tau = 100, model.opt.timestep, am.ACTIVATION_TIME_CONSTANT
    act = np.empty((steps, model.na))
    for k in range(steps):
        mujoco.mj_step(model, data)
        act[k] = data.act
    n = np.repeat(np.arange(1, steps + 1)[:, None], model.na, axis=1)
    x = h / tau
    bound = steps * x**5 / 120
    np.testing.assert_allclose(act, 1.0 - np.exp(-n * x), rtol=0, atol=bound)
    g = 1 - x + x**2 / 2 - x**3 / 6 + x**4 / 24
    np.testing.assert_allclose(act, 1.0 - g**n, rtol=0, atol=1e-14)
    # The joint torque is the filtered activation times the peak torque. mj_step leaves
    # actuator_force (and qacc) of the state *before* the step; mj_forward refreshes them.
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.actuator_force, act[-1] * am.max_torque(model), rtol=EXACT)


@pytest.mark.parametrize(
    "target", list(am.centre_out_targets()), ids=[f"{a}deg" for a in range(0, 360, 45)]
)
def test_minimum_jerk_reach_needs_under_half_the_peak_torque(target):
    """10 cm in 0.5 s: |torque| and the filter's command torque + tau d(torque)/dt <= 50%."""
    t = np.linspace(0.0, REACH_DURATION, 2001)
    _, q, qd, qdd = _min_jerk_joint_path(target, REACH_DURATION, t)
    torque = am.inverse_dynamics(q, qd, qdd)
    command = torque + am.ACTIVATION_TIME_CONSTANT * np.gradient(torque, t, axis=0)
    limit = 0.5 * am.max_torque()
    assert np.all(np.abs(torque).max(axis=0) <= limit)
    assert np.all(np.abs(command).max(axis=0) <= limit)


def _open_loop_reach_error(target: np.ndarray, timestep: float) -> float:
    """Max hand error (m) of MuJoCo driven open loop by the inverse-dynamics command.

    Per physics step the control is held (zero-order hold) at the value that makes the exact
    filter land on the planned activation at the step's end; the hand then tracks the
    minimum-jerk path up to the torque's deviation inside each step, an O(h^2) error.
    """
    model = am.load_model(timestep=timestep)
    data = mujoco.MjData(model)
    site = _id(model, mujoco.mjtObj.mjOBJ_SITE, am.HAND_SITE)
    steps = round(REACH_DURATION / timestep)
    t = timestep * np.arange(steps + 1)
    pos, q, qd, qdd = _min_jerk_joint_path(target, REACH_DURATION, t)
    act = am.inverse_dynamics(q, qd, qdd) / am.max_torque(model)
    decay = np.exp(-timestep / am.ACTIVATION_TIME_CONSTANT)
    ctrl = (act[1:] - decay * act[:-1]) / (1 - decay)
    data.qpos[:] = q[0]
    error = 0.0
    for k in range(steps):
        data.ctrl[:] = ctrl[k]
        mujoco.mj_step(model, data)
        mujoco.mj_kinematics(model, data)
        error = max(error, float(np.linalg.norm(data.site_xpos[site, :2] - pos[k + 1])))
    return error


def test_open_loop_inverse_dynamics_reproduces_the_minimum_jerk_reach():
    """End to end: XML + inverse dynamics + filter. Measured 8e-6 m at 2 ms, 2e-6 m at 1 ms."""
    target = am.centre_out_targets()[0]
    coarse = _open_loop_reach_error(target, 0.002)
    fine = _open_loop_reach_error(target, 0.001)
    assert coarse < 2e-5  # 0.02% of the 10 cm amplitude
    assert 0.2 < fine / coarse < 0.3  # second order: halving h quarters it (measured 0.250)


# --------------------------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "hand",
    [
        (0.7, 0.0),  # beyond l1 + l2
        (0.01, 0.01),  # inside |l1 - l2|
        (0.3, -0.3),  # in the annulus but needs a negative shoulder angle
        (0.05, 0.05),  # in the annulus but needs the elbow beyond 155 deg
        (np.nan, 0.4),
        (0.1, np.inf),
        (0.1, 0.2, 0.3),  # not a 2-vector
    ],
)
def test_inverse_kinematics_rejects_bad_hand(hand):
    with pytest.raises(ValueError, match="hand"):
        am.inverse_kinematics(hand)


def test_inverse_kinematics_rejects_a_batch_with_one_bad_point():
    points = np.vstack([am.centre_out_targets(), [[1.0, 1.0]]])
    with pytest.raises(ValueError, match="hand"):
        am.inverse_kinematics(points)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: am.forward_kinematics([np.nan, 1.0]), "q"),
        (lambda: am.hand_jacobian([1.0]), "q"),
        (lambda: am.hand_velocity([1.0, 1.0], [np.nan, 0.0]), "qd"),
        (lambda: am.hand_acceleration([1.0, 1.0], [0.0, 0.0], [0.0, np.inf]), "qdd"),
        (lambda: am.joint_velocity_from_hand([1.0, 0.0], [0.1, 0.0]), "q"),  # singular
        (lambda: am.joint_velocity_from_hand([1.0, 1.0], [np.nan, 0.0]), "hand_vel"),
        (lambda: am.joint_acceleration_from_hand([1.0, 1.0], [0, 0], [np.nan, 0]), "hand_acc"),
        (lambda: am.inverse_dynamics([1.0, 1.0], [0.0, 0.0], [np.nan, 0.0]), "qdd"),
        (lambda: am.inverse_dynamics([1.0, 1.0], [0.0, 0.0], [0.0, 0.0], damping=-1), "damping"),
        (lambda: am.centre_out_targets(radius=0.5), "radius"),
        (lambda: am.centre_out_targets(radius=np.nan), "radius"),
        (lambda: am.centre_out_targets(count=0), "count"),
    ],
)
def test_bad_input_names_the_parameter(call, name):
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        call()


def test_importing_arm_model_imports_neither_torch_nor_mujoco():
    code = (
        "import sys, envs.arm_model; "
        "print(int('torch' in sys.modules), int('mujoco' in sys.modules))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.split() == ["0", "0"]
