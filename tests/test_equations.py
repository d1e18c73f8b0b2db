"""Tier 1: each equation of the paper on hand-worked numbers."""

import math

import pytest

from reactask.core import TABLE_I, CoefficientMatrix, MatrixError, builtin_matrix
from reactask.core.monitor import (active_coefficient, environmental_features, feature_vector,
                                   first_active, heaviside, monitor, monitor_at, omega,
                                   phase_priority)
from reactask.core.trigger import (RateEstimator, contribution_trigger, human_moving_trigger,
                                   mode_trigger)
from reactask.specs.paper_tables import ROWS, find_row


# -- Eq. (2)-(3): features -------------------------------------------------------------------

def test_heaviside_is_strict_and_uses_the_tolerance():
    assert heaviside(0.0) == 0          # Eq. (3): 1 only for x > 0
    assert heaviside(1e-9) == 1
    assert heaviside(-0.5) == 0
    assert heaviside(0.009, 0.01) == 0  # within ε: reached
    assert heaviside(0.011, 0.01) == 1


def test_feature_vector_robot_at_object_object_off_target_robot_away_from_home():
    # x_k = (0,0,0.1), o = (0,0,0.1), o* = (0.3,0,0.1), y = (0,-0.2,0.3)
    x, o, o_star, y = (0, 0, 0.1), (0, 0, 0.1), (0.3, 0, 0.1), (0, -0.2, 0.3)
    d1, d2, d3 = math.dist(x, o), math.dist(o, o_star), math.dist(x, y)
    assert (d1, round(d2, 6), round(d3, 4)) == (0.0, 0.3, 0.2828)
    assert feature_vector(d1, d2, d3, (0.01, 0.01, 0.01)) == (0, 1, 1)


# -- Eq. (6)-(9): monitor -------------------------------------------------------------------

def test_omega_opens_each_phase_after_the_previous_one():
    # previous leave done, approach done, manipulate not done: Ω = diag(1, 1, 0)
    assert omega(0, 0, (0, 1, 1), (0, 0, 0)) == (1, 1, 0)
    # the collaboration vector of the previous leave still holds: approach stays shut
    assert omega(0, 1, (1, 1, 1), (0, 0, 0)) == (0, 0, 0)
    # r̄ of the approach holds (waiting for the partner): manipulate stays shut
    assert omega(0, 0, (0, 1, 1), (1, 0, 0)) == (1, 0, 0)


def test_phase_priority_single_active_phase_in_order():
    # approaching: r = (1,1,1), Ω = (1,0,0) -> p = (1,0,0)
    r = (1, 1, 1)
    assert phase_priority(1, omega(0, 0, r, (0, 0, 0)), r, (0, 0, 0)) == (1, 0, 0)
    # at the object: r = (0,1,1) -> manipulate
    r = (0, 1, 1)
    assert phase_priority(1, omega(0, 0, r, (0, 0, 0)), r, (0, 0, 0)) == (0, 1, 0)
    # object at target, robot not home: r = (0,0,1) -> leave
    r = (0, 0, 1)
    assert phase_priority(1, omega(0, 0, r, (0, 0, 0)), r, (0, 0, 0)) == (0, 0, 1)
    # a hold: object at target (r2 = 0) but r̄2 = 1 keeps manipulate active (a "wait")
    r, rb = (0, 0, 1), (0, 1, 0)
    assert phase_priority(1, omega(0, 0, r, rb), r, rb) == (0, 1, 0)
    # a = 0 silences everything
    assert phase_priority(0, (1, 1, 1), (1, 1, 1), (0, 0, 0)) == (0, 0, 0)


def test_eq8_literally_makes_the_leave_phase_unreachable():
    # The contradiction the issue names: leave needs Ω_33 = ¬r^{i2} = 1, but then a = r^{i2} = 0.
    r = (1, 0, 1)  # robot released the object at its target, still far from home
    a = active_coefficient(prev_pending=0, pending=r[1])
    assert a == 0
    assert phase_priority(a, omega(0, 0, r, (0, 0, 0)), r, (0, 0, 0)) == (0, 0, 0)


def test_active_coefficient_and_first_active():
    assert active_coefficient(0, 1) == 1
    assert active_coefficient(1, 1) == 0            # previous not done
    assert active_coefficient(0, 0) == 0            # goal met
    assert active_coefficient(0, 1, latest_target=False) == 0  # object has a new target
    # S-(c): O2 moved away while S3 runs: pending = (0, 1, 1) -> i* = 2
    assert first_active([0, 1, 1]) == 2
    # nothing pending -> no active subtask
    assert first_active([0, 0, 0]) is None
    # a silenced subtask does not block the next one
    assert first_active([1, 1], latest=[False, True]) == 2


def test_monitor_stacks_priorities_and_is_one_hot():
    assert monitor([(0, 0, 0), (0, 1, 0)]) == (0, 0, 0, 0, 1, 0)
    assert monitor_at(3, 2, 3) == (0, 0, 0, 0, 0, 1, 0, 0, 0)
    assert monitor_at(3, None, None) == (0,) * 9


# -- Sec. IV.B: environmental features --------------------------------------------------------

def test_environmental_features_s_c():
    # interrupted i = 3, pending, robot holds O3 (f2 = 0), hand away, i* = 2 -> f4 = 1(3-2) = 1
    assert environmental_features(1, 0, 1, 3, 2) == (1, 0, 1, 1)
    # i* later than i (A-(b): S4 done by the person, i* = 5 > 3) -> f4 = 0
    assert environmental_features(0, 0, 1, 3, 5) == (0, 0, 1, 0)
    assert environmental_features(0, 1, 1, 1, None) == (0, 1, 1, 0)


# -- Eq. (14)-(16), Table I -------------------------------------------------------------------

@pytest.mark.parametrize("k", [1, 2, 3])
def test_builtin_matrices_reproduce_table_i(k):
    m = builtin_matrix(k)
    table = CoefficientMatrix.from_truth_table(f"table-I-{k}", TABLE_I[k])
    assert m.table == table.table


def test_omega_h3_hand_worked():
    m = builtin_matrix(3)
    # f = [1,0,1,1]: ω1 = f1 f2 (1-f4) + (1-f2) f4 = 0 + 1 = 1; ω2 = 0; ω3 = 0
    assert m.diag((1, 0, 1, 1)) == (1, 0, 0) and m.phase((1, 0, 1, 1)) == 1
    # f = [1,0,0,0]: both touching -> leave
    assert m.diag((1, 0, 0, 0)) == (0, 0, 1)
    # f = [0,1,0,1]: reactivated, robot free -> leave
    assert m.diag((0, 1, 0, 1)) == (0, 0, 1)


def test_printed_eq15_eq16_contradict_table_i_only_at_f1_f2_1_f3_0():
    for k in (2, 3):
        fixed, printed = builtin_matrix(k), builtin_matrix(k, literal=True)
        differ = [i for i in range(len(fixed.table)) if fixed.table[i] != printed.table[i]]
        n = fixed.n_features
        combos = [tuple((i >> (n - 1 - b)) & 1 for b in range(n)) for i in differ]
        assert combos and all(c[0] == 1 and c[1] == 1 and c[2] == 0 for c in combos)
        if k == 3:
            assert all(c[3] == 0 for c in combos)
    # Eq. (14) agrees with Table I as printed
    assert builtin_matrix(1).table == builtin_matrix(1, literal=True).table


@pytest.mark.parametrize("row", ROWS, ids=lambda r: r.case)
@pytest.mark.parametrize("k", [1, 2, 3])
def test_every_row_of_tables_ii_to_iv(row, k):
    m = builtin_matrix(k)
    assert (m.diag(row.features), m.phase(row.features)) == row.expected[k]


def test_the_two_misprinted_table_entries():
    assert find_row("A-(c)-A2").printed[3] == ((0, 0, 1), 1)   # diag says 3, j* says 1
    assert builtin_matrix(3).diag(find_row("A-(c)-A2").features) == (1, 0, 0)
    assert find_row("P-(c)-2-A1").printed[1] == ((0, 1, 0), 3)  # diag says 2, j* says 3
    assert builtin_matrix(1).diag(find_row("P-(c)-2-A1").features) == (0, 0, 1)


def test_truth_table_errors():
    with pytest.raises(MatrixError, match="no row covers"):
        CoefficientMatrix.from_truth_table("x", [("1,-", 1)])
    with pytest.raises(MatrixError, match="disagree"):
        CoefficientMatrix.from_truth_table("x", [("-,-", 1), ("1,1", 2)])
    with pytest.raises(MatrixError, match="phase must be"):
        CoefficientMatrix.from_truth_table("x", [("-,-", 4)])


# -- Eq. (10): mode trigger -------------------------------------------------------------------

def test_mode_trigger_sum_is_an_or():
    assert mode_trigger(0, 0) == 0
    assert mode_trigger(1, 0) == mode_trigger(0, 1) == mode_trigger(1, 1) == 1
    assert human_moving_trigger(0.04, 0.05) == 0 and human_moving_trigger(0.06, 0.05) == 1


def test_contribution_trigger_polarity():
    # a feature entering positively contributes when it decreases (1(-φ̇))
    assert contribution_trigger([(-0.05, True)], 0.01) == 1
    assert contribution_trigger([(+0.05, True)], 0.01) == 0
    # under a NOT the opposite change contributes (the note after Eq. 10)
    assert contribution_trigger([(+0.05, False)], 0.01) == 1
    assert contribution_trigger([(-0.05, False)], 0.01) == 0
    assert contribution_trigger([(-0.005, True)], 0.01) == 0  # below ε: no change


def test_h_e_watches_what_a_person_can_change_not_a_robots_way_home():
    """Eq. (10)'s φ_l of r̄^{i2}, as the engine watches them (paper-notes N25): packing's A2
    holds its last fix "until at_home(A1.4)" — only A1 moves A1 home, so h_e watches nothing
    of it (d^{42} alone); every other r̄^{i2} of the task reads a contact, a nearness or an
    object, and keeps its literals."""
    from reactask.core.model import TaskModel
    from reactask.specs import find_task

    m = TaskModel(find_task("packing"))
    a1, a2 = m.robots
    assert [len(s.rbar2_literals) > 0 for s in a1.subtasks] == [True] * 4
    assert [len(s.rbar2_literals) > 0 for s in a2.subtasks] == [True, True, True, False]


def test_rate_estimator_slope_of_a_ramp_is_exact_at_any_sampling():
    est = RateEstimator(0.0, 0.0, 0.04, 0.2)
    t, rate = 0.0, 0.0
    for n in range(300):  # a ramp at -0.1 m/s, sampled every 1..20 ms
        t += 0.001 + 0.019 * ((n * 7919) % 13) / 12
        rate = est.update(-0.1 * t, t)
    assert rate == pytest.approx(-0.1, rel=1e-9)
