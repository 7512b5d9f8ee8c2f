"""Is a student's function the reference's source, renamed and reformatted?

Both sources are parsed; docstrings are dropped (comments and whitespace never reach the AST),
and every name that is not a builtin -- arguments, locals, the function's own name, the module
aliases it uses (``np`` or ``numpy``) -- is replaced by its order of first appearance. Two
functions whose normalised trees are equal differ only in names, formatting, comments and
docstrings. Small trees (a one-line formula) are not compared: an honest answer to a one-line
formula looks like the reference's.
"""

from __future__ import annotations

import ast
import builtins
import inspect
import textwrap

#: Normalised trees with fewer nodes than this are never called copies.
MIN_NODES = 60
_BUILTINS = set(dir(builtins))


class _Normalise(ast.NodeTransformer):
    def __init__(self):
        self.names: dict[str, str] = {}

    def _name(self, name: str) -> str:
        if name in _BUILTINS:
            return name
        return self.names.setdefault(name, f"v{len(self.names)}")

    def _strip_docstring(self, node):
        body = node.body
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                and isinstance(body[0].value.value, str):
            node.body = body[1:] or [ast.Pass()]
        return node

    def visit_FunctionDef(self, node):
        node.name = self._name(node.name)
        node.returns = None  # annotations say nothing about the computation
        node.decorator_list = []
        self._strip_docstring(node)
        self.generic_visit(node)
        return node

    visit_AsyncFunctionDef = visit_FunctionDef

    def visit_arg(self, node):
        node.arg = self._name(node.arg)
        node.annotation = None
        return node

    def visit_AnnAssign(self, node):
        node.annotation = ast.Constant(None)
        self.generic_visit(node)
        return node

    def visit_Name(self, node):
        node.id = self._name(node.id)
        return node


def normalised(source: str, name: str | None = None) -> str | None:
    """The normalised dump of function ``name`` in ``source`` (the last definition if several; the
    first function if ``name`` is None); None if there is none or it does not parse."""
    try:
        tree = ast.parse(textwrap.dedent(source))
    except (SyntaxError, ValueError):
        return None
    found = None
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and (name is None or node.name == name):
            if name is None:
                found = node
                break
            found = node
    if found is None:
        return None
    tree = _Normalise().visit(found)
    if sum(1 for _ in ast.walk(tree)) < MIN_NODES:
        return None
    return ast.dump(tree, annotate_fields=False, include_attributes=False)


def reference_dumps(callables) -> dict:
    """``{normalised dump: dotted name}`` for the functions in ``callables`` whose source is found."""
    out = {}
    for func in callables:
        try:
            source = inspect.getsource(func)
        except (OSError, TypeError):
            continue
        dump = normalised(source)
        if dump is not None:
            out.setdefault(dump, f"{func.__module__}.{func.__qualname__}")
    return out


def copied_from(student_source: str, function: str, references: dict) -> str | None:
    """The dotted name of the reference whose normalised source equals the student's ``function``
    in ``student_source``, else None."""
    dump = normalised(student_source, function)
    return references.get(dump) if dump is not None else None
