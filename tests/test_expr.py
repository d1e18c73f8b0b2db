"""The r̄ expression parser (reactask.core.expr): trees, precedence, calls() parity, errors."""

from __future__ import annotations

import pytest

from reactask.core import ExprError, parse
from reactask.core.expr import And, Call, Const, Not, Or, calls


def C(name: str, *args: str, col: int) -> Call:
    return Call(name, tuple(args), col)


# --------------------------------------------------------------------------------------------
# trees
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("text, tree", [
    # precedence: not > and > or
    ("a(x) or b(y) and c(z)",
     Or((C("a", "x", col=0), And((C("b", "y", col=8), C("c", "z", col=17)))))),
    ("a(x) and b(y) or c(z)",
     Or((And((C("a", "x", col=0), C("b", "y", col=9))), C("c", "z", col=17)))),
    ("not a(x) and b(y)",
     And((Not(C("a", "x", col=4)), C("b", "y", col=13)))),
    ("not a(x) or not b(y) and c(z)",
     Or((Not(C("a", "x", col=4)), And((Not(C("b", "y", col=16)), C("c", "z", col=25)))))),
    # parentheses override precedence
    ("(a(x) or b(y)) and c(z)",
     And((Or((C("a", "x", col=1), C("b", "y", col=9))), C("c", "z", col=19)))),
    ("not (a(x) and b(y))",
     Not(And((C("a", "x", col=5), C("b", "y", col=14))))),
    ("((a(x)))", C("a", "x", col=2)),
    # n-ary flattening of a chain of the same operator
    ("a(x) and b(y) and c(z)",
     And((C("a", "x", col=0), C("b", "y", col=9), C("c", "z", col=18)))),
    ("a(x) or b(y) or c(z)",
     Or((C("a", "x", col=0), C("b", "y", col=8), C("c", "z", col=16)))),
    # nested nots are kept (not folded)
    ("not not a(x)", Not(Not(C("a", "x", col=8)))),
    # constants
    ("true", Const(True)),
    ("false", Const(False)),
    ("true and not false", And((Const(True), Not(Const(False))))),
    ("false or a(x)", Or((Const(False), C("a", "x", col=9)))),
])
def test_word_forms(text, tree):
    assert parse(text) == tree


@pytest.mark.parametrize("text, tree", [
    ("a(x) | b(y) & c(z)",
     Or((C("a", "x", col=0), And((C("b", "y", col=7), C("c", "z", col=14)))))),
    ("!a(x) & b(y)", And((Not(C("a", "x", col=1)), C("b", "y", col=8)))),
    ("¬a(x) ∧ b(y) ∨ c(z)",
     Or((And((Not(C("a", "x", col=1)), C("b", "y", col=8))), C("c", "z", col=15)))),
    ("¬(a(x) ∨ b(y))", Not(Or((C("a", "x", col=2), C("b", "y", col=9))))),
    ("!!a(x)", Not(Not(C("a", "x", col=2)))),
    # no spaces needed around symbols
    ("a(x)&b(y)|!c(z)",
     Or((And((C("a", "x", col=0), C("b", "y", col=5))), Not(C("c", "z", col=11))))),
    # words and symbols mix
    ("a(x) & b(y) or ¬c(z)",
     Or((And((C("a", "x", col=0), C("b", "y", col=7))), Not(C("c", "z", col=16))))),
])
def test_symbol_forms(text, tree):
    assert parse(text) == tree


@pytest.mark.parametrize("word, sym", [("and", "&"), ("and", "∧"), ("or", "|"), ("or", "∨")])
def test_word_and_symbol_give_the_same_tree_shape(word, sym):
    a = parse(f"p(x) {word} q(y)")
    b = parse(f"p(x) {sym} q(y)")
    assert type(a) is type(b)
    assert [c.name for c, _ in calls(a)] == [c.name for c, _ in calls(b)]


def test_calls_with_dotted_args_and_integers():
    assert parse("r(A2, 1, 2)") == C("r", "A2", "1", "2", col=0)
    assert parse("at_target(A2.1)") == C("at_target", "A2.1", col=0)
    assert parse("near(A1, bar.left)") == C("near", "A1", "bar.left", col=0)
    assert parse("c(A1, 5)") == C("c", "A1", "5", col=0)
    assert parse("f(a.b.c, 12, x_1)") == C("f", "a.b.c", "12", "x_1", col=0)
    assert parse("  at_home(A1.2)  ") == C("at_home", "A1.2", col=2)
    assert parse("far( A2 ,A2.1 )") == C("far", "A2", "A2.1", col=0)


def test_names_that_start_with_a_keyword_are_names():
    assert parse("android(x)") == C("android", "x", col=0)
    assert parse("notify(x) or order(y)") == Or((C("notify", "x", col=0),
                                                 C("order", "y", col=13)))
    assert parse("trueish(x)") == C("trueish", "x", col=0)


def test_call_column_is_the_predicate_name():
    tree = parse("at_target(A2.1) and at_home(A2.1)")
    assert tree == And((C("at_target", "A2.1", col=0), C("at_home", "A2.1", col=20)))
    # Characters, not bytes: the column after a multi-byte symbol is a character count.
    assert parse("¬ far(A1, O1)") == Not(C("far", "A1", "O1", col=2))


def test_shipped_expressions_parse():
    for text in ["at_target(A2.1) and at_home(A2.1)", "c(A2, 3)", "c(A1, 5)",
                 "at_target(A1.2) and at_home(A1.2)", "near(A1, A1.3) and at_target(A1.3)",
                 "far(A2, A2.1) and c(A2, 2)",
                 "far(A1, A1.3) and c(A1, 4)", "at_home(A1.4)"]:
        tree = parse(text)
        assert all(isinstance(c, Call) for c, _ in calls(tree))


# --------------------------------------------------------------------------------------------
# calls() and negation parity
# --------------------------------------------------------------------------------------------


def test_calls_negation_parity():
    tree = parse("not (a(x) and not b(y)) or not not c(z) or d(w)")
    got = [(c.name, neg) for c, neg in calls(tree)]
    assert got == [("a", True), ("b", False), ("c", False), ("d", False)]


@pytest.mark.parametrize("depth", range(0, 7))
def test_calls_parity_through_nested_nots(depth):
    for form in ("not ", "!", "¬", "not (", "!("):
        text = form * depth + "p(x)" + (")" * depth if "(" in form else "")
        ((call, neg),) = list(calls(parse(text)))
        assert call.name == "p"
        assert neg == (depth % 2 == 1), text


def test_calls_parity_mixed():
    tree = parse("!(a(x) | !(b(y) & !c(z))) & ¬¬d(w)")
    assert [(c.name, neg) for c, neg in calls(tree)] == [
        ("a", True), ("b", False), ("c", True), ("d", False)]
    # The flag passed in starts the parity.
    assert [(c.name, neg) for c, neg in calls(parse("a(x) and not b(y)"), negated=True)] == [
        ("a", True), ("b", False)]


def test_calls_of_constants_is_empty():
    assert list(calls(parse("true and not false"))) == []


# --------------------------------------------------------------------------------------------
# errors
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("text, column, fragment", [
    # empty
    ("", 0, "empty"),
    ("   ", 0, "empty"),
    # unbalanced parentheses
    ("(a(x)", 5, "end of expression"),
    ("((a(x) and b(y))", 16, "end of expression"),
    ("a(x))", 4, "')'"),
    ("a(x) and b(y))", 13, "')'"),
    (")a(x)", 0, "')'"),
    ("a(x", 3, "end of expression"),
    ("()", 1, "')'"),
    # trailing / doubled operators
    ("a(x) and", 8, "end of expression"),
    ("a(x) or", 7, "end of expression"),
    ("a(x) &", 6, "end of expression"),
    ("not", 3, "end of expression"),
    ("a(x) and or b(y)", 9, "'|'"),
    ("a(x) && b(y)", 6, "'&'"),
    ("and a(x)", 0, "'&'"),
    # unknown characters
    ("a(x) $ b(y)", 5, "'$'"),
    ("a(x) @", 5, "'@'"),
    ("a(x) and\tb(y) ~", 14, "'~'"),
    ("a(x) == b(y)", 5, "'='"),
    ("a(x.)", 3, "'.'"),
    # a dotted name used as a predicate
    ("A2.1(x)", 0, "not a predicate name"),
    ("a(x) or bar.left(y)", 8, "not a predicate name"),
    ("not  A1.home", 5, "not a predicate name"),
    # bad calls
    ("a()", 2, "expected an argument"),
    ("a(x,)", 4, "expected an argument"),
    ("a(x y)", 4, "expected ')'"),
    ("a", 1, "end of expression"),
    ("a x", 2, "expected '('"),
    ("a(x) b(y)", 5, "unexpected 'b'"),
    ("true(x)", 4, "'('"),
])
def test_errors_report_the_column(text, column, fragment):
    with pytest.raises(ExprError) as e:
        parse(text)
    assert e.value.column == column, (text, e.value.column, e.value.message)
    assert fragment in e.value.message, e.value.message
    assert str(e.value) == e.value.message


def test_error_expected_close_paren_names_it():
    with pytest.raises(ExprError) as e:
        parse("(a(x) b(y))")
    assert e.value.column == 6
    assert "expected ')'" in e.value.message


def test_non_string_is_an_error():
    with pytest.raises(ExprError) as e:
        parse(None)  # type: ignore[arg-type]
    assert e.value.column == 0
    assert isinstance(e.value, ValueError)
