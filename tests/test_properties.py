"""Property-based tests (hypothesis) of the reaction matrices, the engine and the trigger.

* Every built-in Ω_H is one-hot on every feature combination (Eq. 13 picks exactly one phase).
* ``CoefficientMatrix.from_truth_table`` round-trips a total assignment, and rejects gaps and
  contradictions.
* The engine, fed random observation streams built around a real kinematic run of each shipped
  task, keeps the invariants of the paper: one decision per robot, a monitor m_k (Eq. 9) with at
  most one active phase that agrees with the decision, a fail-safe HM that holds still where it
  stopped, finite targets; and it is deterministic (a fresh engine, and snapshot/restore, give the
  same decisions).
* The trigger's rate estimator follows a ramp's slope, and the hand-motion trigger ignores
  3 mm of sensor noise but sees a hand moving at 0.2 m/s.
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from startup import clear_start
from reactask.core import (CoefficientMatrix, CollabTerm, Engine, MatrixError, Mode, ObjectSpec,
                           Observation, Phase, Presence, RobotSpec, SubtaskSpec, TaskSpec,
                           TriggerParams, builtin_matrix)
from reactask.core.trigger import HumanMotion, RateEstimator
from reactask.eval.runner import run_episode
from reactask.specs import find_scenario, find_task
from reactask.worlds.kinematic import KinematicWorld

TASKS = ("stacking", "assembly", "packing")
ALL_F = list(itertools.product((0, 1), repeat=4))

# No example database: these tests must not write files next to the repository.
FAST = settings(max_examples=60, deadline=None, database=None)


# --------------------------------------------------------------------------------------------
# a. built-in matrices
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("literal", [False, True], ids=["table-I", "printed"])
@pytest.mark.parametrize("k", [1, 2, 3])
def test_builtin_matrix_is_one_hot_everywhere(k, literal):
    m = builtin_matrix(k, literal=literal)
    assert m.n_features == k + 1
    assert len(m.table) == 2 ** m.n_features
    for f in ALL_F:
        d = m.diag(f)
        assert all(v in (0, 1) for v in d), (f, d)
        assert sum(d) == 1, f"{m.name}: diag(Ω_H) for f={f} is {d}, not one-hot"
        assert m.phase(f) == d.index(1) + 1
        # Only the first n_features features are read.
        assert m.diag(f[: m.n_features] + (0,) * (4 - m.n_features)) == d


# --------------------------------------------------------------------------------------------
# b. truth tables
# --------------------------------------------------------------------------------------------


def _row(bits) -> str:
    return ", ".join(map(str, bits))


@st.composite
def total_assignments(draw):
    n = draw(st.integers(1, 4))
    combos = list(itertools.product((0, 1), repeat=n))
    phases = draw(st.lists(st.sampled_from((1, 2, 3)), min_size=len(combos),
                           max_size=len(combos)))
    return n, dict(zip(combos, phases))


@FAST
@given(total_assignments(), st.randoms(use_true_random=False))
def test_truth_table_round_trip(assignment, rnd):
    n, phase_of = assignment
    rows = [(_row(bits), ph) for bits, ph in phase_of.items()]
    rnd.shuffle(rows)
    m = CoefficientMatrix.from_truth_table("t", rows)
    assert m.n_features == n
    for bits, ph in phase_of.items():
        f = bits + (0,) * (4 - n)
        assert m.phase(f) == ph
        assert m.diag(f) == tuple(int(ph == j) for j in (1, 2, 3))
    # Duplicating a row (same phase) changes nothing.
    assert CoefficientMatrix.from_truth_table("t", rows + rows[:1]).table == m.table


@FAST
@given(total_assignments(), st.data())
def test_truth_table_missing_row_is_an_error(assignment, data):
    n, phase_of = assignment
    rows = [(_row(bits), ph) for bits, ph in phase_of.items()]
    drop = data.draw(st.integers(0, len(rows) - 1))
    missing = rows.pop(drop)
    # Explicit rows: every combination has exactly one, so removing one leaves a gap.
    with pytest.raises(MatrixError, match=r"no row covers f = \[" + missing[0].replace(" ", "")
                       + r"\]"):
        CoefficientMatrix.from_truth_table("t", rows)


@FAST
@given(total_assignments(), st.data())
def test_truth_table_contradiction_is_an_error(assignment, data):
    n, phase_of = assignment
    rows = [(_row(bits), ph) for bits, ph in phase_of.items()]
    k = data.draw(st.integers(0, len(rows) - 1))
    pattern, ph = rows[k]
    other = data.draw(st.sampled_from([p for p in (1, 2, 3) if p != ph]))
    pos = data.draw(st.integers(0, len(rows)))
    rows.insert(pos, (pattern, other))
    with pytest.raises(MatrixError, match="disagree"):
        CoefficientMatrix.from_truth_table("t", rows)


@FAST
@given(total_assignments(), st.data())
def test_truth_table_wildcard_contradiction_is_an_error(assignment, data):
    # A "-" row that overlaps an explicit row with another phase is a contradiction too.
    n, phase_of = assignment
    rows = [(_row(bits), ph) for bits, ph in phase_of.items()]
    bits = data.draw(st.sampled_from(sorted(phase_of)))
    ph = phase_of[bits]
    star = data.draw(st.integers(0, n - 1))
    pattern = ", ".join("-" if i == star else str(b) for i, b in enumerate(bits))
    other = data.draw(st.sampled_from([p for p in (1, 2, 3) if p != ph]))
    with pytest.raises(MatrixError, match="disagree"):
        CoefficientMatrix.from_truth_table("t", rows + [(pattern, other)])


def test_truth_table_bad_rows():
    with pytest.raises(MatrixError, match="features must be 0, 1 or -"):
        CoefficientMatrix.from_truth_table("t", [("1, 2", 1)])
    with pytest.raises(MatrixError, match="expected 2 features"):
        CoefficientMatrix.from_truth_table("t", [("1, 0", 1), ("1", 2)])
    with pytest.raises(MatrixError, match="phase must be 1, 2 or 3"):
        CoefficientMatrix.from_truth_table("t", [("-, -", 4)])
    with pytest.raises(MatrixError, match="row 1"):
        CoefficientMatrix.from_truth_table("t", [("-, -, -, -, -", 1)])
    with pytest.raises(MatrixError, match="at least one row"):
        CoefficientMatrix.from_truth_table("t", [])


def test_truth_table_too_many_features_message():
    with pytest.raises(MatrixError) as e:
        CoefficientMatrix.from_truth_table("t", [("-, -, -, -, -", 1)])
    assert "expected 1 to 4 features" in str(e.value)


# --------------------------------------------------------------------------------------------
# c. engine invariants under random observation streams
# --------------------------------------------------------------------------------------------

BOX_LO = np.array([-0.5, -0.4, -0.05])  # a 1 m box around the table (table top: z = 0)
BOX_SIZE = 1.0
STRIDE = 50  # ticks between the regularly kept configurations of a recorded run


class _RecordingWorld(KinematicWorld):
    def reset(self) -> None:
        super().reset()
        self.log: list[Observation] = []

    def observe(self) -> Observation:
        obs = super().observe()
        self.log.append(obs)
        return obs


@functools.lru_cache(maxsize=None)
def _base(task: str):
    """Positions seen along real kinematic runs of ``task`` (with a person where a scenario
    exists): every tick where some robot's (subtask, phase, mode) changes and the tick before it
    (so that replaying them in order makes the phases advance), plus one tick in STRIDE."""
    spec = find_task(task)
    scenarios = {"stacking": ["S-c", "S-f"]}.get(task, [None])
    log: list[Observation] = []
    keep: set[int] = set()
    for name in scenarios:
        sc = find_scenario(name) if name else None
        world = _RecordingWorld(spec, sc)
        labels: list[tuple] = []
        res = run_episode(spec, sc, world=world, on_tick=lambda t, tick: labels.append(
            tuple((d.subtask, d.phase, d.mode) for d in tick.decisions)))
        assert res.completed, res.failure
        assert len(labels) == len(world.log)
        off = len(log)
        keep |= {off + n for n in range(0, len(labels), STRIDE)}
        for n in range(1, len(labels)):
            if labels[n] != labels[n - 1]:
                keep |= {off + n - 1, off + n}
        log.extend(world.log)
    engine = Engine(spec)
    starts = {h.name: h.start or (0.0, 0.8, 0.25) for h in spec.humans}
    human_rows = [engine.entities.index(h) for h in engine.model.human_names]
    out = []
    for k in sorted(keep):
        p = log[k].positions.copy()
        if log[k].valid is not None:
            p[~log[k].valid] = np.nan
        for h, row in zip(engine.model.human_names, human_rows):
            if not np.isfinite(p[row]).all():
                p[row] = starts[h]
        out.append(p)
    return spec, tuple(out)


# Mostly absent (so that phases advance), often tracked, sometimes unknown.
_PRESENCE = st.sampled_from((Presence.ABSENT,) * 6 + (Presence.TRACKED,) * 3
                            + (Presence.UNKNOWN,))
_UNIT = st.floats(-1.0, 1.0, allow_nan=False)
_VEC = st.tuples(_UNIT, _UNIT, _UNIT)
# (entity, kind, vector): kind 0 teleport into the box, 1 jitter by up to 5 mm, 2 jitter by up
# to 3 cm, 3 invalid row, 4 NaN row.
_PERTURB = st.tuples(st.integers(0, 99), st.integers(0, 4), _VEC)


def _tick_strategy(n_humans: int):
    return st.tuples(
        st.integers(0, 3),  # advance in the base configurations
        st.floats(0.001, 0.1),  # dt
        st.tuples(*([_PRESENCE] * n_humans)),
        st.lists(_PERTURB, max_size=3),
    )


@st.composite
def streams(draw, task: str):
    spec, base = _base(task)
    n_humans = len(spec.humans)
    n_ent = base[0].shape[0]
    human_rows = Engine(spec).model.human_idx
    start = draw(st.integers(0, len(base) - 1))
    t = draw(st.floats(0.0, 5.0))
    ticks = draw(st.lists(_tick_strategy(n_humans), min_size=30, max_size=80))
    cur = start
    out = []
    for advance, dt, humans, perturb in ticks:
        cur = min(cur + advance, len(base) - 1)
        t += dt
        p = base[cur].copy()
        valid = np.ones(n_ent, dtype=bool)
        for h, pr in zip(human_rows, humans):
            if pr is Presence.ABSENT:  # reported absent: no pose (one in the cell is a conflict)
                valid[h] = False
        for ent, kind, v in perturb:
            e = ent % n_ent
            v = np.asarray(v)
            if kind == 0:
                p[e] = BOX_LO + BOX_SIZE * (v + 1.0) / 2.0
            elif kind == 1:
                p[e] = p[e] + 0.005 * v
            elif kind == 2:
                p[e] = p[e] + 0.03 * v
            elif kind == 3:
                valid[e] = False
            else:
                p[e, ent % 3] = np.nan
        out.append(Observation(time=t, positions=p, valid=valid, humans=tuple(humans)))
    return out


def _run(engine: Engine, stream) -> list:
    return [engine.step(obs) for obs in stream]


def _finite(v) -> bool:
    return all(math.isfinite(x) for x in v)


def _check_invariants(spec, stream):
    engine = Engine(spec)
    names = [r.name for r in spec.robots]
    n_rob = len(names)
    human_rows = engine.model.human_idx
    stop: list[tuple | None] = [None] * n_rob
    mode = [Mode.HM] * n_rob  # every robot starts stopped
    ticks = []
    for n, obs in enumerate(stream):
        tick = engine.step(obs)
        ticks.append(tick)
        ds = tick.decisions
        # (i) exactly one decision per robot, in robot order.
        assert [d.agent for d in ds] == names, n
        finite = np.isfinite(obs.positions).all(axis=1) & obs.valid
        failsafe = any(
            pr is Presence.UNKNOWN or (pr is Presence.TRACKED and not finite[row])
            for pr, row in zip(obs.humans, human_rows))
        for k, d in enumerate(ds):
            # Where the robot stops when it switches to HM at this tick (or, stopped without a
            # known pose since the start, its first valid pose).
            if d.mode is Mode.HM and (mode[k] is Mode.AM or stop[k] is None) and finite[k]:
                stop[k] = tuple(obs.positions[k].tolist())
            elif d.mode is Mode.HM and mode[k] is Mode.AM:
                # its own pose unknown as it stops: a stop with no target (hold where it is),
                # never an older stop point (N22)
                stop[k] = None
            switched = [s for s in tick.switches if s.agent == d.agent]
            assert len(switched) <= 1
            if mode[k] is not d.mode:
                assert switched and switched[0].to is d.mode, (n, d, tick.switches)
            else:
                assert not switched, (n, d, tick.switches)
            mode[k] = d.mode
            # (ii) m_k has at most one active phase and agrees with the decision.
            m = engine.monitor(d.agent)
            assert len(m) == 3 * len(spec.robots[k].subtasks)
            assert set(m) <= {0, 1} and sum(m) <= 1, (n, d, m)
            if (sum(m) == 1 and d.mode is Mode.AM and d.subtask is not None
                    and d.subtask >= 1 and d.phase is not None):
                assert m.index(1) == 3 * (d.subtask - 1) + (d.phase - 1), (n, d, m)
            # ... and a robot holding in HM is held at the phase its monitor is at.
            if sum(m) == 1 and d.mode is Mode.HM:
                assert m.index(1) == 3 * (d.subtask - 1) + (d.phase - 1), (n, d, m)
            # (iii) HM holds still where the robot stopped; fail safe on unknown humans.
            if d.mode is Mode.HM:
                assert d.target == stop[k], (n, d, stop[k])
                assert d.waiting
            if failsafe:
                assert d.mode is Mode.HM, (n, d, obs.humans)
            # (iv) phase is None iff subtask is None.
            assert (d.phase is None) == (d.subtask is None), (n, d)
            # (v) targets are finite.
            if d.target is not None:
                assert len(d.target) == 3 and _finite(d.target), (n, d)
    return engine, ticks


def _engine_properties(task, stream, cut):
    spec, _ = _base(task)
    engine, ticks = _check_invariants(spec, stream)
    # Determinism: a fresh engine on the same stream gives the same decisions and switches.
    again = _run(Engine(spec), stream)
    assert [tuple(t) for t in again] == [tuple(t) for t in ticks]
    # snapshot / restore mid-stream, then continue: the same as the uninterrupted run.
    cut = cut % (len(stream) + 1)
    e = Engine(spec)
    head = _run(e, stream[:cut])
    snap = e.snapshot()
    tail = _run(e, stream[cut:])
    assert head + tail == ticks
    e.restore(snap)
    assert _run(e, stream[cut:]) == ticks[cut:]
    fresh = Engine(spec)
    fresh.restore(snap)
    assert _run(fresh, stream[cut:]) == ticks[cut:]
    # restore() copies: running after restore does not change the snapshot.
    fresh2 = Engine(spec)
    fresh2.restore(snap)
    assert _run(fresh2, stream[cut:]) == ticks[cut:]


ENGINE = settings(max_examples=60, deadline=None, database=None,
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@pytest.mark.parametrize("task", TASKS)
def test_engine_invariants_and_determinism(task):
    _base(task)  # record once, outside the timed examples

    @ENGINE
    @given(streams(task), st.integers(0, 10 ** 6))
    def check(stream, cut):
        _engine_properties(task, stream, cut)

    check()


@pytest.mark.parametrize("task", TASKS)
def test_unperturbed_replay_makes_phases_advance(task):
    """The base configurations alone (no person, no noise) take every robot through every
    subtask whose object is ever in the world: the random streams start from states in which
    phases really advance."""
    spec, base = _base(task)
    engine = Engine(spec)
    seen = set()
    t = 0.0
    present = set()
    humans = tuple(Presence.ABSENT for _ in spec.humans)
    rows = engine.model.human_idx
    for n, p in enumerate([base[0]] * 7 + list(base)):  # 0.35 s to start: absent_hold
        t += 0.05
        valid = np.isfinite(p).all(axis=1)
        valid[rows] = False  # absent: no pose
        present |= {engine.entities[k] for k in np.flatnonzero(valid)}
        tick = engine.step(Observation(time=t, positions=p, valid=valid, humans=humans))
        for d in tick.decisions:
            assert (d.mode is Mode.AM) == (n >= 6), (n, d)
            seen.add((d.agent, d.subtask, d.phase))
    for r in spec.robots:
        expected = {i for i, s in enumerate(r.subtasks, start=1) if s.object in present}
        visited = {s for a, s, _ in seen if a == r.name and s}
        assert expected <= visited, (r.name, sorted(expected - visited))
        assert len(expected) >= 3
    for a, s, ph in seen:
        if s == 1:
            assert {(a, 1, j) for j in Phase} <= seen


def _two_arms() -> TaskSpec:
    """Two arms, one pick-and-place each; A2's leave reads A1's subtask (a condition that
    always holds), which relates them: their cut-points are ordered (N11)."""
    leave = CollabTerm("at_target(A1.1) or off_target(A1.1)", until=True)
    return TaskSpec(
        name="two-arms",
        robots=(RobotSpec("A1", (-0.2, -0.1, 0.3), (SubtaskSpec("P", (-0.1, 0.0, 0.02)),)),
                RobotSpec("A2", (0.2, -0.1, 0.3), (SubtaskSpec("Q", (0.1, 0.0, 0.02),
                                                               leave=leave),))),
        objects=(ObjectSpec("P", (-0.2, 0.2, 0.02)), ObjectSpec("Q", (0.2, 0.2, 0.02))),
    )


def test_cut_point_order_decision_matches_monitor():
    engine = Engine(_two_arms())
    home = {"A1": (-0.2, -0.1, 0.3), "A2": (0.2, -0.1, 0.3), "P": (-0.2, 0.2, 0.02),
            "Q": (0.2, 0.2, 0.02)}
    t = clear_start(engine, home)  # both approach their objects
    engine.step(engine.observation(t + 0.01, home, humans={"H": "unknown"}))  # both to HM
    # The person has put Q into A2's hand, and left: A1 cuts back to approach (first entered
    # at the start), A2 to manipulate (never entered, so it waits for A1's earlier cut-point).
    for n in range(2, 100):
        tick = engine.step(engine.observation(t + 0.01 * n, dict(home, Q=home["A2"]),
                                              humans={"H": "absent"}))
        if tick.switches:
            break
    cuts = {s.agent: (s.cut_subtask, s.cut_phase) for s in tick.switches}
    assert cuts == {"A1": (1, 1), "A2": (1, 2)}
    d2 = tick.decisions[1]
    assert d2.reason == "cut-point-order" and d2.mode is Mode.AM
    assert engine.monitor("A2") == (0, 1, 0)
    # The decision must name the phase the monitor is at (Eq. 9: m_k is one-hot at it).
    assert d2.phase is Phase.MANIPULATE, d2


# --------------------------------------------------------------------------------------------
# d. trigger estimators
# --------------------------------------------------------------------------------------------


def _ramp_estimate(a: float, b: float, t0: float, steps) -> float:
    """Feed value(t) = a + b t at t0 + cumulative steps until 2 s of samples; last estimate."""
    p = TriggerParams()
    est = RateEstimator(a + b * t0, t0, p.tau_fast, p.tau_slow)
    t = t0
    rate = 0.0
    steps = itertools.cycle(steps)
    while t - t0 < 2.0:
        t += next(steps)
        rate = est.update(a + b * t, t)
    return rate


_DTS = st.lists(st.floats(0.001, 0.02), min_size=1, max_size=400)


@settings(max_examples=40, deadline=None, database=None)
@given(a=st.floats(-2.0, 2.0), b=st.floats(-1.0, 1.0), t0=st.floats(0.0, 100.0), dts=_DTS)
def test_rate_estimator_tracks_ramp_slope(a, b, t0, dts):
    # dt <= 0.02 s: the discrete EMA pair has a relative bias of about dt^2 / (12 tau_f tau_s)
    # at a constant rate (0.4 % at 50 Hz) and up to about 1 % under irregular sampling.
    rate = _ramp_estimate(a, b, t0, dts)
    assert abs(rate - b) < 1e-3 + 0.015 * abs(b), (rate, b)


@settings(max_examples=40, deadline=None, database=None)
@given(a=st.floats(-2.0, 2.0), b=st.floats(-0.05, 0.05), t0=st.floats(0.0, 100.0), dts=_DTS)
def test_rate_estimator_converges_for_slow_ramps(a, b, t0, dts):
    # Around the trigger's thresholds (speed_on = 0.05 m/s) the estimate is within 1e-3.
    assert abs(_ramp_estimate(a, b, t0, dts) - b) < 1e-3


@settings(max_examples=30, deadline=None, database=None)
@given(a=st.floats(-2.0, 2.0), b=st.floats(-1.0, 1.0), t0=st.floats(0.0, 100.0),
       dts=st.lists(st.floats(0.0005, 0.002), min_size=1, max_size=50))
def test_rate_estimator_converges_when_sampled_fast(a, b, t0, dts):
    assert abs(_ramp_estimate(a, b, t0, dts) - b) < 1e-3


def test_rate_estimator_within_1e3_of_unit_ramp_at_50hz():
    rate = _ramp_estimate(0.0, 1.0, 0.0, [0.02])
    assert abs(rate - 1.0) < 1e-3, rate


def test_rate_estimator_ignores_repeated_time():
    p = TriggerParams()
    est = RateEstimator(0.0, 0.0, p.tau_fast, p.tau_slow)
    r1 = est.update(0.1, 0.1)
    assert est.update(5.0, 0.1) == r1  # dt = 0: no update


@pytest.mark.parametrize("seed", range(8))
def test_static_noisy_hand_is_not_moving(seed):
    rng = np.random.default_rng(seed)
    hm = HumanMotion(TriggerParams())
    base = np.array([0.1, 0.3, 0.15])
    states = []
    for n in range(201):  # 2 s at 100 Hz
        t = n * 0.01
        states.append(hm.update((base + rng.normal(0.0, 0.003, 3)).tolist(), t))
    assert states[0] is True  # a newly acquired hand counts as moving ...
    assert states[-1] is False  # ... and settles once seen to be still
    assert not any(states[-50:])


@pytest.mark.parametrize("seed", range(4))
def test_moving_hand_is_moving(seed):
    rng = np.random.default_rng(seed)
    hm = HumanMotion(TriggerParams())
    base = np.array([0.1, 0.3, 0.15])
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    for n in range(201):
        t = n * 0.01
        pos = base + 0.2 * t * direction + rng.normal(0.0, 0.003, 3)
        moving = hm.update(pos.tolist(), t)
        if t >= 0.5:
            assert moving, t
    assert abs(hm.speed - 0.2) < 0.05


def _stop_after(hm: HumanMotion, speed: float, rng=None, noise: float = 0.0) -> float:
    """Feed ``hm`` a hand moving at ``speed`` along x for 0.6 s, then standing there: the time
    from the stop to the first "still" (inf if never within 3 s)."""
    def jitter():
        return rng.normal(0.0, noise, 3) if rng is not None else np.zeros(3)
    t = 0.0
    for n in range(61):
        t = n * 0.01
        hm.update((np.array([speed * t, 0.0, 0.0]) + jitter()).tolist(), t)
    stop, x = t, speed * t
    for n in range(1, 301):
        t = stop + n * 0.01
        if not hm.update((np.array([x, 0.0, 0.0]) + jitter()).tolist(), t):
            return t - stop
    return math.inf


@pytest.mark.parametrize("speed", [0.2, 0.5, 1.0])
def test_a_hand_that_stops_is_still_within_settle(speed):
    """Paper-notes N27: still once its poses have stayed put for trigger.settle (0.38-0.42 s
    measured), at any speed, with a tracker's 3 mm of noise too; the speed estimate alone took
    1.1-1.6 s."""
    p = TriggerParams()
    assert _stop_after(HumanMotion(p), speed) <= p.settle + 0.05
    assert _stop_after(HumanMotion(p), speed, np.random.default_rng(1), 0.003) <= p.settle + 0.1


def test_a_hand_that_stops_is_still_within_settle_mutant(monkeypatch):
    """The window removed (a reference that moves every tick never ages): back to the speed
    estimate's tail, more than a second from 1 m/s."""
    real = HumanMotion.update

    def no_window(self, pos, t):
        self.since = None  # forgotten every tick: the window never lasts
        return real(self, pos, t)

    monkeypatch.setattr(HumanMotion, "update", no_window)
    assert _stop_after(HumanMotion(TriggerParams()), 1.0) > 1.0


def test_a_settled_hand_stays_still_while_the_estimate_decays_and_onset_still_sees_it_move():
    """After a settle by the window the speed estimate stays above speed_on for most of a
    second: it must not make the still hand moving again (chatter), and a hand that then moves
    is seen by the onset distance within a few ticks of 2 cm."""
    p = TriggerParams()
    hm = HumanMotion(p)
    assert _stop_after(hm, 1.0) <= p.settle + 0.05
    assert hm.speed > p.speed_on  # the estimate has not caught up ...
    t, x = hm.est[0].t, 0.6
    for n in range(1, 151):  # ... and for 1.5 s more of a still hand, still all along
        t = round(t + 0.01, 9)
        assert not hm.update([x, 0.0, 0.0], t), t
    for n in range(1, 20):  # then 1 m/s along y
        t = round(t + 0.01, 9)
        if hm.update([x, 0.01 * n, 0.0], t):
            break
    assert 0.01 * n <= p.onset_distance + 0.02, n
    assert hm.why == "onset"


def _mutant_trigger(old: str, new: str):
    """reactask.core.trigger with ``old`` (found once) replaced by ``new``."""
    from test_failsafe_mutants import _exec

    return _exec("trigger", [(old, new)])


def _ramp_settles(hm, speed: float, yaw: float, dz: float, seed: int):
    """A hand acquired at 0.3 m and moving at ``speed`` for 3 s, 3 mm of noise: the first time
    it is read as still (None: never)."""
    rng = np.random.default_rng(seed)
    u = np.array([math.cos(yaw), math.sin(yaw), dz])
    u /= np.linalg.norm(u)
    for n in range(301):
        t = n * 0.01
        if not hm.update((0.3 * u + speed * t * u + rng.normal(0.0, 0.003, 3)).tolist(), t):
            return t, hm.why
    return None


def _swing_settles(hm, amp: float, freq: float, direction, phase: float, seed: int):
    """A hand swinging ``amp`` either way at ``freq`` for 4 s, 3 mm of noise, 100 Hz: the first
    time the window reads it as still (None: never). (The speed estimate alone may settle a hand
    acquired at a turn, 0.4 s after it appears, as it did before N27; the onset distance then
    sees the swing. A settle by the window leaves the estimate disarmed.)"""
    rng = np.random.default_rng(seed)
    d = np.asarray(direction, float)
    d /= np.linalg.norm(d)
    base = np.array([0.3, 0.1, 1.0])
    for n in range(400):
        t = n * 0.01
        pos = base + d * amp * math.sin(2.0 * math.pi * freq * t + phase) \
            + rng.normal(0.0, 0.003, 3)
        if not hm.update(pos.tolist(), t) and not hm.armed:
            return t, hm.why
    return None


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.floats(0.04, 2.0), st.floats(-math.pi, math.pi), st.floats(-1.0, 1.0),
       st.integers(0, 2**31 - 1))
def test_a_hand_moving_faster_than_the_window_is_never_settled_by_it(speed, yaw, dz, seed):
    """A hand moving at 4 cm/s or more, any way, with 3 mm of noise: once seen moving it stays
    moving for 3 s (the window settles a hand only if a line through its poses is slower than
    speed_off, 2.5 cm/s, by twice its standard error)."""
    assert _ramp_settles(HumanMotion(TriggerParams()), speed, yaw, dz, seed) is None


def test_the_window_without_its_line_settles_a_hand_at_4_cm_s_mutant():
    """CI, 2026-12-20: with the window's distance test alone, this hand at 4 cm/s was read as
    still 1.89 s in (its two ends' noise beat the 1 cm); the line through its poses is not
    fooled (paper-notes N27)."""
    assert _ramp_settles(HumanMotion(TriggerParams()), 0.04, 0.0, 0.0, 7122) is None
    mod = _mutant_trigger("and self._fit_still(p, t - ref[1])", "and True")
    assert _ramp_settles(mod.HumanMotion(TriggerParams()), 0.04, 0.0, 0.0, 7122) is not None


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.floats(0.02, 0.05), st.floats(0.7, 3.0),
       st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
           lambda v: math.hypot(*v) > 0.1),
       st.floats(0.0, 2.0 * math.pi), st.integers(0, 2**31 - 1))
def test_a_hand_swinging_back_and_forth_is_never_settled(amp, freq, direction, phase, seed):
    """A hand swinging 2-5 cm either way (more than onset_distance) at 0.7-3 Hz, any direction,
    3 mm of noise: moving on every tick of 4 s. At each turn it stays within the window for up
    to half a second, and a line through the turn is flat; the parabola's acceleration is not."""
    assert _swing_settles(HumanMotion(TriggerParams()), amp, freq, direction, phase, seed) is None


def test_the_window_without_its_parabola_settles_a_swinging_hand_mutant():
    """The acceleration test removed: a hand swinging 3 cm either way at 0.7 Hz (13 cm/s at its
    fastest) is read as still at a turn, for three of six noise draws."""
    assert all(_swing_settles(HumanMotion(TriggerParams()), 0.03, 0.7, (1, 0, 0), 0.0, s) is None
               for s in range(6))
    mod = _mutant_trigger(" and slope + 0.5 * span * math.sqrt(acc2) < p.speed_off)", ")")
    assert sum(_swing_settles(mod.HumanMotion(TriggerParams()), 0.03, 0.7, (1, 0, 0), 0.0, s)
               is not None for s in range(6)) >= 2


def test_a_wider_window_settles_a_swinging_hand_mutant():
    """The window 2.5 onset distances wide instead of half of one: it holds a hand swinging 2 cm
    either way at 0.7 Hz for whole swings, through which a line is flat and a parabola a poor
    fit, and the hand is read as still within 1.5 s (the property above forbids it)."""
    mod = _mutant_trigger("near = 0.5 * p.onset_distance", "near = 2.5 * p.onset_distance")
    assert _swing_settles(mod.HumanMotion(TriggerParams()), 0.02, 0.7, (1, 0, 0), 0.0, 0) \
        is not None


def test_hand_that_stops_settles_and_unknown_is_moving():
    p = TriggerParams()
    hm = HumanMotion(p)
    t = 0.0
    for n in range(100):
        t = n * 0.01
        hm.update([0.2 * t, 0.0, 0.0], t)
    assert hm.moving
    stop = t
    for n in range(1, 150):
        t = stop + n * 0.01
        hm.update([0.2 * stop, 0.0, 0.0], t)
    assert not hm.moving
    assert hm.unknown(t + 0.01) is True and hm.moving
    assert hm.absent() is False and not hm.moving and hm.est is None
