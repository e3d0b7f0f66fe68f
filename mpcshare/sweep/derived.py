"""Derived keys of a sweep spec: scenario values computed from a sample's ``[random]`` draws.

A ``[derived]`` entry maps a dotted scenario key to an arithmetic expression over the
spec's draw variables (the ``[random]`` keys without a dot)::

    [random]
    edge = { low = 0.35, high = 0.80, n = 200 }      # a variable: not a scenario key

    [derived]
    "goal" = "[5.0, round(edge, 4), 0.0]"        # a list of numbers

An expression is numbers, the variables' names, ``+ - * /``, parentheses, lists
``[a, b]`` and calls of :data:`FUNCTIONS`; nothing else parses (no attributes, no
subscripts, no names but the variables, no ``**``), so a spec file cannot run code.
:func:`compile_expression` checks an expression once, when the spec is read;
:meth:`Expression.evaluate` computes it for one sample.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from typing import Any


def _round(x: float, ndigits: int | None = None) -> float | int:
    """Python's ``round``: to ``ndigits`` decimals (as ``f"{x:.{ndigits}f}"`` reads back)."""
    if ndigits is not None and (isinstance(ndigits, bool) or not isinstance(ndigits, int)):
        raise TypeError("round's digits must be a whole number")
    return round(x) if ndigits is None else round(x, ndigits)


#: The functions an expression may call: name -> (function, smallest, largest arg count).
FUNCTIONS: dict[str, tuple[Callable[..., Any], int, int]] = {
    "round": (_round, 1, 2),
    "abs": (abs, 1, 1),
    "min": (min, 2, 16),
    "max": (max, 2, 16),
    "sqrt": (math.sqrt, 1, 1),
    "exp": (math.exp, 1, 1),
    "log": (math.log, 1, 1),
    "sin": (math.sin, 1, 1),
    "cos": (math.cos, 1, 1),
    "floor": (math.floor, 1, 1),
    "ceil": (math.ceil, 1, 1),
}

#: Longest expression text [characters], and deepest nesting of its operations.
MAX_LENGTH = 4000
MAX_DEPTH = 50

_BINOPS: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
}
_OP_TEXT = {ast.Pow: "**", ast.Mod: "%", ast.FloorDiv: "//", ast.MatMult: "@",
            ast.BitAnd: "&", ast.BitOr: "|", ast.BitXor: "^", ast.LShift: "<<",
            ast.RShift: ">>"}


@dataclass(frozen=True)
class Expression:
    """A checked ``[derived]`` expression.

    Attributes
    ----------
    text : str
        The expression as the spec writes it.
    names : tuple of str
        The variables it reads, in the order they first appear.
    """

    text: str
    names: tuple[str, ...]
    tree: ast.Expression

    def evaluate(self, values: Mapping[str, float]) -> Any:
        """The expression's value for one sample's variables (a number or a list).

        Raises
        ------
        ValueError
            If it cannot be computed there (a division by zero, ``log`` of a negative
            number, an overflow) or is not finite.
        """
        try:
            out = _eval(self.tree.body, values)
        except (ArithmeticError, ValueError, TypeError) as e:
            raise ValueError(str(e) or type(e).__name__) from None
        _check_finite(out)
        return out


def compile_expression(text: str, variables: Collection[str]) -> Expression:
    """Parse and check an expression over ``variables``.

    Raises
    ------
    ValueError
        With a message for the spec's error line: a syntax error, a name that is not a
        variable, a function not in :data:`FUNCTIONS`, or any other construct.
    """
    if not isinstance(text, str):
        raise ValueError(f"expected an expression (a string), got {type(text).__name__}")
    if not text.strip():
        raise ValueError("empty expression")
    if len(text) > MAX_LENGTH:
        raise ValueError(f"expression longer than {MAX_LENGTH} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as e:
        raise ValueError(f"not an expression: {e.msg}") from None
    except (ValueError, RecursionError, MemoryError):
        raise ValueError("not an expression (too deeply nested?)") from None
    if _depth(tree.body) > MAX_DEPTH:
        raise ValueError(f"expression nested deeper than {MAX_DEPTH} levels")
    names: list[str] = []
    _check(tree.body, set(variables), names)
    return Expression(text, tuple(dict.fromkeys(names)), tree)


def _depth(root: ast.AST) -> int:
    """How deep the tree goes (without recursion: ``- - - ... x`` may be thousands deep)."""
    deepest, stack = 0, [(root, 1)]
    while stack:
        node, d = stack.pop()
        deepest = max(deepest, d)
        stack.extend((child, d + 1) for child in ast.iter_child_nodes(node))
    return deepest


def _check(node: ast.AST, variables: set[str], names: list[str]) -> None:
    """Accept only the constructs :func:`_eval` computes; collect the variables read."""
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, int | float):
            raise ValueError(f"only numbers may be written: {node.value!r}")
    elif isinstance(node, ast.Name):
        if node.id not in variables:
            known = ", ".join(sorted(variables)) or "none"
            hint = " (a function must be called)" if node.id in FUNCTIONS else ""
            raise ValueError(f"{node.id!r} is not a [random] variable (variables: {known})"
                             f"{hint}")
        names.append(node.id)
    elif isinstance(node, ast.BinOp):
        if type(node.op) not in _BINOPS:
            op = _OP_TEXT.get(type(node.op), type(node.op).__name__)
            raise ValueError(f"operator {op} is not allowed (use + - * / and the functions)")
        _check(node.left, variables, names)
        _check(node.right, variables, names)
    elif isinstance(node, ast.UnaryOp):
        if not isinstance(node.op, ast.UAdd | ast.USub):
            raise ValueError("only unary + and - are allowed")
        _check(node.operand, variables, names)
    elif isinstance(node, ast.List | ast.Tuple):
        for elt in node.elts:
            if isinstance(elt, ast.Starred):
                raise ValueError("* is not allowed in a list")
            _check(elt, variables, names)
    elif isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            fname = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
            raise ValueError(f"unknown function {fname!r} (functions: "
                             f"{', '.join(FUNCTIONS)})")
        if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
            raise ValueError(f"{node.func.id}: give the arguments by position")
        _, lo, hi = FUNCTIONS[node.func.id]
        if not lo <= len(node.args) <= hi:
            want = str(lo) if lo == hi else f"{lo} to {hi}"
            raise ValueError(f"{node.func.id} takes {want} arguments, got {len(node.args)}")
        for a in node.args:
            _check(a, variables, names)
    else:
        raise ValueError(f"{type(node).__name__} is not allowed in an expression "
                         "(numbers, variables, + - * /, lists and function calls only)")


def _eval(node: ast.AST, values: Mapping[str, float]) -> Any:
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.Name):
        return values[node.id]
    if isinstance(node, ast.BinOp):
        a, b = _eval(node.left, values), _eval(node.right, values)
        if isinstance(a, list) or isinstance(b, list):
            raise TypeError("arithmetic takes numbers, not lists")
        return _BINOPS[type(node.op)](a, b)
    if isinstance(node, ast.UnaryOp):
        v = _eval(node.operand, values)
        if isinstance(v, list):
            raise TypeError("arithmetic takes numbers, not lists")
        return -v if isinstance(node.op, ast.USub) else +v
    if isinstance(node, ast.List | ast.Tuple):
        return [_eval(e, values) for e in node.elts]
    assert isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
    fn = FUNCTIONS[node.func.id][0]
    args = [_eval(a, values) for a in node.args]
    if any(isinstance(a, list) for a in args):
        raise TypeError(f"{node.func.id} takes numbers, not lists")
    return fn(*args)


def _check_finite(value: Any) -> None:
    if isinstance(value, list):
        for v in value:
            _check_finite(v)
    elif isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"the value is not finite ({value})")


def is_variable(key: str) -> bool:
    """A ``[random]`` key without a dot: a draw variable for ``[derived]``, not a scenario key."""
    return "." not in key


def sample_overrides(drawn: dict[str, float], derived: dict[str, Expression]) -> dict[str, Any]:
    """The overrides of one sample: its dotted ``[random]`` keys, then its derived keys.

    Raises
    ------
    ValueError
        ``KEY: message`` if a derived expression cannot be computed for this sample.
    """
    out: dict[str, Any] = {k: v for k, v in drawn.items() if not is_variable(k)}
    for key, expr in derived.items():
        try:
            out[key] = expr.evaluate(drawn)
        except ValueError as e:
            raise ValueError(f"{key}: {e}") from None
    return out
