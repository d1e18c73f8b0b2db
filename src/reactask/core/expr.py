"""Boolean expressions over named geometric predicates: the syntax of r̄ (Eq. 4-5).

    expr   := or
    or     := and (("or" | "|" | "∨") and)*
    and    := unary (("and" | "&" | "∧") unary)*
    unary  := ("not" | "!" | "¬") unary | "(" expr ")" | "true" | "false" | call
    call   := NAME "(" arg ("," arg)* ")"
    arg    := NAME ("." (NAME | INT))* | INT

Examples: ``at_target(A2.1) and at_home(A2.1)``, ``not touched(A1.5)``, ``r(A2, 1, 2)``.
This module only parses; :mod:`reactask.core.task` resolves names and compiles.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Iterator, Union


class ExprError(ValueError):
    """A syntax error, with the 0-based column where it was found."""

    def __init__(self, message: str, column: int) -> None:
        super().__init__(message)
        self.message = message
        self.column = column


@dataclass(frozen=True)
class Const:
    value: bool


@dataclass(frozen=True)
class Not:
    item: "Expr"


@dataclass(frozen=True)
class And:
    items: tuple["Expr", ...]


@dataclass(frozen=True)
class Or:
    items: tuple["Expr", ...]


@dataclass(frozen=True)
class Call:
    name: str
    args: tuple[str, ...]
    column: int


Expr = Union[Const, Not, And, Or, Call]

MAX_LENGTH = 2000
"""The longest expression parsed, in characters (a shipped r̄ is under 100)."""

MAX_NESTING = 32
"""The deepest nesting of ``not`` and parentheses, together. The parser recurses once or more per
level: ``not`` written 970 times would end in a RecursionError."""

_TOKEN = re.compile(
    r"\s*(?:(?P<num>\d+(?![\w.]))|(?P<name>[A-Za-z_][\w]*(?:\.[\w]+)*)|(?P<op>[()!,&|¬∧∨]))"
)
_WORDS = {"and": "&", "or": "|", "not": "!"}
_SYMBOLS = {"∧": "&", "∨": "|", "¬": "!"}


def _tokens(text: str) -> Iterator[tuple[str, str, int]]:
    pos = 0
    while pos < len(text):
        if text[pos:].strip() == "":
            return
        m = _TOKEN.match(text, pos)
        if not m:
            col = pos + len(text[pos:]) - len(text[pos:].lstrip())
            raise ExprError(f"unexpected character {text[col]!r}", col)
        col = m.start(m.lastgroup or 0)
        if m.group("num") is not None:
            yield "num", m.group("num"), col
        elif m.group("name") is not None:
            word = m.group("name")
            if word in _WORDS:
                yield "op", _WORDS[word], col
            elif word in ("true", "false"):
                yield "const", word, col
            else:
                yield "name", word, col
        else:
            op = m.group("op")
            yield "op", _SYMBOLS.get(op, op), col
        pos = m.end()


class _Parser:
    def __init__(self, text: str) -> None:
        self.text = text
        self.toks = list(_tokens(text))
        self.i = 0
        self.depth = 0

    def peek(self) -> tuple[str, str, int] | None:
        return self.toks[self.i] if self.i < len(self.toks) else None

    def take(self) -> tuple[str, str, int]:
        tok = self.peek()
        if tok is None:
            raise ExprError("unexpected end of expression", len(self.text))
        self.i += 1
        return tok

    def expect(self, value: str) -> None:
        kind, val, col = self.take()
        if kind != "op" or val != value:
            raise ExprError(f"expected {value!r}, found {val!r}", col)

    def parse(self) -> Expr:
        if not self.toks:
            raise ExprError("empty expression", 0)
        e = self.or_()
        tok = self.peek()
        if tok is not None:
            raise ExprError(f"unexpected {tok[1]!r}", tok[2])
        return e

    def or_(self) -> Expr:
        items = [self.and_()]
        while (t := self.peek()) and t[0] == "op" and t[1] == "|":
            self.i += 1
            items.append(self.and_())
        return items[0] if len(items) == 1 else Or(tuple(items))

    def and_(self) -> Expr:
        items = [self.unary()]
        while (t := self.peek()) and t[0] == "op" and t[1] == "&":
            self.i += 1
            items.append(self.unary())
        return items[0] if len(items) == 1 else And(tuple(items))

    def unary(self) -> Expr:
        kind, val, col = self.take()
        if kind == "op" and val in ("!", "("):
            self.depth += 1
            if self.depth > MAX_NESTING:
                raise ExprError(f"nested deeper than {MAX_NESTING} levels of not and "
                                f"parentheses", col)
            if val == "!":
                e: Expr = Not(self.unary())
            else:
                e = self.or_()
                self.expect(")")
            self.depth -= 1
            return e
        if kind == "const":
            return Const(val == "true")
        if kind == "name":
            if "." in val:
                raise ExprError(f"{val!r} is not a predicate name", col)
            self.expect("(")
            args = [self.arg()]
            while (t := self.peek()) and t[0] == "op" and t[1] == ",":
                self.i += 1
                args.append(self.arg())
            self.expect(")")
            return Call(val, tuple(args), col)
        raise ExprError(f"unexpected {val!r}", col)

    def arg(self) -> str:
        kind, val, col = self.take()
        if kind not in ("name", "num"):
            raise ExprError(f"expected an argument, found {val!r}", col)
        return val


def parse(text: str) -> Expr:
    """Parse ``text`` into an expression tree; raise :class:`ExprError` on bad syntax."""
    if not isinstance(text, str):
        raise ExprError(f"expected a string expression, got {type(text).__name__}", 0)
    if len(text) > MAX_LENGTH:
        raise ExprError(f"longer than {MAX_LENGTH} characters", MAX_LENGTH)
    return _Parser(text).parse()


def calls(e: Expr, negated: bool = False) -> Iterator[tuple[Call, bool]]:
    """Every predicate call in ``e`` with whether it sits under an odd number of negations."""
    if isinstance(e, Call):
        yield e, negated
    elif isinstance(e, Not):
        yield from calls(e.item, not negated)
    elif isinstance(e, (And, Or)):
        for item in e.items:
            yield from calls(item, negated)
