"""Every command in README.md and docs/*.md runs as written (scripts/check_docs.py), and the check itself
catches what it claims to: an unknown script, flag, choice or path, a spec that does not load, a broken link."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "check_docs.py"


@pytest.fixture(scope="module")
def check_docs():
    spec = importlib.util.spec_from_file_location("check_docs", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["check_docs"] = module  # its dataclasses look their module up while being defined
    spec.loader.exec_module(module)
    return module


def _check(check_docs, tmp_path, text: str, run: bool = False):
    md = tmp_path / "page.md"
    md.write_text(text)
    return check_docs.check([md], run=run, timeout=60)


def test_every_command_in_readme_and_docs_runs_as_written():
    r = subprocess.run([sys.executable, str(SCRIPT)], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert " 0 failing" in r.stdout.strip().splitlines()[-1], r.stdout


def test_a_script_flag_choice_or_path_that_does_not_exist_is_named(check_docs, tmp_path):
    out = _check(check_docs, tmp_path, "\n".join([
        "```bash",
        "python scripts/solve.py domains/tallest.yaml --json --planner bilevel   # all fine",
        "python scripts/solve.py domains/tallest.yaml --no-such-flag",
        "python scripts/solve.py domains/tallest.yaml --planner quantum",
        "python scripts/solve.py domains/no_such_spec.yaml",
        "python scripts/no_such_script.py --json",
        "python -m pytest tests/no_such_test.py",
        "pip install -e '.[dev,no_such_extra]'",
        "python scripts/bench_arm.py place --seeds 3 --no-gear   # a sub-command's own options: fine",
        "python scripts/bench_arm.py place --scenes 3",
        "```",
        "Inline too: `python scripts/solve.py SPEC --renderr out.png`."]))
    text = "\n".join(out.failures)
    assert len(out.failures) == 8, text
    for what in ("--no-such-flag is not an option", "--planner quantum: not one of auto, bilevel, search",
                 "bench_arm.py: --scenes is not an option (its --help lists --attach, --cases, --first-seed,",
                 "domains/no_such_spec.yaml does not exist", "scripts/no_such_script.py is not a script",
                 "tests/no_such_test.py does not exist", "no extra 'no_such_extra'", "--renderr is not an option"):
        assert what in text, text
    assert "page.md:3:" in text and "page.md:12:" in text  # each names its line


def test_a_spec_that_does_not_load_fails_and_one_that_loads_passes(check_docs, tmp_path):
    out = _check(check_docs, tmp_path, "\n".join([
        "```yaml", "task: good", "objects: [pole, ring_12]", "objective: {minimize: height}", "---",
        "task: bad", "objects: [pole, ring_99]", "```"]))
    assert out.checked == 2 and len(out.failures) == 1, out.failures
    assert "'bad' does not load" in out.failures[0] and "ring_99" in out.failures[0]


def test_a_spec_in_the_docs_is_read_as_load_spec_reads_it(check_docs, tmp_path):
    # YAML 1.2 booleans: a bare `on` is the constraint's key (YAML 1.1 would read it as true)
    out = _check(check_docs, tmp_path, "\n".join([
        "```yaml", "task: far", "objects: [pole, ring_12, cup_10_5]", "constraints: [{on: [cup_10_5, ring_12]}]",
        "---", "task: bad", "objects: [pole, ring_12]", "constraints: [{on: [ring_12, ring_99]}]", "```"]))
    assert out.checked == 2 and len(out.failures) == 1, out.failures
    assert "'bad' does not load" in out.failures[0] and "ring_99" in out.failures[0], out.failures


def test_what_waits_for_the_lead_is_pending_not_failing(check_docs, tmp_path):
    out = _check(check_docs, tmp_path, "\n".join([
        "<!-- TODO(lead): the --narrate flag comes with the voice issue -->", "",
        "```bash", "python scripts/solve.py domains/tallest.yaml --narrate", "```"]))
    assert not out.failures and len(out.pending) == 1 and "--narrate" in out.pending[0]


def test_run_executes_short_commands_and_leaves_long_ones(check_docs, tmp_path):
    fail = 'python -c "import sys; sys.exit(3)"'
    out = _check(check_docs, tmp_path, f"```bash\n{fail}\n```\n\n<!-- check_docs: long -->\n```bash\n{fail}\n```\n",
                 run=True)
    assert len(out.failures) == 1 and "exit 3" in out.failures[0] and "page.md:2:" in out.failures[0]


def test_broken_links_and_imports_are_named(check_docs, tmp_path):
    (tmp_path / "other.md").write_text("# A heading\n")
    out = _check(check_docs, tmp_path, "\n".join([
        "[fine](other.md#a-heading), [no file](missing.md), [no heading](other.md#elsewhere)",
        "```python", "from mogan_sym.planning import load_spec, no_such_name", "```"]))
    text = "\n".join(out.failures)
    assert len(out.failures) == 3, text
    assert "missing.md does not exist" in text and "no heading #elsewhere" in text
    assert "mogan_sym.planning has no no_such_name" in text
