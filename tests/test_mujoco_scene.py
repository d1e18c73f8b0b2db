"""The MuJoCo scene of each shipped task: the model, the arm's kinematics, IK tracking, a grasp."""

import math
import time

import pytest

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("mink")

import numpy as np  # noqa: E402

from reactask.specs import find_task  # noqa: E402
from reactask.worlds.mujoco import (  # noqa: E402
    ArmIK, arm_mjcf, base_yaw_facing, build_scene, dh_forward, tilt_from_down, weld_name)
from reactask.worlds.mujoco import arm as A  # noqa: E402
from reactask.worlds.mujoco.scene import BODY_PARTS  # noqa: E402

TASKS = ("stacking", "assembly", "packing")
PHYS_DT = 0.002
IK_DT = 0.01
SUB = round(IK_DT / PHYS_DT)


@pytest.fixture(scope="module")
def scenes():
    return {name: build_scene(find_task(name)) for name in TASKS}


def _yaw_quat(yaw):
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


def _drive(sm, d, iks, goals, *, T=3.0, tol=0.005, yaw=None):
    """Run IK (every 10 ms) + physics (2 ms) until every robot's TCP is within ``tol`` of its
    goal or ``T`` s passed. Returns the time it took (None if not reached) and final errors."""
    m = sm.model
    t0 = d.time
    reached = None
    while d.time - t0 < T - 1e-9:
        for name, goal in goals.items():
            d.ctrl[sm.robots[name].actuator_ids] = iks[name].solve(d, goal, dt=IK_DT, yaw=yaw)
        for _ in range(SUB):
            mujoco.mj_step(m, d)
        errs = {n: float(np.linalg.norm(sm.tcp_pose(d, n)[0] - g)) for n, g in goals.items()}
        if max(errs.values()) < tol:
            reached = d.time - t0
            break
    errs = {n: float(np.linalg.norm(sm.tcp_pose(d, n)[0] - g)) for n, g in goals.items()}
    return reached, errs


# -- the arm on its own ---------------------------------------------------------------------


def test_arm_mjcf_follows_the_ur5e_dh_chain():
    yaw, base = 0.7, (0.1, -0.2, 0.05)
    m = mujoco.MjModel.from_xml_string(arm_mjcf("X/", base, yaw))
    d = mujoco.MjData(m)
    assert m.nq == 8 and m.nu == 8  # six arm joints + two fingers
    assert all(m.joint(f"X/{n}").id >= 0 for n in A.JOINT_NAMES + A.FINGER_JOINTS)
    Rb = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0],
                   [0, 0, 1]])
    rng = np.random.default_rng(1)
    fl = m.site("X/flange").id
    for _ in range(20):
        q = rng.uniform(-3.0, 3.0, 6)
        d.qpos[:6] = q
        mujoco.mj_kinematics(m, d)
        T = dh_forward(q)
        assert np.allclose(d.site_xpos[fl], Rb @ T[:3, 3] + base, atol=1e-6)
        assert np.allclose(d.site_xmat[fl].reshape(3, 3), Rb @ T[:3, :3], atol=1e-6)
    # Joint limits: +-2 pi, the elbow +-pi.
    lim = m.jnt_range[[m.joint(f"X/{n}").id for n in A.JOINT_NAMES]]
    assert np.allclose(lim[:, 1], [2 * math.pi, 2 * math.pi, math.pi] + [2 * math.pi] * 3)
    # Roughly a UR5e: 20.6 kg of links (base included) and ~1 kg of gripper.
    assert 20.0 < m.body_subtreemass[m.body("X/base").id] < 24.0
    # The TCP sits between the pads, TCP_OFFSET from the flange along the approach axis.
    d.qpos[:6] = A.READY_Q
    mujoco.mj_kinematics(m, d)
    tcp, R = d.site_xpos[m.site("X/tcp").id], d.site_xmat[fl].reshape(3, 3)
    assert np.allclose(tcp, d.site_xpos[fl] + R[:, 2] * A.TCP_OFFSET, atol=1e-9)
    pads = [d.geom_xpos[m.geom(f"X/finger_{s}_pad").id] for s in ("left", "right")]
    assert np.allclose((pads[0] + pads[1]) / 2, tcp, atol=1e-9)


def test_two_prefixed_arms_share_one_model(scenes):
    m = scenes["assembly"].model
    for p in ("A1/", "A2/"):
        assert m.body(p + "gripper").id >= 0 and m.site(p + "tcp").id >= 0
        assert m.actuator(p + "shoulder_pan").id >= 0 and m.actuator(p + "finger_left").id >= 0
    assert m.nu == 16


def test_base_yaw_makes_the_arm_face_forward():
    # DH zero pose stretches along the base's -x; facing +y needs yaw -pi/2.
    assert base_yaw_facing((0.0, 1.0)) == pytest.approx(-math.pi / 2)


# -- the scene of each task -----------------------------------------------------------------


@pytest.mark.parametrize("task", TASKS)
def test_scene_compiles_with_the_requested_options(scenes, task):
    sm = scenes[task]
    m = sm.model
    assert m.opt.timestep == pytest.approx(PHYS_DT)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert set(sm.robots) == {r.name for r in sm.spec.robots}
    for r in sm.spec.robots:
        ri = sm.robots[r.name]
        assert len(ri.qpos_adr) == 6 and len(ri.actuator_ids) == 6
        assert len(ri.finger_actuator_ids) == 2
        assert np.allclose(m.body_pos[m.body(f"{r.name}/base").id], r.base)
    assert m.camera("overview").id >= 0
    assert m.geom("table").id >= 0 and m.geom("floor").id >= 0
    d = sm.make_data()
    for _ in range(100):  # nothing explodes or jumps when left alone
        mujoco.mj_step(m, d)
    for o in sm.spec.objects:
        p, _ = sm.object_pose(d, o.name)
        assert np.linalg.norm(p - np.asarray(sm.objects[o.name].position)) < 2e-3


@pytest.mark.parametrize("task", TASKS)
def test_objects_are_free_bodies_at_their_spec_pose(scenes, task):
    sm = scenes[task]
    m = sm.model
    d = sm.make_data()
    center = np.asarray(sm.spec.workspace["table"]["center"])
    half = np.asarray(sm.spec.workspace["table"]["size"]) / 2
    for o in sm.spec.objects:
        oi = sm.objects[o.name]
        assert m.jnt_type[oi.joint_id] == mujoco.mjtJoint.mjJNT_FREE
        assert m.jnt_bodyid[oi.joint_id] == oi.body_id
        if o.shape != "arch":  # an arch's first geom is its roof
            assert np.allclose(m.geom_size[oi.geom_id], np.asarray(o.size) / 2)
        assert 0.05 <= m.body_mass[oi.body_id] <= 0.3
        p, q = sm.object_pose(d, o.name)
        if o.present:
            assert np.allclose(p, o.position, atol=1e-9)
            assert np.allclose(q, o.orientation, atol=1e-9)
        else:  # parked away from the table, to be placed later
            off_table = np.any(np.abs(p[:2] - center[:2]) > half[:2] + 0.2) or p[2] < -0.3
            assert off_table, (o.name, p)
    assert any(not o.present for o in sm.spec.objects) == (task == "stacking")


@pytest.mark.parametrize("task", TASKS)
def test_a_mocap_hand_per_human(scenes, task):
    sm = scenes[task]
    m = sm.model
    # the hand, and the drawn torso, upper arm and forearm (scene.BODY_PARTS)
    assert m.nmocap == len(sm.spec.humans) * (1 + len(BODY_PARTS))
    d = sm.make_data()
    for h in sm.spec.humans:
        hi = sm.humans[h.name]
        assert m.body_mocapid[hi.body_id] == hi.mocap_id >= 0
        assert np.allclose(d.mocap_pos[hi.mocap_id], h.start)
        geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == hi.body_id]
        assert len(geoms) == 1  # the hand sphere
        assert set(hi.parts) == set(BODY_PARTS)
        for part, mocap in hi.parts.items():
            body = int(np.flatnonzero(m.body_mocapid == mocap)[0])
            (g,) = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body]
            # drawn only: they collide with nothing
            assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0, part
        obj = sm.objects[sm.spec.objects[0].name].geom_id
        for g in geoms:  # the hand can touch objects and robots
            assert m.geom_contype[g] & m.geom_conaffinity[obj] or \
                m.geom_contype[obj] & m.geom_conaffinity[g]


@pytest.mark.parametrize("task", TASKS)
def test_grasp_welds_exist_and_are_off(scenes, task):
    sm = scenes[task]
    m = sm.model
    d = sm.make_data()
    for r in sm.spec.robots:
        for o in sm.spec.objects:
            eq = m.equality(weld_name(r.name, o.name)).id
            assert sm.welds[(r.name, o.name)] == eq
            assert m.eq_type[eq] == mujoco.mjtEq.mjEQ_WELD
            assert d.eq_active[eq] == 0
            assert m.eq_obj1id[eq] == sm.robots[r.name].gripper_body_id
            assert m.eq_obj2id[eq] == sm.objects[o.name].body_id


# -- IK in a closed loop --------------------------------------------------------------------


@pytest.mark.parametrize("task", TASKS)
def test_ik_drives_each_tcp_home_and_to_its_targets(scenes, task):
    sm = scenes[task]
    m = sm.model
    d = mujoco.MjData(m)
    sm.reset(d)
    iks = {r: ArmIK(m, sm, r) for r in sm.robots}
    for ik in iks.values():
        ik.set_ready(d)
    for r in sm.spec.robots:
        tcp, R = sm.tcp_pose(d, r.name)
        assert tilt_from_down(R) < math.radians(1)  # ready: pointing down, at home
        assert np.linalg.norm(tcp - r.home) < 2e-3
    for r in sm.spec.robots:
        goals = [np.asarray(r.home)]
        goals += [np.asarray(s.target) + (0.0, 0.0, 0.05) for s in r.subtasks
                  if s.relative_to is None]
        goals.append(np.asarray(r.home))
        for goal in goals:
            took, errs = _drive(sm, d, iks, {r.name: goal})
            _, R = sm.tcp_pose(d, r.name)
            assert took is not None, (r.name, goal, errs)
            assert took <= 3.0
            assert tilt_from_down(R) < math.radians(10), (r.name, goal)
    assert all(ik.n_failed == 0 for ik in iks.values())


def test_ik_keeps_other_joints_still(scenes):
    sm = scenes["assembly"]
    m = sm.model
    d = sm.make_data()
    ik = ArmIK(m, sm, "A1")
    ik.set_ready(d)
    before = d.qpos.copy()
    q = ik.solve(d, (-0.1, 0.05, 0.15), dt=IK_DT)
    assert q.shape == (6,)
    assert np.max(np.abs(q - before[sm.robots["A1"].qpos_adr])) > 1e-4  # it moved A1
    # The IK's own configuration changed nothing but A1's joints.
    cq = ik.configuration.data.qpos
    mask = np.ones(m.nq, bool)
    mask[sm.robots["A1"].qpos_adr] = False
    assert np.allclose(cq[mask], before[mask], atol=1e-5)


def test_ik_fixed_yaw_turns_the_fingers(scenes):
    sm = scenes["stacking"]
    d = sm.make_data()
    iks = {"A1": ArmIK(sm.model, sm, "A1")}
    iks["A1"].set_ready(d)
    took, _ = _drive(sm, d, iks, {"A1": np.array([0.0, 0.1, 0.15])}, yaw=math.pi / 2)
    assert took is not None
    for _ in range(30):  # let the orientation settle after the position is reached
        d.ctrl[sm.robots["A1"].actuator_ids] = iks["A1"].solve(d, (0.0, 0.1, 0.15), dt=IK_DT,
                                                                yaw=math.pi / 2)
        for _ in range(SUB):
            mujoco.mj_step(sm.model, d)
    _, R = sm.tcp_pose(d, "A1")
    assert abs(R[:, 0] @ np.array([0.0, 1.0, 0.0])) > math.cos(math.radians(3))
    assert tilt_from_down(R) < math.radians(3)


# -- the gripper ----------------------------------------------------------------------------


def test_fingers_open_and_close_on_command(scenes):
    sm = scenes["assembly"]
    m = sm.model
    d = sm.make_data()
    for r in sm.robots:
        ri = sm.robots[r]
        open_q = d.qpos[ri.finger_qpos_adr].copy()
        sm.set_gripper(d, r, 0.0)
        for _ in range(250):
            mujoco.mj_step(m, d)
        closed_q = d.qpos[ri.finger_qpos_adr].copy()
        assert np.all(closed_q - open_q > 0.02), (r, open_q, closed_q)
        assert sm.finger_gap(d, r) < 0.01
        sm.set_gripper(d, r, A.STROKE)
        for _ in range(250):
            mujoco.mj_step(m, d)
        assert np.all(closed_q - d.qpos[ri.finger_qpos_adr] > 0.02)
        assert sm.finger_gap(d, r) > 0.08


def _pick_cube(sm, d, ik, cube, xy, lift=0.10):
    """Cube under the open gripper, descend, close, lift. Returns the numbers of the lift."""
    m = sm.model
    ri = sm.robots["A1"]
    x, y = xy

    def run(goal, T):
        t0 = d.time
        while d.time - t0 < T - 1e-9:
            d.ctrl[ri.actuator_ids] = ik.solve(d, goal, dt=IK_DT, yaw=0.0)
            for _ in range(SUB):
                mujoco.mj_step(m, d)

    half = m.geom_size[sm.objects[cube].geom_id][2]
    sm.place_object(d, cube, (x, y, half))
    mujoco.mj_forward(m, d)
    sm.set_gripper(d, "A1", A.STROKE)
    run(np.array([x, y, half + 0.10]), 1.0)
    run(np.array([x, y, half]), 1.2)
    sm.set_gripper(d, "A1", 0.0)
    run(np.array([x, y, half]), 0.6)
    p0, tcp0 = sm.object_pose(d, cube)[0], sm.tcp_pose(d, "A1")[0]
    gap, squeeze = sm.finger_gap(d, "A1"), d.actuator_force[ri.finger_actuator_ids].copy()
    run(np.array([x, y, half + lift]), 1.5)
    p1, tcp1 = sm.object_pose(d, cube)[0], sm.tcp_pose(d, "A1")[0]
    return {"cube_dz": p1[2] - p0[2], "tcp_dz": tcp1[2] - tcp0[2],
            "slip": float(np.linalg.norm((p1 - tcp1) - (p0 - tcp0))), "gap": gap,
            "squeeze": squeeze}


def test_a_cube_lifts_by_finger_friction_alone(scenes):
    sm = scenes["stacking"]  # O1 is a 4 cm cube (0.05 kg)
    d = sm.make_data()
    ik = ArmIK(sm.model, sm, "A1")
    ik.set_ready(d)
    assert not d.eq_active.any()
    r = _pick_cube(sm, d, ik, "O1", (0.0, 0.05))
    print(f"\nfriction grasp, 4 cm cube 0.05 kg: {r}")
    assert not d.eq_active.any()  # no weld helped
    assert r["gap"] == pytest.approx(0.04, abs=0.002)  # the pads are on the cube
    assert np.all(r["squeeze"] > 15.0)
    assert r["tcp_dz"] > 0.095
    assert r["cube_dz"] > 0.095 and r["slip"] < 0.003


def test_a_heavy_cube_lifts_by_friction_alone():
    """0.3 kg, the heaviest object mass the scene gives (see arm.py for heavier loads)."""
    sm = build_scene(find_task("stacking"))
    m = sm.model
    b = sm.objects["O1"].body_id
    m.body_inertia[b] *= 0.3 / m.body_mass[b]
    m.body_mass[b] = 0.3
    d = sm.make_data()
    ik = ArmIK(m, sm, "A1")
    ik.set_ready(d)
    r = _pick_cube(sm, d, ik, "O1", (0.05, 0.08))
    print(f"\nfriction grasp, 4 cm cube 0.3 kg: {r}")
    assert r["cube_dz"] > 0.095 and r["slip"] < 0.003


def test_grasp_weld_carries_an_object(scenes):
    """The grasp assist as the world uses it: switched on with the object between the fingers."""
    sm = scenes["stacking"]
    m = sm.model
    d = sm.make_data()
    ik = ArmIK(m, sm, "A1")
    ik.set_ready(d)
    tcp = sm.tcp_pose(d, "A1")[0]
    sm.place_object(d, "O1", tcp)
    mujoco.mj_forward(m, d)
    sm.attach(d, "A1", "O1")
    rel0 = sm.object_pose(d, "O1")[0] - sm.tcp_pose(d, "A1")[0]
    _drive(sm, d, {"A1": ik}, {"A1": tcp + np.array([0.10, 0.10, 0.05])}, T=1.5)
    rel1 = sm.object_pose(d, "O1")[0] - sm.tcp_pose(d, "A1")[0]
    assert np.linalg.norm(rel1 - rel0) < 0.005
    sm.detach(d, "A1")
    assert not d.eq_active.any()


# -- speed ----------------------------------------------------------------------------------


def test_physics_speed_dual_arm_tracking(scenes, capsys):
    """Measure (not assert) simulated s per wall s: assembly, both arms tracking, IK at 10 ms."""
    sm = scenes["assembly"]
    m = sm.model
    d = sm.make_data()
    iks = {r: ArmIK(m, sm, r) for r in sm.robots}
    for ik in iks.values():
        ik.set_ready(d)
    goals = {"A1": [np.array([-0.1, 0.05, 0.10]), np.array([-0.25, -0.12, 0.30])],
             "A2": [np.array([0.1, 0.05, 0.10]), np.array([0.25, -0.12, 0.30])]}
    sim_T = 4.0
    w0 = time.perf_counter()
    t_phys = t_ik = 0.0
    k = 0
    while d.time < sim_T:
        a = time.perf_counter()
        for r, ik in iks.items():
            g = goals[r][int(d.time // 1.0) % 2]
            d.ctrl[sm.robots[r].actuator_ids] = ik.solve(d, g, dt=IK_DT)
        b = time.perf_counter()
        for _ in range(SUB):
            mujoco.mj_step(m, d)
        t_ik += b - a
        t_phys += time.perf_counter() - b
        k += 1
    wall = time.perf_counter() - w0
    with capsys.disabled():
        print(f"\n[physics speed] assembly, 2 arms tracking: {d.time / wall:.1f} x real time "
              f"({d.time:.1f} s simulated in {wall:.2f} s wall; physics {t_phys:.2f} s = "
              f"{k * SUB / t_phys:.0f} steps/s, IK {1e3 * t_ik / (2 * k):.2f} ms per arm-step)")
    assert d.time >= sim_T
