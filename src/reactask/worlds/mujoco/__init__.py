"""MuJoCo physics world pieces: a UR5e-class arm in our own MJCF, the scene of a task spec, IK.

Needs the ``sim`` extra (mujoco, mink with daqp). Nothing is downloaded: the robot model is
generated in :mod:`.arm`.

* :func:`arm_mjcf` -- one arm + gripper as a standalone MJCF document with prefixed names;
* :func:`build_scene` -> :class:`SceneModel` -- the compiled model of a task spec and its index
  maps (robots, objects, humans, grasp welds);
* :class:`ArmIK` -- mink differential IK for one robot's TCP (joint position targets).
"""

from .arm import arm_mjcf, base_yaw_facing, dh_forward, finger_ctrl
from .ik import ArmIK, down_quat, tilt_from_down
from .scene import HumanIndex, ObjectIndex, RobotIndex, SceneModel, build_scene, weld_name

__all__ = ["ArmIK", "HumanIndex", "ObjectIndex", "RobotIndex", "SceneModel", "arm_mjcf",
           "base_yaw_facing", "build_scene", "dh_forward", "down_quat", "finger_ctrl",
           "tilt_from_down", "weld_name"]
