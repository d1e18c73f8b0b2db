"""The kinematic world's contact rules (issue 11, item 4): a push moves an object only the way
the finger presses into it, a fix only presses it down, and neither acts without contact."""

import math

import pytest

from reactask.core.types import Decision, Mode, Phase
from reactask.specs import find_task
from reactask.worlds.kinematic import KinematicWorld


def _push(world, target):
    """A2 in the manipulate phase of its push of YR (subtask 2), driving to ``target``; A1
    idle where it is."""
    a1 = Decision("A1", Mode.AM, None, None, False, None, False, "done")
    a2 = Decision("A2", Mode.AM, 2, Phase.MANIPULATE, False, tuple(target), False)
    world.step((a1, a2))


@pytest.fixture
def world():
    spec = find_task("assembly")
    w = KinematicWorld(spec)
    yr = w.objects["YR"]
    off = w._objspec["YR"].handles["push"]  # +x side: the finger presses toward -x
    w.ee["A2"] = [yr[0] + off[0], yr[1] + off[1], yr[2] + off[2]]
    return w


def test_a_push_moves_the_object_along_the_way_it_presses(world):
    y0 = list(world.objects["YR"])
    ee = list(world.ee["A2"])
    for _ in range(10):
        _push(world, (ee[0] - 0.05, ee[1], ee[2]))
    y1 = world.objects["YR"]
    assert y1[0] < y0[0] - 0.01  # pushed toward -x
    assert y1[1] == pytest.approx(y0[1]) and y1[2] == pytest.approx(y0[2])


def test_a_push_neither_pulls_nor_drags_sideways(world):
    y0 = list(world.objects["YR"])
    ee = list(world.ee["A2"])
    for _ in range(10):  # away from the object (+x) and sideways (+y)
        _push(world, (ee[0] + 0.05, ee[1] + 0.05, ee[2] + 0.05))
    assert world.objects["YR"] == pytest.approx(y0)


def test_no_push_without_contact(world):
    ee = world.ee["A2"]
    world.ee["A2"] = [ee[0] + 0.05, ee[1], ee[2]]  # 5 cm off the contact point
    y0 = list(world.objects["YR"])
    for _ in range(30):  # toward and past the object
        _push(world, (y0[0] - 0.2, y0[1], world.ee["A2"][2]))
    # the finger travels 9 cm, reaches contact (1.5 engage tolerances off the point) after about
    # 3.5 cm and pushes only from then on
    moved = y0[0] - world.objects["YR"][0]
    travel = 0.3 * 30 * 0.01
    assert travel - 0.05 < moved < travel - 0.05 + 1.5 * world.spec.tolerances.engage + 1e-9
    assert math.isclose(world.objects["YR"][1], y0[1])
