"""Human agent coefficient matrices Ω_H (Eq. 14-16, Table I) and the cut-point phase j* (Eq. 13).

A matrix maps the environmental features f = [f1, f2, f3, f4] (Sec. IV.B) to a diagonal
[ω1, ω2, ω3]; the cut-point phase is the first j with the largest ω_j. Eq. (15) and (16) as
printed disagree with Table I, with the text of Sec. IV.B.2 and with every table row that has
f = [1, 1, 0, 0]; the built-ins follow Table I (see docs/paper-notes.md). The printed forms stay
available as ``builtin_matrix(k, literal=True)`` so the disagreement can be shown.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Callable, Iterable, Sequence

Diag = tuple[int, int, int]


def _omega1(f1: int, f2: int, f3: int, f4: int) -> Diag:
    # Eq. (14)
    return (f1 * f2, f1 * (1 - f2), 1 - f1)


def _omega2(f1: int, f2: int, f3: int, f4: int) -> Diag:
    # Table I(b): (1,1,-) -> 1 needs ω1 = f1 f2; "both touching -> leave" needs (1 - f2) in ω3.
    return (f1 * f2, f1 * (1 - f2) * f3, (1 - f1) + f1 * (1 - f2) * (1 - f3))


def _omega2_printed(f1: int, f2: int, f3: int, f4: int) -> Diag:
    # Eq. (15) exactly as printed.
    return (f1 * f2 * f3, f1 * (1 - f2) * f3, 1 - f1 + f1 * (1 - f3))


def _omega3(f1: int, f2: int, f3: int, f4: int) -> Diag:
    # Table I(c); Eq. (16) with the same two corrections as Ω_H^2.
    g4 = 1 - f4
    return (
        f1 * f2 * g4 + (1 - f2) * f4,
        f1 * (1 - f2) * f3 * g4,
        (1 - f1) * g4 + f1 * (1 - f2) * (1 - f3) * g4 + f2 * f4,
    )


def _omega3_printed(f1: int, f2: int, f3: int, f4: int) -> Diag:
    # Eq. (16) exactly as printed.
    g4 = 1 - f4
    return (
        f1 * f2 * f3 * g4 + (1 - f2) * f4,
        f1 * (1 - f2) * f3 * g4,
        (1 - f1) * g4 + f1 * (1 - f3) * g4 + f2 * f4,
    )


class MatrixError(ValueError):
    """A truth table that does not define exactly one phase for every feature combination."""


@dataclass(frozen=True)
class CoefficientMatrix:
    """A human agent coefficient matrix Ω_H over the first ``n_features`` features.

    Precomputed over all 2^n combinations, so a lookup is one index.
    """

    name: str
    n_features: int
    table: tuple[Diag, ...]  # indexed by the bits f1 f2 ... fn (f1 most significant)

    @classmethod
    def from_function(cls, name: str, n: int, fn: Callable[[int, int, int, int], Diag]
                      ) -> "CoefficientMatrix":
        rows = []
        for bits in itertools.product((0, 1), repeat=n):
            f = tuple(bits) + (0,) * (4 - n)
            rows.append(tuple(int(v) for v in fn(*f)))
        return cls(name, n, tuple(rows))  # type: ignore[arg-type]

    @classmethod
    def from_truth_table(cls, name: str, rows: Iterable[tuple[str, int]]) -> "CoefficientMatrix":
        """Build a matrix from rows like ``("1, 0, -, 0", 2)`` (``-`` matches 0 and 1).

        Every combination must be matched by at least one row, and all rows that match a
        combination must give the same phase (1, 2 or 3).
        """
        parsed: list[tuple[tuple[str, ...], int]] = []
        n = None
        for k, (pattern, phase) in enumerate(rows, start=1):
            cells = tuple(c.strip() for c in str(pattern).replace(" ", "").split(","))
            if any(c not in ("0", "1", "-") for c in cells):
                raise MatrixError(f"row {k}: features must be 0, 1 or -, got {pattern!r}")
            if not 1 <= len(cells) <= 4:
                raise MatrixError(f"row {k}: expected 1 to 4 features, got {pattern!r}")
            if n is None:
                n = len(cells)
            if len(cells) != n:
                raise MatrixError(f"row {k}: expected {n} features like row 1, got {pattern!r}")
            if phase not in (1, 2, 3):
                raise MatrixError(f"row {k}: phase must be 1, 2 or 3, got {phase!r}")
            parsed.append((cells, int(phase)))
        if n is None:
            raise MatrixError("a truth table needs at least one row")
        table = []
        for bits in itertools.product((0, 1), repeat=n):
            phases = {ph for cells, ph in parsed
                      if all(c == "-" or int(c) == b for c, b in zip(cells, bits))}
            combo = ",".join(map(str, bits))
            if not phases:
                raise MatrixError(f"no row covers f = [{combo}]")
            if len(phases) > 1:
                raise MatrixError(f"rows disagree on f = [{combo}]: phases {sorted(phases)}")
            ph = phases.pop()
            table.append(tuple(int(ph == j) for j in (1, 2, 3)))
        return cls(name, n, tuple(table))  # type: ignore[arg-type]

    def diag(self, f: Sequence[int]) -> Diag:
        """diag(Ω_H) for features f (only the first ``n_features`` are read)."""
        idx = 0
        for b in f[: self.n_features]:
            idx = (idx << 1) | (1 if b else 0)
        return self.table[idx]

    def phase(self, f: Sequence[int]) -> int:
        """j* of Eq. (13): the first phase with the largest coefficient (1, 2 or 3)."""
        d = self.diag(f)
        best = max(d)
        if best <= 0:
            raise MatrixError(f"{self.name} selects no phase for f = {list(f)}")
        return d.index(best) + 1


_BUILTINS = {
    (1, False): ("omega1", 2, _omega1),
    (2, False): ("omega2", 3, _omega2),
    (3, False): ("omega3", 4, _omega3),
    (1, True): ("omega1-printed", 2, _omega1),
    (2, True): ("omega2-printed", 3, _omega2_printed),
    (3, True): ("omega3-printed", 4, _omega3_printed),
}
_CACHE: dict[tuple[int, bool], CoefficientMatrix] = {}


def builtin_matrix(k: int, literal: bool = False) -> CoefficientMatrix:
    """Ω_H^k of the paper, k in 1..3. ``literal=True`` gives Eq. (14)-(16) exactly as printed."""
    key = (int(k), bool(literal))
    if key not in _BUILTINS:
        raise MatrixError(f"there is no built-in matrix {k!r}; use 1, 2 or 3")
    if key not in _CACHE:
        name, n, fn = _BUILTINS[key]
        _CACHE[key] = CoefficientMatrix.from_function(name, n, fn)
    return _CACHE[key]


#: Table I of the paper, row by row: (features with "-" for "any", j*).
TABLE_I: dict[int, tuple[tuple[str, int], ...]] = {
    1: (("1,1", 1), ("1,0", 2), ("0,-", 3)),
    2: (("1,1,-", 1), ("1,0,1", 2), ("1,0,0", 3), ("0,-,-", 3)),
    3: (("1,1,-,0", 1), ("1,0,1,0", 2), ("1,0,0,0", 3), ("0,-,-,0", 3), ("-,0,-,1", 1),
        ("-,1,-,1", 3)),
}
