"""Reading input files, one layer for every YAML file evdiff reads (vehicle, scenario,
road, sweep spec) and for the text of a ``.tir`` file, so that every such file is refused
the same way, naming the file and the line:

- a folder, a missing or unreadable file, a binary file (a NUL byte or bytes that are not
  UTF-8), a file over :data:`MAX_FILE_BYTES`;
- a YAML syntax error; a key given twice in one mapping (both lines named);
- nesting deeper than :data:`MAX_DEPTH`, or more than :data:`MAX_NODES` values once the
  aliases are expanded (an 8 kB "billion laughs" file expands to 10^9);
- a number that is not finite (``.nan``, ``.inf``) where the file is validated
  (:func:`non_finite` finds it, with its field, so the error names field and line): no
  input of evdiff has a use for one.

Numbers follow one rule everywhere (files, ``--set``, ``--vehicle-set``: :func:`parse_scalar`):
YAML 1.1 reads ``1e6`` or ``1.0e6`` (no sign in the exponent) as text, YAML 1.2 and every
user as a number; evdiff reads it as the number. :data:`Finite` is the pydantic type of a
finite float, for models built from Python too.

Error messages quote at most :data:`evdiff.errors.QUOTE_CHARS` characters of what they refuse
(:func:`quote`), and never a whole section or a line of a file.
``line_of`` finds the line of a field; ``problem`` says in words what pydantic found wrong;
``validation_message`` is the one message of a pydantic error for every input file.
"""

from __future__ import annotations

import math
import re
import stat
from pathlib import Path
from typing import Annotated

import yaml
from pydantic import Field

from evdiff.errors import quote

MAX_FILE_BYTES = 16 * 1024 * 1024
"""Largest input file read (16 MiB): a 10 000-point steer table is ~0.3 MB."""
MAX_NODES = 200_000
"""Most values (mapping, sequence, scalar nodes) a YAML file may hold with its aliases
expanded: the shipped vehicle file has ~150, a 10 000-point table scenario ~20 000."""
MAX_DEPTH = 64
"""Deepest nesting of a YAML file (the vehicle file nests 4 levels)."""

Finite = Annotated[float, Field(allow_inf_nan=False)]
"""A float that is not NaN or infinite: pydantic refuses one naming the field."""

_FLOAT_12 = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


class _Loader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2's exponent floats (``1e6``)."""


_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))


def read_text(path, error_cls, what: str = "file", *, lenient: bool = False) -> str:
    """The text of the input file ``path``; a folder, a missing, unreadable, too large or
    binary file raises ``error_cls`` naming the file (``what`` says what it should be).
    With ``lenient`` bytes that are not UTF-8 (a Latin-1 comment) become U+FFFD instead;
    a NUL byte is refused either way."""
    p = Path(path)
    if p.is_dir():
        raise error_cls(f"{p}: is a folder, not a {what}")
    try:
        st = p.stat()
        if not stat.S_ISREG(st.st_mode):  # /dev/zero was read for ever, a FIFO blocks the open
            raise error_cls(f"{p}: not a regular file (a device, a pipe or a socket), not a {what}")
        if st.st_size > MAX_FILE_BYTES:
            raise error_cls(f"{p}: {st.st_size} bytes, more than a {what} can be ({MAX_FILE_BYTES} bytes)")
        with p.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)  # a file that grows while it is read is cut off here
        if len(raw) > MAX_FILE_BYTES:
            raise error_cls(f"{p}: more than a {what} can be ({MAX_FILE_BYTES} bytes)")
    except FileNotFoundError:
        raise error_cls(f"{p}: no such {what}") from None
    except OSError as exc:
        raise error_cls(f"{p}: cannot read the {what} ({exc.strerror or type(exc).__name__})") from None
    nul = raw.find(b"\0")
    if nul >= 0:
        raise error_cls(f"{p}: a binary file, not a {what} (byte {nul} is NUL)")
    try:
        return raw.decode("utf-8", errors="replace" if lenient else "strict")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise error_cls(f"{p}, line {line}: not a text file (byte {exc.start} is not UTF-8), not a {what}") from None


def _yaml_error(origin, exc: yaml.YAMLError, error_cls):
    mark = getattr(exc, "problem_mark", None)
    where = f", line {mark.line + 1}" if mark else ""
    problem_text = getattr(exc, "problem", None) or "not valid YAML"
    return error_cls(f"{origin}{where}: not valid YAML: {problem_text}")


def _check_tree(root: yaml.Node | None, origin, error_cls) -> None:
    """Refuse nesting beyond MAX_DEPTH, more than MAX_NODES expanded values and a key
    given twice; each node's expanded size is counted once (aliases share nodes)."""
    sizes: dict[int, int] = {}

    def size(node, depth: int) -> int:
        if depth > MAX_DEPTH:
            raise error_cls(f"{origin}, line {node.start_mark.line + 1}: nested deeper than {MAX_DEPTH} levels "
                            "(or an alias that contains itself)")
        known = sizes.get(id(node))
        if known is not None:
            return known
        total = 1
        if isinstance(node, yaml.MappingNode):
            seen: dict[str, int] = {}
            for knode, vnode in node.value:
                if isinstance(knode, yaml.ScalarNode) and knode.value != "<<":
                    line = knode.start_mark.line + 1
                    if knode.value in seen:
                        raise error_cls(f"{origin}, lines {seen[knode.value]} and {line}: key "
                                        f"{quote(knode.value)} given twice (give each key once)")
                    seen[knode.value] = line
                total += size(knode, depth + 1) + size(vnode, depth + 1)
        elif isinstance(node, yaml.SequenceNode):
            for child in node.value:
                total += size(child, depth + 1)
        if total > MAX_NODES:
            raise error_cls(f"{origin}: more than {MAX_NODES} values once its aliases are expanded "
                            "(an alias bomb?); an input file is far smaller")
        sizes[id(node)] = total
        return total

    if root is not None:
        size(root, 0)


def load_yaml_text(text: str, origin, error_cls):
    """(data, root node) of the YAML ``text``, checked as the module docstring says;
    errors raise ``error_cls`` naming ``origin`` and the line."""
    loader = _Loader(text)
    try:
        try:
            root = loader.get_single_node()
        except RecursionError:
            raise error_cls(f"{origin}: nested deeper than {MAX_DEPTH} levels") from None
        _check_tree(root, origin, error_cls)
        data = loader.construct_document(root) if root is not None else None
    except yaml.YAMLError as exc:
        raise _yaml_error(origin, exc, error_cls) from None
    finally:
        loader.dispose()
    return data, root


def read_yaml(path: Path, error_cls):
    """(data, root node) of the YAML file ``path``; any problem (see the module docstring)
    raises ``error_cls`` naming the file and the line."""
    return load_yaml_text(read_text(path, error_cls, "YAML file"), path, error_cls)


def read_spec(path, error_cls, what: str):
    """(data, root node) of a spec file (a sweep's, a calibration's): a missing file is
    ``error_cls`` naming it as ``what``; a mapping gets the file's folder as ``base_dir``,
    against which the files it names are read."""
    p = Path(path)
    if not p.is_file():
        raise error_cls(f"{path}: no such {what} file")
    data, root = read_yaml(p, error_cls)
    if isinstance(data, dict):
        data.setdefault("base_dir", str(p.parent.resolve()))
    return data, root


def parse_scalar(text: str, option: str, error_cls):
    """One command-line value by the rules of the files: ``0.5``, ``1e6`` -> float,
    ``true`` -> bool, ``measured`` -> str; ``.nan`` or ``.inf`` raise ``error_cls``
    naming ``option``."""
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        value = loader.construct_document(node) if node is not None else None
    except yaml.YAMLError:
        return text
    finally:
        loader.dispose()
    if non_finite(value) is not None:
        raise error_cls(f"{option}: must be a finite number (not NaN or infinite)")
    return text if value is None and text.strip() not in ("null", "~") else value


def non_finite(data, loc: tuple = ()):
    """The path (keys and indices) of the first NaN or infinite number in the nested
    mappings and lists ``data``, or None: the number rule for data that did not come
    through :func:`read_yaml` (Python dicts, models whose sections evdiff does not own)."""
    if isinstance(data, float) and not math.isfinite(data):
        return loc
    if isinstance(data, dict):
        items = data.items()
    elif isinstance(data, (list, tuple)):
        items = enumerate(data)
    else:
        return None
    for key, value in items:
        found = non_finite(value, (*loc, key))
        if found is not None:
            return found
    return None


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
    followed by the offending value (cut by :func:`evdiff.errors.quote`) when
    ``show_input`` and it is not a whole section."""
    kind = error["type"]
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "missing value"
    what = error["msg"].removeprefix("Value error, ")
    if kind == "finite_number":
        what = "must be a finite number (not NaN or infinite)"
    if show_input and "input" in error and not isinstance(error["input"], (dict, list, tuple)):
        what += f" (got {quote(error['input'])})"
    return what


def where(origin: str, root, loc) -> str:
    """``ORIGIN, line N`` of the field at ``loc`` (just ``ORIGIN`` when no line is known)."""
    line = line_of(root, loc)
    return f"{origin}, line {line}" if line else origin


def validation_message(err, origin: str, root=None, *, not_fields=(), show_input: bool = True) -> str:
    """One message of an input file's pydantic ``ValidationError`` ``err`` (vehicle, scenario,
    sweep and calibration specs alike): each error as ``ORIGIN, line N: field 'a.b':
    problem`` (the line when the file's YAML ``root`` node is given), the same one once.
    ``not_fields``: the names pydantic puts in an error's location for the union member or
    wrapped type it tried, which are no part of the field's path in the file;
    ``show_input``: see :func:`problem`."""
    msgs = []
    for e in err.errors():
        loc = tuple(x for x in e["loc"] if x not in not_fields)  # a list index stays an int: line_of needs it
        field = ".".join(str(x) for x in loc) or "(top level)"
        msgs.append(f"{where(origin, root, loc)}: field '{field}': {problem(e, show_input=show_input)}")
    return "; ".join(dict.fromkeys(msgs))
