"""Tables II-IV of the paper as data: each case's features and the printed diag(Ω_H)/j*.

Two printed entries disagree with their own equations (docs/paper-notes.md, N8): A-(c)-A2's
diag(Ω_H^3) and P-(c)-2-A1's diag(Ω_H^1). ``printed`` keeps the paper's text; ``expected`` is
what Eq. (14) and the corrected Eq. (15)-(16) give, which every other row agrees with.
"""

from __future__ import annotations

from typing import NamedTuple


class PaperRow(NamedTuple):
    table: str
    case: str
    features: tuple[int, int, int, int]
    printed: dict[int, tuple[tuple[int, int, int], int]]  # matrix k -> (diag, j*) as printed
    expected: dict[int, tuple[tuple[int, int, int], int]]


def _row(table: str, case: str, f: str, m1: str, m2: str, m3: str,
         fix: dict[int, str] | None = None) -> PaperRow:
    def parse(s: str) -> tuple[tuple[int, int, int], int]:
        diag, j = s.split("/")
        return tuple(int(c) for c in diag.split()), int(j)  # type: ignore[return-value]

    printed = {1: parse(m1), 2: parse(m2), 3: parse(m3)}
    expected = dict(printed)
    for k, v in (fix or {}).items():
        expected[k] = parse(v)
    return PaperRow(table, case, tuple(int(c) for c in f.split()), printed, expected)  # type: ignore[arg-type]


ROWS: tuple[PaperRow, ...] = (
    # Table II: single-arm stacking
    _row("II", "S-(a)", "0 1 1 0", "0 0 1/3", "0 0 1/3", "0 0 1/3"),
    _row("II", "S-(b)", "1 0 1 0", "0 1 0/2", "0 1 0/2", "0 1 0/2"),
    _row("II", "S-(c)", "1 0 1 1", "0 1 0/2", "0 1 0/2", "1 0 0/1"),
    _row("II", "S-(d)", "0 0 1 0", "0 0 1/3", "0 0 1/3", "0 0 1/3"),
    _row("II", "S-(e)-1", "1 1 0 0", "1 0 0/1", "1 0 0/1", "1 0 0/1"),
    _row("II", "S-(e)-2", "1 0 1 0", "0 1 0/2", "0 1 0/2", "0 1 0/2"),
    _row("II", "S-(f)-1", "1 0 0 0", "0 1 0/2", "0 0 1/3", "0 0 1/3"),
    _row("II", "S-(f)-2", "0 1 0 0", "0 0 1/3", "0 0 1/3", "0 0 1/3"),
    _row("II", "S-(g)", "0 0 0 0", "0 0 1/3", "0 0 1/3", "0 0 1/3"),
    # Table III: dual-arm assembly
    _row("III", "A-(a)-A1", "1 0 0 0", "0 1 0/2", "0 0 1/3", "0 0 1/3"),
    _row("III", "A-(b)-A1", "0 0 1 0", "0 0 1/3", "0 0 1/3", "0 0 1/3"),
    _row("III", "A-(c)-A1", "1 1 1 0", "1 0 0/1", "1 0 0/1", "1 0 0/1"),
    _row("III", "A-(c)-A2", "1 0 1 1", "0 1 0/2", "0 1 0/2", "0 0 1/1", fix={3: "1 0 0/1"}),
    # Table IV: dual-arm packing
    _row("IV", "P-(a)-1-A1", "1 1 0 0", "1 0 0/1", "1 0 0/1", "1 0 0/1"),
    _row("IV", "P-(a)-2-A1", "1 0 1 0", "0 1 0/2", "0 1 0/2", "0 1 0/2"),
    _row("IV", "P-(b)-A1", "1 0 0 0", "0 1 0/2", "0 0 1/3", "0 0 1/3"),
    _row("IV", "P-(c)-1-A1", "0 1 1 0", "0 0 1/3", "0 0 1/3", "0 0 1/3"),
    _row("IV", "P-(c)-1-A2", "0 1 0 0", "0 0 1/3", "0 0 1/3", "0 0 1/3"),
    _row("IV", "P-(c)-2-A1", "0 0 1 0", "0 1 0/3", "0 0 1/3", "0 0 1/3", fix={1: "0 0 1/3"}),
    _row("IV", "P-(c)-2-A2", "1 0 1 0", "0 1 0/2", "0 1 0/2", "0 1 0/2"),
)


def find_row(case: str) -> PaperRow:
    """A row by its case name; spaces, brackets and case do not matter ("s-c" finds S-(c))."""
    def norm(s: str) -> str:
        return "".join(ch for ch in s.lower() if ch.isalnum())

    want = norm(case)
    for r in ROWS:
        if norm(r.case) == want:
            return r
    raise KeyError(f"no row {case!r} in Tables II-IV; cases are "
                   f"{', '.join(r.case for r in ROWS)}")
