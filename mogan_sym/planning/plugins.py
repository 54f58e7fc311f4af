"""User code that registers goal types: quantities (:func:`~mogan_sym.planning.quantities.register_quantity`)
and constraints (:func:`~mogan_sym.planning.goals.register_constraint`), loaded by reference.

A reference is a Python file (``path/to/goals.py``, relative to ``base``: the spec's folder for a
spec's ``plugins:`` key, the working directory for ``--plugin``) or an importable module
(``mylab.goals``; the working directory is importable). Loading the same file twice runs it once.
A failure while loading is one :class:`PluginError` line naming where the reference was given; an
error the plugin's code raises later (in the search, the verification) is one line naming the
plugin's file, line and function (:func:`blame`).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import sys
import traceback
from pathlib import Path
from types import ModuleType

from mogan_sym.errors import MoganError

_LOADED: dict[Path, ModuleType] = {}
_MODULES: set[str] = set()  # the names of the plugin modules loaded (a file plugin's generated name)


class PluginError(MoganError):
    """A plugin that cannot be found or fails while it loads."""


def is_path(ref: str) -> bool:
    return ref.endswith(".py") or "/" in ref or os.sep in ref


def load_plugin(ref: str, where: str, key: str, base: Path = Path(".")) -> ModuleType:
    """The module of plugin ``ref`` (a .py path or a module name), run once."""
    try:
        if is_path(ref):
            return _load_file((base / ref).resolve(), ref, where, key)
        cwd = os.getcwd()
        if cwd not in sys.path:
            sys.path.append(cwd)  # `--plugin mylab.goals` from the folder that holds mylab/
        module = importlib.import_module(ref)
        _MODULES.add(module.__name__)
        return module
    except MoganError:
        raise
    except ModuleNotFoundError as e:
        raise PluginError(where, f"{key}: no module named {e.name!r} (a plugin is a .py path or an importable "
                                 f"module)") from None
    except Exception as e:  # the plugin's own code failed: say what, on one line
        msg = " ".join(str(e).split())
        raise PluginError(where, f"{key}: plugin {ref} failed while loading ({type(e).__name__}: {msg})") from None


def _load_file(path: Path, ref: str, where: str, key: str) -> ModuleType:
    if path in _LOADED:
        return _LOADED[path]
    if not path.is_file():
        raise PluginError(where, f"{key}: no plugin file {ref} (looked for {path})")
    name = f"mogan_plugin_{path.stem}_{hashlib.sha1(str(path).encode()).hexdigest()[:8]}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise PluginError(where, f"{key}: {path} cannot be imported as a Python module")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses and pickling look the module up by name
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    _LOADED[path] = module
    _MODULES.add(name)
    return module


def _ours(module: str) -> bool:
    return any(module == m or module.startswith(m + ".") for m in _MODULES)


def blame(error: BaseException) -> PluginError | None:
    """The one line for an exception raised inside a loaded plugin's code: its file, line and
    function (with the goal type's registered name), and the exception; None when no plugin's
    code is on the traceback."""
    frames = [(f, line) for f, line in traceback.walk_tb(error.__traceback__) if _ours(f.f_globals.get("__name__", ""))]
    if not frames:
        return None
    frame, line = frames[-1]  # the innermost: where the plugin's own code raised (or called what raised)
    code = frame.f_code
    what = code.co_qualname
    me = frame.f_locals.get("self")
    from mogan_sym.planning.goals import Constraint
    from mogan_sym.planning.quantities import Quantity

    for base, kind in ((Quantity, "quantity"), (Constraint, "constraint")):
        if isinstance(me, base):
            what += f" ({kind} {type(me).name!r})"
    path = Path(code.co_filename)
    try:
        path = path.resolve().relative_to(Path.cwd())
    except ValueError:
        pass
    msg = " ".join(str(error).split())
    return PluginError(f"{path}", f"line {line}: {what} raised {type(error).__name__}"
                                  + (f": {msg}" if msg else ""))
