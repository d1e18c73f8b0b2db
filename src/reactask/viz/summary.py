"""Text summaries of reactask run results (no plotting dependency).

Depends only on the run-result dict shape of ``reactask run --json``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

__all__ = ["text_summary"]

PHASE_LETTER: dict[str, str] = {
    "approach": "a",
    "manipulate": "m",
    "leave": "l",
    "wait": "w",
    "idle": "i",
}


def _timeline(result: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    return list(result.get("timeline") or [])


def _switches(result: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    switches = list(result.get("mode_switches") or [])
    return sorted(switches, key=lambda s: float(s.get("time") or 0.0))


def _agent_order(result: Mapping[str, Any]) -> list[str]:
    """Robot agents in order of first appearance (timeline, then switches)."""
    seen: dict[str, None] = {}
    for item in _timeline(result) + list(result.get("mode_switches") or []):
        agent = item.get("agent")
        if agent is not None:
            seen.setdefault(str(agent), None)
    return list(seen)


def _is_drawn(seg: Mapping[str, Any]) -> bool:
    return seg.get("phase") != "idle"


def _fmt_num(x: Any) -> str:
    if isinstance(x, bool):
        return str(int(x))
    if isinstance(x, float) and x.is_integer():
        return str(int(x))
    return str(x)


def _fmt_vec(values: Iterable[Any]) -> str:
    return "[" + ",".join(_fmt_num(v) for v in values) + "]"


# ---------------------------------------------------------------------------
# text summary
# ---------------------------------------------------------------------------


def _compress(segments: Sequence[Mapping[str, Any]]) -> list[tuple[Any, list[str]]]:
    """Group consecutive non-idle segments by subtask -> phase tokens.

    Consecutive segments with equal (subtask, phase, mode) collapse into one
    token; HM tokens get an ``(HM)`` suffix.
    """
    groups: list[tuple[Any, list[str]]] = []
    last: tuple[Any, Any, Any] | None = None
    for seg in segments:
        if not _is_drawn(seg):
            last = None
            continue
        key = (seg.get("subtask"), seg.get("phase"), seg.get("mode"))
        if key == last:
            continue
        last = key
        token = PHASE_LETTER.get(str(key[1]), "?") + ("(HM)" if key[2] == "HM" else "")
        if groups and groups[-1][0] == key[0]:
            groups[-1][1].append(token)
        else:
            groups.append((key[0], [token]))
    return groups


def _hm_stats(segments: Sequence[Mapping[str, Any]]) -> tuple[int, float]:
    """Number of contiguous HM periods and total HM time of one agent."""
    periods, total, prev_end = 0, 0.0, None
    for seg in segments:
        if seg.get("mode") != "HM":
            prev_end = None
            continue
        start, end = float(seg.get("start") or 0.0), float(seg.get("end") or 0.0)
        if prev_end is None or abs(start - prev_end) > 1e-9:
            periods += 1
        total += end - start
        prev_end = end
    return periods, total


def _agent_line(agent: str, segments: Sequence[Mapping[str, Any]], width: int) -> str:
    parts = [
        f"{'-' if st is None else st}:{' '.join(tokens)}"
        for st, tokens in _compress(segments)
    ]
    periods, total = _hm_stats(segments)
    body = "  ".join(parts) if parts else "(no activity)"
    return f"{agent:<{width}}  {body}  | HM periods: {periods}, HM time: {total:.2f} s"


def _switch_line(sw: Mapping[str, Any]) -> str:
    t = float(sw.get("time") or 0.0)
    to = sw.get("to")
    line = f"  t={t:.2f} {sw.get('agent')} -> {to}"
    if to == "HM":
        line += f" ({sw.get('reason') or 'unknown'})"
    elif sw.get("reason") in ("start", "resume"):  # no cut-point: say why it moves again
        line += f" ({sw['reason']})"
    extras = []
    if sw.get("features") is not None:
        extras.append(f"f={_fmt_vec(sw['features'])}")
    if sw.get("omega_h") is not None:
        extras.append(f"Ω_H={_fmt_vec(sw['omega_h'])}")
    if sw.get("cut_phase") is not None:
        extras.append(f"j*={_fmt_num(sw['cut_phase'])}")
    if sw.get("next_subtask") is not None:
        extras.append(f"next={_fmt_num(sw['next_subtask'])}")
    return line + ("  " + " ".join(extras) if extras else "")


def _header(result: Mapping[str, Any]) -> str:
    sim_time = result.get("sim_time")
    sim = "n/a" if sim_time is None else f"{float(sim_time):.2f} s"
    method = result.get("method")
    return (
        f"task={result.get('task')}  scenario={result.get('scenario') or '-'}  "
        + (f"method={method}  " if method not in (None, "method") else "")
        + f"success={result.get('success')}  "
        + (f"completed={result.get('completed')}  " if "completed" in result else "")
        + f"sim_time={sim}"
    )


def text_summary(result: Mapping[str, Any]) -> str:
    """Readable, deterministic multi-line summary of a run result.

    Layout::

        task=stacking  scenario=S-c  success=True  completed=True  sim_time=31.20 s
        A1  0:w  1:a m l  2:a(HM) a m l  | HM periods: 1, HM time: 2.30 s
        A2  ...
        mode switches: 2
          t=5.00 A1 -> HM (human-moving)
          t=7.30 A1 -> AM  f=[1,0,1,1] Ω_H=[1,0,0] j*=1 next=2
        hazards: 1
          t=10.20 contact: A1's gripper touched H's forearm at 0.00 m/s

    Phase letters: a=approach, m=manipulate, l=leave, w=wait; ``(HM)`` marks
    segments executed in human-aware mode; idle segments are omitted and
    ``-`` stands for a null subtask.
    """
    timeline = _timeline(result)
    agents = _agent_order(result)
    width = max((len(a) for a in agents), default=0)
    lines = [_header(result)]
    for agent in agents:
        segs = [s for s in timeline if str(s.get("agent")) == agent]
        segs.sort(key=lambda s: float(s.get("start") or 0.0))
        lines.append(_agent_line(agent, segs, width))
    switches = _switches(result)
    lines.append(f"mode switches: {len(switches)}")
    lines.extend(_switch_line(sw) for sw in switches)
    hazards = [h for h in result.get("hazards") or [] if h.get("unsafe")
               and h.get("kind") != "ssm"]
    if hazards:
        lines.append(f"hazards: {len(hazards)}")
        lines.extend(f"  t={float(h['time']):.2f} {h['kind']}: {h['reason']}"
                     for h in hazards)
    return "\n".join(lines)
