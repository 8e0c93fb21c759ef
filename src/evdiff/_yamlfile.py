"""Reading YAML input files so that errors can name their line: the data, and the node
tree it came from (``line_of`` finds the line of a field); ``problem`` says in words what
pydantic found wrong with a field."""

from __future__ import annotations

from pathlib import Path

import yaml


def read_yaml(path: Path, error_cls):
    """(data, root node) of the YAML file ``path``; a syntax error raises ``error_cls``
    naming the file and the line."""
    text = Path(path).read_text()
    try:
        root = yaml.compose(text)
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f", line {mark.line + 1}" if mark else ""
        raise error_cls(f"{path}{where}: not valid YAML: {getattr(exc, 'problem', exc)}") from None
    return data, root


def line_of(root: yaml.Node | None, loc) -> int | None:
    """Line (1-based) of the deepest node of ``root`` on the path ``loc`` (mapping keys and
    sequence indices) that exists; None if not even the first does."""
    line = None
    node = root
    for key in loc:
        if isinstance(node, yaml.MappingNode):
            for knode, vnode in node.value:
                if knode.value == str(key):
                    line, node = knode.start_mark.line + 1, vnode
                    break
            else:
                break
        elif isinstance(node, yaml.SequenceNode) and isinstance(key, int) and key < len(node.value):
            node = node.value[key]
            line = node.start_mark.line + 1
        else:
            break
    return line


def problem(error: dict, show_input: bool = True) -> str:
    """What is wrong, from one entry of pydantic's ``ValidationError.errors()``: 'unknown
    key', 'missing value', or pydantic's message (without its 'Value error, ' prefix),
    followed by the offending value when ``show_input`` and it is not a whole section."""
    kind = error["type"]
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "missing value"
    what = error["msg"].removeprefix("Value error, ")
    if show_input and "input" in error and not isinstance(error["input"], dict):
        what += f" (got {error['input']!r})"
    return what
