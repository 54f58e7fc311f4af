"""Every script's options have help text, and every --help states the exit codes."""

from __future__ import annotations

import argparse
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPTS = sorted((Path(__file__).resolve().parents[1] / "scripts").glob("*.py"))


def _parser(script: Path, monkeypatch) -> argparse.ArgumentParser:
    seen = {}

    def capture(self, *args, **kwargs):
        seen["parser"] = self
        raise SystemExit(0)

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", capture)
    monkeypatch.setattr("sys.argv", [str(script)])
    with pytest.raises(SystemExit):
        runpy.run_path(str(script), run_name="__main__")
    return seen["parser"]


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_every_option_has_help_and_the_exit_codes_are_stated(script, monkeypatch):
    parser = _parser(script, monkeypatch)
    missing = [a.option_strings[0] if a.option_strings else a.dest for a in parser._actions
               if not isinstance(a, argparse._HelpAction) and not a.help]
    assert not missing, f"{script.name}: no help for {missing}"
    text = parser.format_help()
    assert "exit" in text.lower() and "130" in text, f"{script.name}: --help does not state the exit codes"


@pytest.mark.parametrize("flags,message", [(["--stack-prior"], "unrecognized arguments: --stack-prior"),
                                           (["--e1", "cube"], "--e1: invalid choice: 'cube' (choose from 'node', 'rise', 'geo')")])
def test_train_refuses_model_options_it_does_not_build(flags, message):
    script = Path(__file__).resolve().parents[1] / "scripts" / "train.py"
    r = subprocess.run([sys.executable, str(script), "--data", "nowhere", *flags], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr and r.stderr.strip().endswith(message), r.stderr
