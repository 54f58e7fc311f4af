"""Reading a user's YAML file (a goal spec, an inventory) so that every problem is one line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from mogan_sym.errors import MoganError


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
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        raise error(where, (f"line {mark.line + 1}: " if mark is not None else "") + "not valid YAML") from None
    except RecursionError:
        raise error(where, "nested too deeply to be a spec or an inventory") from None
