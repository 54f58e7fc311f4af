"""Reading a user's YAML file (a goal spec, an inventory) so that every problem is one line.

The loader reads booleans as YAML 1.2 does (``true`` / ``false`` only): YAML 1.1 would turn the
key of ``{on: [ball_1, cup_10_5]}`` into ``True``. pydantic still reads ``yes`` / ``no`` / ``on``
/ ``off`` as booleans where a field is one (``use_all: yes``).
"""

from __future__ import annotations

import difflib
import re
import types
from pathlib import Path
from typing import Annotated, Any, Union, get_args, get_origin

import yaml
from pydantic import BaseModel, ValidationError
from pydantic_core import ErrorDetails

from mogan_sym.errors import MoganError

_BOOL = "tag:yaml.org,2002:bool"


class _Loader(yaml.SafeLoader):
    """``yaml.SafeLoader`` with YAML 1.2 booleans."""


_Loader.yaml_implicit_resolvers = {first: [(tag, rx) for tag, rx in resolvers if tag != _BOOL]
                                   for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver(_BOOL, re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))


def parse_yaml(text: str) -> Any:
    """The parsed YAML of ``text`` (YAML 1.2 booleans: see the module docstring)."""
    return yaml.load(text, Loader=_Loader)


def read_yaml(path: str | Path, error: type[MoganError]) -> Any:
    """The parsed YAML of ``path``; an unreadable, binary, malformed or absurdly nested file
    raises ``error(path, one line)``."""
    where = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        raise error(where, f"cannot read ({e.strerror})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(where, f"not a text file (byte {e.start} is not UTF-8); a YAML file was expected") from None
    if "\0" in text:
        raise error(where, "not a text file (it holds NUL bytes); a YAML file was expected")
    try:
        return parse_yaml(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        raise error(where, (f"line {mark.line + 1}: " if mark is not None else "") + "not valid YAML") from None
    except RecursionError:
        raise error(where, "nested too deeply to be a spec or an inventory") from None


def first_error(err: ValidationError) -> ErrorDetails:
    """The error to report of a failed validation: an unknown key first (a misspelt key also
    leaves the key it meant missing: naming the typo says what to fix)."""
    errors = err.errors()
    return next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])


def unknown_key(key: object, known: list[str] | tuple[str, ...] | set[str]) -> str:
    """``unknown key 'objcts' (did you mean 'objects'?)``, or the known keys when none is close."""
    close = difflib.get_close_matches(str(key), sorted(known), n=1, cutoff=0.6)
    if close:
        return f"unknown key {key!r} (did you mean {close[0]!r}?)"
    return f"unknown key {key!r} (known: {', '.join(sorted(known))})" if known else f"unknown key {key!r}"


def unknown_name(what: str, name: object, known) -> str:
    """``unknown quantity 'hieght' (did you mean 'height'?; known: ...)``."""
    close = difflib.get_close_matches(str(name), sorted(known), n=1, cutoff=0.6)
    hint = f"did you mean {close[0]!r}?; " if close else ""
    return f"unknown {what} {name!r} ({hint}known: {', '.join(sorted(known))})"


def keys_at(model: type[BaseModel], loc: tuple) -> list[str]:
    """The keys the model nested at ``loc`` (a pydantic error location, without the key itself)
    accepts: the fields of the models it can be there (a discriminated union's by its tag)."""
    types_ = [model]
    for part in loc:
        nxt = []
        for tp in types_:
            nxt += _step(tp, part)
        types_ = nxt
    return sorted({name for tp in types_ for m in _models(tp) for name in m.model_fields})


def _models(tp: Any) -> list[type[BaseModel]]:
    """The pydantic models an annotation can hold at its top level (Optional and unions unwrapped)."""
    origin = get_origin(tp)
    if origin is Annotated:
        return _models(get_args(tp)[0])
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return [tp]
    if origin is Union or origin is types.UnionType:
        return [m for a in get_args(tp) for m in _models(a)]
    return []


def _step(tp: Any, part: object) -> list[Any]:
    """The annotations one location step below ``tp`` (a field, an item, a union's member)."""
    origin = get_origin(tp)
    if origin is Annotated:
        return _step(get_args(tp)[0], part)
    if origin is Union or origin is types.UnionType:
        return [t for a in get_args(tp) for t in _step(a, part)]
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        field = tp.model_fields.get(part) if isinstance(part, str) else None
        if field is not None:
            return [field.annotation]
        tag = tp.model_fields.get("kind")  # a discriminated union puts its tag into the location
        return [tp] if tag is not None and part in get_args(tag.annotation) else []
    args = get_args(tp)
    if origin in (list, set, frozenset) and args:
        return [args[0]]
    if origin is tuple and args:
        if len(args) == 2 and args[1] is Ellipsis:
            return [args[0]]
        return [args[part]] if isinstance(part, int) and part < len(args) else list(args)
    if origin is dict and len(args) == 2:
        return [args[1]]
    return []
