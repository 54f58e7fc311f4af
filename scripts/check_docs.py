#!/usr/bin/env python
"""Check that the commands in README.md and docs/*.md run as written: python scripts/check_docs.py

Nothing is solved, trained or collected; the check takes seconds. It reads every fenced code block
and every inline `python ...` / `pip ...` span:

- shell (bash, sh, shell, console): ``python scripts/NAME.py ...`` names a script that exists, every
  ``--flag`` it passes is one its ``--help`` lists, a literal value of an option with choices (or of
  a positional with choices) is one of them, and repository paths (domains/, learned/, scripts/,
  tests/, docs/, mogan_sym/) exist; ``python -m pytest PATH[::TEST]`` names tests that exist;
  ``pip install -e '.[EXTRA]'`` names extras of pyproject.toml; ``python -c CODE`` compiles;
- yaml: every document holding ``objects:`` is a goal spec and loads (``load_spec``);
- python: the block compiles and each ``from mogan_sym... import NAME`` names something defined there;
- links: every relative link ``[text](path#anchor)`` names a file that exists and, in markdown, a heading.

Upper-case words (SPEC, DIR, N) are placeholders and are not checked as values or paths.
Markers, in an HTML comment on the lines just before a block (or, for one line, on that line):

    <!-- check_docs: long -->   the block's commands take long: --run does not run them
    <!-- check_docs: skip -->   not checked (e.g. output, or a synopsis)
    <!-- TODO(lead): ... -->    waits for work not merged yet: reported as pending, not failed

``--run`` also executes every shell command of the blocks not marked long (the static checks first).
"""

from __future__ import annotations

import argparse
import ast
import os
import re
import shlex
import subprocess
import sys
import tempfile
import tomllib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXIT_CODES = ("exit codes: 0 every command checks; 1 some do not (each printed as FILE:LINE: what fails); "
              "2 bad input; 130 interrupted (Ctrl-C)")
SHELL = {"bash", "sh", "shell", "console"}
REPO_DIRS = ("domains/", "learned/", "scripts/", "tests/", "docs/", "mogan_sym/", ".ci/")
PLACEHOLDER = re.compile(r"[A-Z]{2,}|\b[A-Z]\b|<|\*|\{|\.\.\.")
FENCE = re.compile(r"^(\s*)(```+|~~~+)\s*([\w+-]*)")
INLINE = re.compile(r"`((?:python|pip) [^`]+)`")
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
OPTION_LINE = re.compile(r"^\s{2}(-\w(?:, )?)?(--[\w-]+)(?:[ =]([^\s].*?))?(?:\s{2,}|$)")


@dataclass
class Snippet:
    """One fenced block or inline span: where it is, its language, its text and its markers."""

    path: Path
    line: int
    lang: str
    text: str
    markers: str = ""

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT) if self.path.is_relative_to(ROOT) else self.path}:{self.line}"

    def marked(self, what: str) -> bool:
        return what in self.markers


@dataclass
class Outcome:
    failures: list[str] = field(default_factory=list)
    pending: list[str] = field(default_factory=list)
    checked: int = 0

    def fail(self, where: str, what: str) -> None:
        self.failures.append(f"{where}: {what}")


def _comment_before(lines: list[str], i: int) -> str:
    """The HTML comments (and blank lines) right above line ``i``, joined."""
    out, j, inside = [], i - 1, False
    while j >= 0:
        s = lines[j].strip()
        if inside or s.endswith("-->"):
            out.append(s)
            inside = "<!--" not in s
        elif s:
            break
        j -= 1
    return " ".join(reversed(out))


def snippets(path: Path) -> list[Snippet]:
    """Every fenced block and inline command span of a markdown file."""
    lines = path.read_text(encoding="utf-8").splitlines()
    out: list[Snippet] = []
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if m:
            fence, lang, start = m.group(2), m.group(3).lower(), i
            body = []
            i += 1
            while i < len(lines) and not lines[i].strip().startswith(fence):
                body.append(lines[i])
                i += 1
            out.append(Snippet(path, start + 2, lang, "\n".join(body), _comment_before(lines, start)))
        else:
            for span in INLINE.finditer(lines[i]):
                out.append(Snippet(path, i + 1, "inline", span.group(1), lines[i]))
            for link in LINK.finditer(lines[i]):
                out.append(Snippet(path, i + 1, "link", link.group(1), lines[i]))
        i += 1
    return out


def commands(text: str) -> list[tuple[int, str, list[str]]]:
    """(line offset, raw line, tokens) of every simple command in a shell text (``&&``, ``;``, ``|`` split)."""
    out = []
    joined, first = "", 0
    for k, raw in enumerate(text.splitlines()):
        if not joined:
            first = k
        if raw.rstrip().endswith("\\"):
            joined += raw.rstrip()[:-1] + " "
            continue
        joined += raw
        line, joined = joined, ""
        body = line.strip()
        if body.startswith("$ "):
            body = body[2:]
        try:
            tokens = shlex.split(body, comments=True)
        except ValueError:
            tokens = body.split()
        part: list[str] = []
        for t in tokens + ["&&"]:
            if t in ("&&", "||", ";", "|"):
                if part:
                    out.append((first, line, part))
                part = []
            else:
                part.append(t)
    return out


def _strip(token: str) -> str:
    return token.strip("[]()")


def _literal(token: str) -> bool:
    return bool(token) and not PLACEHOLDER.search(token)


@dataclass
class Help:
    """What a script's --help says it takes."""

    flags: dict[str, tuple[bool, bool]]  # --flag -> (takes a value, takes several)
    choices: dict[str, set[str]]  # --flag -> its choices
    positional: list[set[str]]  # choices of each positional (empty set: free)
    error: str = ""


def parse_help(text: str) -> Help:
    """The flags, their arities and choices, and the positionals of an argparse --help text."""
    flags: dict[str, tuple[bool, bool]] = {"-h": (False, False), "--help": (False, False)}
    choices: dict[str, set[str]] = {}
    positional: list[set[str]] = []
    section = ""
    for line in text.splitlines():
        head = line.strip().lower()
        if head in ("options:", "optional arguments:", "positional arguments:"):
            section = head
            continue
        if section == "positional arguments:":
            m = re.match(r"^\s{2}(\S+)", line)
            if m and not line.startswith("    "):
                c = m.group(1)
                positional.append(set(c.strip("{}").split(",")) if c.startswith("{") else set())
            continue
        m = OPTION_LINE.match(line)
        if section and m:
            flag, meta = m.group(2), (m.group(3) or "").strip()
            if m.group(1):
                flags[m.group(1).rstrip(", ")] = (bool(meta), "..." in meta)
            flags[flag] = (bool(meta), "..." in meta)
            if meta.startswith("{"):
                choices[flag] = set(meta[1:meta.index("}")].split(","))
    return Help(flags, choices, positional)


_HELP: dict[tuple[str, ...], Help] = {}


def script_help(script: str, *command: str) -> Help:
    """The parsed --help of ``scripts/NAME.py`` (of its sub-command ``command``; run once each)."""
    key = (script, *command)
    if key not in _HELP:
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
        try:
            r = subprocess.run([sys.executable, str(ROOT / script), *command, "--help"], capture_output=True,
                               text=True, cwd=ROOT, env=env, timeout=300)
        except subprocess.TimeoutExpired:
            _HELP[key] = Help({}, {}, [], "--help took over 300 s")
            return _HELP[key]
        h = parse_help(r.stdout)
        if r.returncode != 0:
            h.error = f"--help exited {r.returncode}: {(r.stderr.strip().splitlines() or [''])[-1]}"
        _HELP[key] = h
    return _HELP[key]


def _sub_command(h: Help, args: list[str]) -> str | None:
    """The sub-command ``args`` start with, when the script has argparse sub-commands (their --help
    lists only -h beside the choice of command)."""
    if args and h.positional and set(h.flags) <= {"-h", "--help"} and args[0] in h.positional[0]:
        return args[0]
    return None


def _path_problem(token: str) -> str | None:
    p = _strip(token).split("::")[0].rstrip(",")
    if p.startswith(REPO_DIRS) and _literal(p) and not (ROOT / p).exists():
        return f"{p} does not exist in the repository"
    return None


def check_script(tokens: list[str], out: Outcome, where: str) -> None:
    """``python scripts/NAME.py ARGS``: the script exists, its flags and literal choices are its own."""
    script = tokens[0]
    if not (ROOT / script).is_file():
        out.fail(where, f"{script} is not a script in the repository")
        return
    h = script_help(script)
    if h.error:
        out.fail(where, f"{script} {h.error}")
        return
    args, positional, k = [_strip(t) for t in tokens[1:]], [], 0
    command = _sub_command(h, args)
    if command is not None:
        h, args = script_help(script, command), args[1:]
        if h.error:
            out.fail(where, f"{script} {command} {h.error}")
            return
    while k < len(args):
        a = args[k]
        if a.startswith("-") and len(a) > 1 and not a.startswith("---"):
            flag, _, inline = a.partition("=")
            if flag not in h.flags:
                out.fail(where, f"{script}: {flag} is not an option (its --help lists "
                                f"{', '.join(sorted(f for f in h.flags if f.startswith('--')))})")
                k += 1
                continue
            takes, several = h.flags[flag]
            values = [inline] if inline else []
            if takes and not inline:
                while k + 1 < len(args) and not args[k + 1].startswith("-"):
                    values.append(args[k + 1])
                    k += 1
                    if not several:
                        break
            for v in values:
                for alt in v.split("|"):
                    if flag in h.choices and _literal(alt) and alt not in h.choices[flag]:
                        out.fail(where, f"{script}: {flag} {alt}: not one of {', '.join(sorted(h.choices[flag]))}")
                problem = _path_problem(v)
                if problem:
                    out.fail(where, problem)
        elif a and a != "...":
            positional.append(a)
        k += 1
    for i, a in enumerate(positional):
        if i < len(h.positional) and h.positional[i]:
            for alt in a.split("|"):
                if _literal(alt) and alt not in h.positional[i]:
                    out.fail(where, f"{script}: {alt!r} is not one of {', '.join(sorted(h.positional[i]))}")
        problem = _path_problem(a)
        if problem:
            out.fail(where, problem)


def check_pytest(args: list[str], out: Outcome, where: str) -> None:
    for a in args:
        if a.startswith("-") or not a.startswith("tests"):
            continue
        file, _, test = _strip(a).partition("::")
        if not (ROOT / file).exists():
            out.fail(where, f"pytest: {file} does not exist")
        elif test and not re.search(rf"def {re.escape(test.split('[')[0])}\b", (ROOT / file).read_text()):
            out.fail(where, f"pytest: no test {test} in {file}")


def check_pip(args: list[str], out: Outcome, where: str) -> None:
    extras = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"].get("optional-dependencies", {}))
    for a in args:
        m = re.fullmatch(r"\.\[([\w,-]+)\]", a)
        if m:
            for e in m.group(1).split(","):
                if e not in extras:
                    out.fail(where, f"pip: no extra {e!r} in pyproject.toml (it has {', '.join(sorted(extras))})")


def _module_file(module: str) -> Path | None:
    base = ROOT.joinpath(*module.split("."))
    for p in (base.with_suffix(".py"), base / "__init__.py"):
        if p.is_file():
            return p
    return None


def _defines(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names.update((a.asname or a.name).split(".")[0] for a in node.names)
    return names


def check_python(code: str, out: Outcome, where: str) -> None:
    """The code compiles and what it imports from mogan_sym exists (read from the source, nothing imported)."""
    try:
        tree = ast.parse(code)
    except SyntaxError as e:
        out.fail(where, f"python: does not compile ({e.msg}, line {e.lineno})")
        return
    for node in ast.walk(tree):
        mods = []
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "mogan_sym":
            mods = [(node.module, [a.name for a in node.names])]
        elif isinstance(node, ast.Import):
            mods = [(a.name, []) for a in node.names if a.name.split(".")[0] == "mogan_sym"]
        for module, names in mods:
            f = _module_file(module)
            if f is None:
                out.fail(where, f"python: no module {module}")
                continue
            defined = _defines(f)
            for n in names:
                if n != "*" and n not in defined and _module_file(f"{module}.{n}") is None:
                    out.fail(where, f"python: {module} has no {n}")


def check_spec(doc: dict, out: Outcome, where: str) -> None:
    """A goal spec from the docs loads (relative plugin paths are read beside the shipped domains)."""
    import yaml

    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))  # this checkout's spec language, whatever is installed
    from mogan_sym.errors import MoganError
    from mogan_sym.planning import load_spec

    doc = dict(doc)
    if isinstance(doc.get("plugins"), list):
        doc["plugins"] = [str(ROOT / "domains" / p) if isinstance(p, str) and (ROOT / "domains" / p).exists() else p
                          for p in doc["plugins"]]
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "example.yaml"
        f.write_text(yaml.safe_dump(doc, sort_keys=False))
        try:
            load_spec(f)
        except MoganError as e:
            out.fail(where, f"spec {doc.get('task', '')!r} does not load: {str(e).replace(str(f), 'the spec')}")


def yaml_documents(text: str) -> list:
    """The documents of a YAML text, read as a spec is (YAML 1.2 booleans: a bare ``on`` is a key)."""
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    from mogan_sym.yaml_io import parse_yaml

    return [parse_yaml(part) for part in re.split(r"(?m)^---[ \t]*$", text)]


def check_yaml(text: str, out: Outcome, where: str) -> None:
    import yaml

    try:
        docs = yaml_documents(text)
    except yaml.YAMLError as e:
        out.fail(where, f"yaml: not valid YAML ({str(e).splitlines()[0]})")
        return
    for doc in docs:
        if isinstance(doc, dict) and "objects" in doc and isinstance(doc["objects"], list) \
                and all(isinstance(o, str) for o in doc["objects"]):
            out.checked += 1
            check_spec(doc, out, where)


def slug(heading: str) -> str:
    """The anchor a markdown renderer gives a heading (GitHub's rule)."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower().replace("`", ""))
    return text.replace(" ", "-")


def anchors(path: Path) -> set[str]:
    out, fenced = set(), False
    for line in path.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line):
            fenced = not fenced
        elif not fenced and line.startswith("#"):
            out.add(slug(line.lstrip("#")))
    return out


def check_link(s: Snippet, out: Outcome) -> None:
    """A relative link names a file that exists (and a heading of it, for #anchors in markdown)."""
    target = s.text
    if re.match(r"^[a-z]+:", target):
        return
    file, _, anchor = target.partition("#")
    path = (s.path.parent / file).resolve() if file else s.path
    if not path.exists():
        out.fail(s.where, f"link {target}: {file} does not exist")
    elif anchor and path.suffix == ".md" and anchor not in anchors(path):
        out.fail(s.where, f"link {target}: no heading #{anchor} in {file or s.path.name}")


def check_command(tokens: list[str], out: Outcome, where: str) -> bool:
    """Check one simple command; False when it is not one this check knows (not counted)."""
    while tokens and (re.fullmatch(r"\w+=\S*", tokens[0]) or tokens[0] in ("time", "nice", "exec")):
        tokens = tokens[3:] if tokens[0] == "nice" and len(tokens) > 2 and tokens[1] == "-n" else tokens[1:]
    if not tokens:
        return False
    head = tokens[0]
    if head in ("python", "python3"):
        rest = tokens[1:]
        if rest[:2] == ["-m", "pytest"]:
            check_pytest(rest[2:], out, where)
        elif rest[:2] == ["-m", "pip"]:
            check_pip(rest[2:], out, where)
        elif rest[:1] == ["-c"] and len(rest) > 1:
            check_python(rest[1], out, where)
        elif rest[:1] == ["-m"] and len(rest) > 1:
            if rest[1].startswith("mogan_sym") and _module_file(rest[1]) is None:
                out.fail(where, f"python -m {rest[1]}: no such module")
        elif rest and rest[0].endswith(".py"):
            check_script(rest, out, where)
        else:
            return False
        return True
    if head == "pip":
        check_pip(tokens[1:], out, where)
        return True
    return False


def check_snippet(s: Snippet, out: Outcome, run: list[tuple[str, str]]) -> None:
    if s.marked("check_docs: skip"):
        return
    pending = s.marked("TODO(lead)")
    local = Outcome()
    if s.lang in SHELL or s.lang == "inline":
        for offset, raw, tokens in commands(s.text):
            where = f"{s.path.relative_to(ROOT) if s.path.is_relative_to(ROOT) else s.path}:{s.line + offset}"
            one = Outcome()
            if check_command(tokens, one, where):
                local.checked += 1
                if pending or "TODO(lead)" in raw:
                    out.pending += [f"{f} (pending: TODO(lead))" for f in one.failures]
                else:
                    local.failures += one.failures
                    if s.lang != "inline" and not s.marked("check_docs: long") and not any(
                            PLACEHOLDER.search(t) for t in tokens):
                        run.append((where, shlex.join(tokens)))
    elif s.lang in ("yaml", "yml"):
        check_yaml(s.text, local, s.where)
    elif s.lang == "python":
        local.checked += 1
        check_python(s.text, local, s.where)
    elif s.lang == "link":
        local.checked += 1
        check_link(s, local)
    out.checked += local.checked
    if pending:
        out.pending += [f"{f} (pending: TODO(lead))" for f in local.failures]
    else:
        out.failures += local.failures


def execute(run: list[tuple[str, str]], out: Outcome, timeout: float) -> None:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    for where, cmd in run:
        print(f"running {where}: {cmd}", flush=True)
        try:
            r = subprocess.run(cmd, shell=True, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            out.fail(where, f"{cmd}: still running after {timeout:g} s (mark its block long)")
            continue
        if r.returncode != 0:
            last = (r.stderr.strip().splitlines() or r.stdout.strip().splitlines() or [""])[-1]
            out.fail(where, f"{cmd}: exit {r.returncode}: {last}")


def check(files: list[Path], run: bool = False, timeout: float = 600.0) -> Outcome:
    """Every snippet of ``files`` checked (and with ``run`` the short shell commands executed)."""
    out, to_run = Outcome(), []
    found = [s for f in files for s in snippets(f)]
    scripts = sorted({t[0] for s in found if s.lang in SHELL | {"inline"} for _, _, toks in commands(s.text)
                      for t in [toks[1:]] if t and t[0].startswith("scripts/") and (ROOT / t[0]).is_file()})
    with ThreadPoolExecutor(2) as pool:  # two --help runs at a time: the machine has two cores
        list(pool.map(script_help, scripts))
    for s in found:
        check_snippet(s, out, to_run)
    if run:
        execute(to_run, out, timeout)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, epilog=EXIT_CODES,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="*", type=Path, help="markdown files (default: README.md and docs/*.md)")
    ap.add_argument("--run", action="store_true", help="also execute the shell commands of blocks not marked long")
    ap.add_argument("--timeout", type=float, default=600.0, help="--run: seconds a command may take")
    ap.add_argument("--strict", action="store_true", help="pending checks (TODO(lead)) fail too")
    a = ap.parse_args()
    files = a.files or [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    for f in files:
        if not f.is_file():
            print(f"error: {f}: no such markdown file", file=sys.stderr)
            return 2
    out = check([f.resolve() for f in files], a.run, a.timeout)
    for line in out.failures:
        print(line)
    for line in out.pending:
        print(line)
    failed = out.failures + (out.pending if a.strict else [])
    print(f"{out.checked} commands, specs, code blocks and links checked in {len(files)} files: "
          f"{len(out.failures)} failing, {len(out.pending)} pending (TODO(lead))")
    return 1 if failed else 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("interrupted: nothing was changed", file=sys.stderr)
        sys.exit(130)
