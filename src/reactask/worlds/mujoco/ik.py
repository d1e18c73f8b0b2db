"""Differential inverse kinematics for one arm of a scene, with mink (QP solver: daqp).

Each :class:`ArmIK` keeps a :class:`mink.Configuration` over the **full scene model** (so that
a later collision-avoidance limit can see the other arm, the objects and the people) and lets
only its own robot's six arm joints move: every other degree of freedom (the other arm, all
fingers, the objects' free joints) is frozen with a :class:`mink.DofFreezingTask` passed as an
*equality constraint* of the QP, which mink solves exactly, as if those DoFs were deleted.

One call of :meth:`ArmIK.solve` is one IK step of ``dt`` seconds:

* tasks: a :class:`mink.FrameTask` on the robot's TCP site (position cost 1, orientation cost
  0.1: position wins when both cannot be met) and a :class:`mink.PostureTask` toward the robot's
  ready pose on its six joints (cost 0.01: it only matters where the frame task leaves freedom,
  near singularities, or with a free yaw);
* limits: :class:`mink.ConfigurationLimit` (joint ranges) and :class:`mink.VelocityLimit`
  (2 rad/s per arm joint); Levenberg-Marquardt damping 1e-3;
* the TCP target is approached at no more than ``max_speed`` m/s (default: the robot's
  ``speed`` from the task spec): the frame task gets a target that is at most ``max_speed*dt``
  from the commanded TCP, so a far target yields a straight line at constant speed.

The IK integrates its own *commanded* joint vector (the position-servo reference) instead of
restarting from the measured joints each step: a position servo always lags its reference, and
restarting from the measured state would make the commanded motion crawl. The command is
re-seeded from ``data`` on the first call, after :meth:`ArmIK.reset`/:meth:`ArmIK.set_ready`,
and whenever the measured joints are more than ``resync_tol`` rad away (the arm is blocked).

Orientation: ``target_quat`` (w, x, y, z) of the TCP frame (z = approach, x = the fingers'
closing direction); when it is None the TCP points straight down, with the yaw (the heading of
the closing direction) given by ``yaw`` in radians, or left free (kept where it is) if ``yaw`` is
None as well.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import mink
import mujoco
import numpy as np

if TYPE_CHECKING:
    from .scene import SceneModel

SOLVER = "daqp"
# Arm-arm collision avoidance (mink.CollisionAvoidanceLimit): keep 2 cm between two arms'
# geoms, active from 8 cm (seen: without it, in packing one arm's gripper hit the other's wrist).
AVOID_MIN = 0.02
AVOID_DETECT = 0.08
DOWN = np.diag([1.0, -1.0, -1.0])  # TCP rotation pointing down, fingers closing along world x


def down_quat(yaw: float = 0.0) -> np.ndarray:
    """(w, x, y, z) of the top-down TCP orientation whose closing axis points at ``yaw``."""
    return np.array([0.0, np.cos(yaw / 2), np.sin(yaw / 2), 0.0])


def _mat_to_quat(R: np.ndarray) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).reshape(9))
    return q


def _level(R: np.ndarray) -> np.ndarray:
    """``R`` turned by the smallest rotation that makes its z axis point straight down."""
    z = R[:, 2]
    down = np.array([0.0, 0.0, -1.0])
    axis = np.cross(z, down)
    s, c = float(np.linalg.norm(axis)), float(z @ down)
    if s < 1e-9:
        if c > 0:
            return R.copy()
        axis, s, c = R[:, 0], 0.0, -1.0  # upside down: turn half a turn about the closing axis
        k = axis / np.linalg.norm(axis)
    else:
        k = axis / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return (np.eye(3) + s * K + (1 - c) * (K @ K)) @ R


def tilt_from_down(R: np.ndarray) -> float:
    """Angle (rad) between the TCP's approach axis (z) and world -z."""
    return float(np.arccos(np.clip(-R[2, 2], -1.0, 1.0)))


class JointClip:
    """Clips a model's limited hinge/slide joints into their ranges, in place (a soft limit may
    overshoot a bit). The joints are found once: this runs every IK step."""

    def __init__(self, model: mujoco.MjModel, margin: float = 1e-6) -> None:
        scalar = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
        js = [j for j in range(model.njnt)
              if model.jnt_limited[j] and int(model.jnt_type[j]) in scalar]
        self.adr = np.array([model.jnt_qposadr[j] for j in js], dtype=int)
        self.lo = np.array([model.jnt_range[j][0] + margin for j in js], dtype=float)
        self.hi = np.array([model.jnt_range[j][1] - margin for j in js], dtype=float)

    def __call__(self, q: np.ndarray) -> None:
        if self.adr.size:
            q[self.adr] = np.minimum(np.maximum(q[self.adr], self.lo), self.hi)


class _ArmProblem:
    """The mink tasks, limits and constraints of one arm in one model (shared by both users)."""

    def __init__(self, model: mujoco.MjModel, joint_names: Sequence[str], site: str, *,
                 max_joint_speed: float, position_cost: float, orientation_cost: float,
                 posture_cost: float, collision_pairs=None) -> None:
        self.model = model
        self.cfg = mink.Configuration(model)
        jids = [model.joint(n).id for n in joint_names]
        self.qadr = np.array([model.jnt_qposadr[j] for j in jids])
        self.dadr = np.array([model.jnt_dofadr[j] for j in jids])
        self.site = site
        self.frame = mink.FrameTask(site, "site", position_cost=position_cost,
                                    orientation_cost=orientation_cost, lm_damping=0.0)
        cost = np.zeros(model.nv)
        cost[self.dadr] = posture_cost
        self.posture = mink.PostureTask(model, cost=cost)
        self.tasks = [self.frame, self.posture]
        self.limits = [mink.ConfigurationLimit(model),
                       mink.VelocityLimit(model, {n: max_joint_speed for n in joint_names})]
        if collision_pairs:
            self.limits.append(mink.CollisionAvoidanceLimit(
                model, collision_pairs, minimum_distance_from_collisions=AVOID_MIN,
                collision_detection_distance=AVOID_DETECT))
        others = sorted(set(range(model.nv)) - set(int(d) for d in self.dadr))
        self.constraints = [mink.DofFreezingTask(model, dof_indices=others)] if others else []

    def tcp(self) -> tuple[np.ndarray, np.ndarray]:
        T = self.cfg.get_transform_frame_to_world(self.site, "site")
        return T.translation().copy(), T.rotation().as_matrix().copy()

    def step(self, target_pos: np.ndarray, target_R: np.ndarray, dt: float,
             damping: float) -> None:
        self.frame.set_target(mink.SE3.from_rotation_and_translation(
            mink.SO3(_mat_to_quat(target_R)), np.asarray(target_pos, dtype=float)))
        v = mink.solve_ik(self.cfg, self.tasks, dt, SOLVER, damping=damping, limits=self.limits,
                          constraints=self.constraints)
        self.cfg.integrate_inplace(v, dt)


def solve_pose(model: mujoco.MjModel, joint_names: Sequence[str], site: str,
               target_pos: Sequence[float], target_quat: Sequence[float], q0: np.ndarray, *,
               iters: int = 400, tol: float = 1e-6) -> np.ndarray:
    """Kinematic IK to convergence (no physics): the model's qpos that puts ``site`` at the pose.

    Starts from ``q0`` (a full qpos) and moves only ``joint_names``; the posture task pulls
    toward ``q0``. Returns the full qpos. Used to place a robot's ready pose at its home.
    """
    prob = _ArmProblem(model, joint_names, site, max_joint_speed=10.0, position_cost=1.0,
                       orientation_cost=1.0, posture_cost=1e-3)
    q = np.array(q0, dtype=float)
    prob.cfg.update(q)
    prob.posture.set_target(q)
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, np.asarray(target_quat, dtype=float))
    R = R.reshape(3, 3)
    for _ in range(iters):
        prob.step(np.asarray(target_pos, float), R, 0.05, 1e-6)
        p, Rc = prob.tcp()
        if np.linalg.norm(p - target_pos) < tol and np.linalg.norm(Rc - R) < 10 * tol:
            break
    return prob.cfg.q


class ArmIK:
    """Joint position targets for one robot of a scene (see the module docstring)."""

    def __init__(self, model: mujoco.MjModel, scene_model: "SceneModel", robot: str, *,
                 max_speed: float | None = None, max_joint_speed: float = 2.0,
                 position_cost: float = 1.0, orientation_cost: float = 0.1,
                 posture_cost: float = 1e-2, damping: float = 1e-3,
                 resync_tol: float = 0.25, avoid_robots: bool = True) -> None:
        if robot not in scene_model.robots:
            raise KeyError(f"no robot {robot!r} in the scene; robots are "
                           f"{', '.join(scene_model.robots)}")
        self.model = model
        self._clip = JointClip(model)
        self.scene = scene_model
        self.robot = robot
        self.index = scene_model.robots[robot]
        self.joint_names = self.index.joint_names
        if max_speed is None:
            max_speed = {r.name: r.speed for r in scene_model.spec.robots}[robot]
        self.max_speed = float(max_speed)
        self.damping = float(damping)
        self.resync_tol = float(resync_tol)
        pairs = None
        if avoid_robots and len(scene_model.robots) > 1:
            def geoms(body_ids):
                return [int(g) for g in range(model.ngeom)
                        if model.geom_bodyid[g] in set(int(b) for b in body_ids)
                        and model.geom_contype[g]]
            own = geoms(self.index.body_ids)
            others = [g for name, r in scene_model.robots.items() if name != robot
                      for g in geoms(r.body_ids)]
            pairs = [(own, others)]
        self._p = _ArmProblem(model, self.joint_names, model.site(self.index.tcp_site_id).name,
                              max_joint_speed=max_joint_speed, position_cost=position_cost,
                              orientation_cost=orientation_cost, posture_cost=posture_cost,
                              collision_pairs=pairs)
        self.qadr = self._p.qadr
        self.ready_q = np.array(self.index.ready_q, dtype=float)
        self._q_cmd: np.ndarray | None = None
        self.n_failed = 0  # QP steps without a solution (the last command was kept)

    # -- state -----------------------------------------------------------------------------

    @property
    def configuration(self) -> mink.Configuration:
        """The mink configuration (full scene model) the IK integrates."""
        return self._p.cfg

    @property
    def q_cmd(self) -> np.ndarray | None:
        """The commanded joint vector of the last step (None before the first)."""
        return None if self._q_cmd is None else self._q_cmd.copy()

    def reset(self, data: mujoco.MjData | None = None) -> None:
        """Forget the commanded joints; the next :meth:`solve` starts from the measured ones
        (or from ``data`` now, if given)."""
        self._q_cmd = None if data is None else data.qpos[self.qadr].copy()

    def set_ready(self, data: mujoco.MjData) -> None:
        """Put this robot at its ready configuration (joints, zero velocity, servo targets, fingers
        open) and run forward kinematics. :meth:`SceneModel.set_ready` does all robots."""
        self.scene.set_robot_ready(data, self.robot)
        mujoco.mj_forward(self.model, data)
        self._q_cmd = self.ready_q.copy()

    def commanded_tcp(self, data: mujoco.MjData) -> np.ndarray:
        """TCP position of the commanded joints (the measured one before the first step)."""
        if self._q_cmd is None:
            return self.tcp_pose(data)[0]
        return self._p.tcp()[0]

    def tcp_pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Measured TCP position and rotation matrix (from ``data``'s last forward kinematics)."""
        sid = self.index.tcp_site_id
        return data.site_xpos[sid].copy(), data.site_xmat[sid].reshape(3, 3).copy()

    # -- the step --------------------------------------------------------------------------

    def _load(self, data: mujoco.MjData) -> None:
        q_meas = data.qpos[self.qadr]
        if self._q_cmd is None or np.max(np.abs(self._q_cmd - q_meas)) > self.resync_tol:
            self._q_cmd = q_meas.copy()
        q = data.qpos.copy()
        q[self.qadr] = self._q_cmd
        self._clip(q)
        self._p.cfg.update(q)
        post = q.copy()
        post[self.qadr] = self.ready_q
        self._p.posture.set_target(post)

    def solve(self, data: mujoco.MjData, target_pos: Sequence[float],
              target_quat: Sequence[float] | None = None, dt: float = 0.01,
              yaw: float | None = None) -> np.ndarray:
        """One IK step of ``dt`` s toward the TCP pose; the robot's 6 joint position targets.

        Write the result into ``data.ctrl[index.actuator_ids]`` (position servos).
        """
        self._load(data)
        p_cmd, R_cmd = self._p.tcp()
        target = np.asarray(target_pos, dtype=float)
        step = target - p_cmd
        dist = float(np.linalg.norm(step))
        reach = self.max_speed * dt
        if dist > reach:
            target = p_cmd + step * (reach / dist)
        if target_quat is not None:
            R = np.empty(9)
            mujoco.mju_quat2Mat(R, np.asarray(target_quat, dtype=float))
            R_t = R.reshape(3, 3)
        elif yaw is not None:
            c, s = np.cos(yaw), np.sin(yaw)
            R_t = np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])
        else:
            R_t = _level(R_cmd)
        try:
            self._p.step(target, R_t, dt, self.damping)
        except mink.NoSolutionFound:
            self.n_failed += 1  # keep the last command rather than fail mid-motion
            return self._q_cmd.copy()
        self._q_cmd = self._p.cfg.data.qpos[self.qadr].copy()
        return self._q_cmd.copy()
