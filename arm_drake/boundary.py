"""The public API's boundary: what every function of ``arm_drake``'s API promises about its errors.

A user's call ends in a result or in an :class:`~arm_drake.errors.ArmDrakeError` of one line. Each function's
own checks come first: they name the argument and the value expected (a period > 0, three finite torque
limits, a design rather than ``None``). This boundary, applied by ``arm_drake/__init__.py`` to every
function it exports, is the next line, and Drake's own checks are the last:

* before the call, every argument annotated ``float``, ``int``, ``bool`` or ``str`` (or ``... | None``) is
  checked against its annotation: a number, finite, not a ``bool`` where a number is meant;
* during the call, a Drake assertion, which pydrake raises as ``SystemExit`` (it passes ``except Exception``),
  and a bare ``TypeError``, ``IndexError``, ``ZeroDivisionError``, ``AttributeError``, numpy broadcast or
  linear-algebra error become an :class:`~arm_drake.errors.ArgumentError` naming the function. A ``SystemExit``
  raised on purpose (a script's exit status) and ``KeyboardInterrupt`` pass unchanged.

Written by hand: no library maps Drake's assertions onto Python exceptions (pydrake leaves them as
``SystemExit``), and ``inspect`` gives the annotations to check against.
"""

from __future__ import annotations

import functools
import inspect
import math
import numbers

from .errors import ArgumentError, ArmDrakeError, SimulationError, one_line

#: Bare Python errors that, escaping a public function, mean its arguments were not what it expects.
ARGUMENT_FAULTS = (TypeError, LookupError, ZeroDivisionError, AttributeError, ArithmeticError, ValueError)
#: Functions whose own job is to check a value under a name the caller gives: their message names that field.
VALIDATORS = ("check_", "validate")


def _is_real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and type(value).__name__ != "bool_"


def _is_integer(value) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool) and type(value).__name__ != "bool_"


def _check(where: str, annotation: str, value) -> None:
    kinds = [a.strip() for a in annotation.split("|")]
    if "None" in kinds:
        if value is None:
            return
        kinds.remove("None")
    if len(kinds) != 1:
        return
    kind = kinds[0]
    if kind == "float":
        if not _is_real(value):
            raise ArgumentError(f"{where}: expected a number, got {value!r}")
        if not math.isfinite(float(value)):
            raise ArgumentError(f"{where}: expected a finite number, got {value!r}")
    elif kind == "int":
        if not _is_integer(value):
            raise ArgumentError(f"{where}: expected an integer, got {value!r}")
    elif kind == "bool":
        if not isinstance(value, bool) and type(value).__name__ != "bool_":
            raise ArgumentError(f"{where}: expected true or false, got {value!r}")
    elif kind == "str":
        if not isinstance(value, str):
            raise ArgumentError(f"{where}: expected a string, got {value!r}")


def _annotated(fn) -> list:
    """(parameter name, annotation) of each parameter with a plain annotation the boundary checks."""
    try:
        signature = inspect.signature(fn)
    except (TypeError, ValueError):
        return []
    out = []
    for p in signature.parameters.values():
        if p.annotation is p.empty or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            continue
        # a string under ``from __future__ import annotations``; else a class (its name) or a union (its text)
        annotation = p.annotation if isinstance(p.annotation, str) else (
            p.annotation.__name__ if isinstance(p.annotation, type) else str(p.annotation))
        out.append((p.name, annotation))
    return out


def guarded(fn, name: str):
    """``fn`` behind the boundary (module docstring), exported as ``arm_drake.<name>``.

    The wrapper carries ``name`` as its qualified name in ``arm_drake``, so that it pickles by reference.
    """
    signature = inspect.signature(fn)
    checks = [] if name.startswith(VALIDATORS) else _annotated(fn)

    @functools.wraps(fn)
    def call(*args, **kwargs):
        try:
            bound = signature.bind(*args, **kwargs)
        except TypeError as exc:
            raise ArgumentError(f"{name}: {exc}") from None
        for parameter, annotation in checks:
            if parameter in bound.arguments:
                _check(f"{name}({parameter})", annotation, bound.arguments[parameter])
        try:
            return fn(*args, **kwargs)
        except ArmDrakeError:
            raise
        except SystemExit as exc:
            if not str(exc).startswith("Failure at"):
                raise  # a deliberate exit, not Drake's assertion
            raise ArgumentError(f"{name}: Drake refused the arguments: {one_line(exc)}") from None
        except ARGUMENT_FAULTS as exc:
            raise ArgumentError(f"{name}: cannot be done with the arguments given ({type(exc).__name__}: "
                                f"{one_line(exc)}); expected the arguments its docstring lists") from exc
        except RuntimeError as exc:
            raise SimulationError(f"{name}: {one_line(exc)}") from exc

    call.__module__ = "arm_drake"
    call.__qualname__ = name
    call.__wrapped__ = fn
    return call


# The functions' own checks (the first line): each names ``where``, the function and its argument.

def positive(x, where: str, what: str = "a value") -> float:
    """``x`` as a float if it is a finite number > 0; else an :class:`ArgumentError` naming ``where``."""
    if not _is_real(x) or not math.isfinite(float(x)) or x <= 0:
        raise ArgumentError(f"{where}: expected {what} > 0, got {x!r}")
    return float(x)


def array(x, shape: tuple, where: str, what: str = "finite numbers"):
    """``x`` as a float array of ``shape`` (``None`` in it: any length), all finite; else an ArgumentError."""
    import numpy as np

    if x is None:
        raise ArgumentError(f"{where}: expected an array of shape {_shape(shape)} of {what}, got None")
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentError(f"{where}: expected an array of shape {_shape(shape)} of {what}, got {x!r}") from None
    if a.ndim != len(shape) or any(n is not None and n != m for n, m in zip(shape, a.shape)):
        raise ArgumentError(f"{where}: expected an array of shape {_shape(shape)} of {what}, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ArgumentError(f"{where}: expected {what}, got a non-finite entry in {a.tolist()}")
    return a


def _shape(shape: tuple) -> str:
    return "(" + ", ".join("k" if n is None else str(n) for n in shape) + ("," if len(shape) == 1 else "") + ")"


def state_space(A, B, C=None, *, where: str):
    """(A, B[, C]) as float arrays if A is square and B, C fit it; else an ArgumentError naming ``where``."""
    A = state_matrix(A, where=where)
    n = A.shape[0]
    B = array(B, (n, None), f"{where}(B)", f"finite numbers, {n} rows as A")
    if C is None:
        return A, B
    return A, B, array(C, (None, n), f"{where}(C)", f"finite numbers, {n} columns as A")


def instance(obj, cls, where: str, what: str):
    """``obj`` if it is a ``cls``; else an ArgumentError naming ``where`` and ``what`` was expected."""
    if not isinstance(obj, cls):
        raise ArgumentError(f"{where}: expected {what}, got {type(obj).__name__} {_short(obj)}")
    return obj


def count(n, where: str, what: str = "a count") -> int:
    """``n`` if it is an integer >= 1; else an ArgumentError naming ``where``."""
    if not _is_integer(n) or n < 1:
        raise ArgumentError(f"{where}: expected {what} >= 1 (an integer), got {n!r}")
    return int(n)


def _short(obj) -> str:
    text = repr(obj)
    return text if len(text) <= 60 else text[:57] + "..."


def state_matrix(A, *, where: str):
    """A as a float array if it is a finite, non-empty square matrix; else an ArgumentError naming ``where``."""
    A = array(A, (None, None), f"{where}(A)")
    if A.shape[0] != A.shape[1] or A.shape[0] == 0:
        raise ArgumentError(f"{where}(A): expected a square matrix, got shape {A.shape}")
    return A
