"""README.md and docs/*.md against the repository: links and paths exist, command lines parse,
node parameters named in commands are declared, generated tables are current.

No command runs: each `curinav ...` line of a code block is parsed by the real argument parser
(`build_parser().parse_args`), as `curinav` itself would parse it, and nothing else.
"""

from __future__ import annotations

import contextlib
import glob
import importlib
import io
import re
import shlex
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
# Repository paths named in text: checked when they start with one of these.
TOP_DIRS = ("curinav_ros/", "docs/", "config/", "maps/", "test/", "tools/", "launch/", "rviz/", "resource/")
TOP_FILES = {
    "Makefile", "setup.py", "setup.cfg", "package.xml", "pyproject.toml", "README.md", "BENCHMARKS.md"
}
# Placeholders: docs/MAP.png, config/NODE.yaml, models/VARIANT_sSEED.pt, episodes/map1..map4.json
PLACEHOLDER = re.compile(r"[A-Z]{3,}(?![A-Z_]*\.md$)|[a-z][A-Z]|<|\w\.\.\w|\.\.\.")
# Paths the text names on purpose although they are absent (history), with the reason.
ABSENT_ON_PURPOSE = {"docs/results/runs/": "RESULTS.md: a directory .gitignore once kept out"}
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)
SHELL_LANGS = {"bash", "sh", "shell", "console", ""}
ROS_BUILTIN_PARAMS = {"use_sim_time"}

sys.path.insert(0, str(REPO / "tools"))
import docs_tables  # noqa: E402


def rel(path: Path) -> str:
    return str(path.relative_to(REPO))


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"`|\*\*|\[|\]\([^)]*\)", "", heading.strip()).lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(path: Path) -> set[str]:
    text = FENCE.sub("", path.read_text())
    seen: dict[str, int] = {}
    found = set()
    for m in re.finditer(r"^#{1,6} (.+)$", text, re.M):
        base = slug(m.group(1))
        n = seen.get(base, 0)
        seen[base] = n + 1
        found.add(base if n == 0 else f"{base}-{n}")
    return found


def links(path: Path) -> list[str]:
    text = FENCE.sub("", path.read_text())
    text = re.sub(r"`[^`\n]*`", "", text)  # code spans are not links
    return re.findall(r"\]\(([^)\s]+)\)", text)


def code_spans_and_tokens(path: Path) -> list[str]:
    """Inline code spans, and the whitespace-separated tokens of code blocks."""
    text = path.read_text()
    out = []
    for m in FENCE.finditer(text):
        out += m.group(2).split()
    out += re.findall(r"`([^`\n]+)`", FENCE.sub("", text))
    return out


def repo_paths(path: Path) -> set[str]:
    """Repository paths a page names, in code: `config/train/icm_entropy.yaml`, `maps/halls/`."""
    found = set()
    for item in code_spans_and_tokens(path):
        for word in item.split():
            word = word.strip("'\",;:()")
            word = re.sub(r"^[\w.-]+=", "", word)  # model:=... stays; k=v takes v
            word = word.split(":=")[-1]
            if not (word.startswith(TOP_DIRS) or word in TOP_FILES):
                continue
            if PLACEHOLDER.search(word) or "$" in word or "{" in word:
                continue
            found.add(word.rstrip(".").split("#")[0])
    return found


@pytest.mark.parametrize("page", DOCS, ids=rel)
def test_every_relative_link_exists(page: Path) -> None:
    missing = []
    for target in links(page):
        if re.match(r"[a-z]+:", target):  # http:, https:, mailto:
            continue
        file_part, _, anchor = target.partition("#")
        dest = (page.parent / file_part).resolve() if file_part else page
        if not dest.exists():
            missing.append(f"{target}: no {dest.relative_to(REPO) if REPO in dest.parents else dest}")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            missing.append(f"{target}: no heading '#{anchor}' in {rel(dest)}")
    assert not missing, f"{rel(page)}:\n  " + "\n  ".join(missing)


@pytest.mark.parametrize("page", DOCS, ids=rel)
def test_every_repository_path_exists(page: Path) -> None:
    missing = []
    for name in sorted(repo_paths(page)):
        if any(c in name for c in "*?["):
            if not glob.glob(str(REPO / name)):
                missing.append(f"{name} (matches nothing)")
        elif not (REPO / name).exists() and name not in ABSENT_ON_PURPOSE:
            missing.append(name)
    assert not missing, f"{rel(page)} names paths the repository does not have: {missing}"


def command_lines(page: Path) -> list[str]:
    """Shell lines of the page's code blocks, continuations joined, comments dropped."""
    lines = []
    for m in FENCE.finditer(page.read_text()):
        if m.group(1) not in SHELL_LANGS:
            continue
        body = m.group(2).replace("\\\n", " ")
        pending = ""
        for line in body.splitlines():
            try:  # a quoted argument may span lines (python -c "...")
                words = shlex.split(pending + line, comments=True)
            except ValueError:
                pending += line + "\n"
                continue
            pending = ""
            # the first command of a line (cd ... && curinav ...: each part)
            part: list[str] = []
            for w in [*words, "&&"]:
                if w in ("&&", "||", ";", "|", "&"):
                    if part:
                        lines.append(part)
                    part = []
                elif w.startswith((">", "2>")):
                    part.append("\0")  # a redirection: the rest is not arguments
                else:
                    part.append(w)
        assert not pending, f"{rel(page)}: an unclosed quote in {pending!r}"
    return [cmd[: cmd.index("\0")] if "\0" in cmd else cmd for cmd in lines]


def curinav_argv(cmd: list[str]) -> list[str] | None:
    if cmd and cmd[0] == "curinav":
        return cmd[1:]
    if cmd[:3] == ["ros2", "run", "curinav_ros"] and cmd[3:4] == ["trainer"]:
        return ["train", *cmd[4:]]
    return None


def node_of(cmd: list[str]) -> str | None:
    if cmd[:3] == ["ros2", "run", "curinav_ros"] and len(cmd) > 3 and cmd[3] in docs_tables.NODES:
        return cmd[3]
    if cmd and Path(cmd[0]).name in docs_tables.NODES:
        return Path(cmd[0]).name
    return None


def readme_inline_commands() -> list[list[str]]:
    """`curinav ...` code spans of the README's prose, e.g. `curinav train --out runs/x --resume`."""
    text = FENCE.sub("", (REPO / "README.md").read_text())
    spans = re.findall(r"`(curinav [^`]+--[^`]+)`", text.replace("\n", " "))
    return [shlex.split(s) for s in spans]


def test_the_readme_has_its_commands() -> None:
    cmds = command_lines(REPO / "README.md")
    assert len([c for c in cmds if curinav_argv(c) is not None]) >= 10, cmds
    assert ["make", "venv"] in cmds and ["make", "demo"] in cmds
    assert [".", ".venv/bin/activate"] in cmds


@pytest.mark.parametrize("page", DOCS, ids=rel)
def test_every_curinav_command_line_parses(page: Path) -> None:
    from curinav_ros.cli.main import build_parser

    bad = []
    inline = readme_inline_commands() if page.name == "README.md" else []
    for cmd in command_lines(page) + inline:
        argv = curinav_argv(cmd)
        if argv is None or "--help" in argv or "-h" in argv:
            continue
        err = io.StringIO()
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                build_parser().parse_args(argv)
        except SystemExit:
            last = err.getvalue().strip().splitlines()[-1:] or ["(no message)"]
            bad.append(f"{shlex.join(cmd)}\n      {last[0]}")
    assert not bad, f"{rel(page)}:\n  " + "\n  ".join(bad)


@pytest.mark.parametrize("page", DOCS, ids=rel)
def test_every_node_parameter_in_a_command_is_declared(page: Path) -> None:
    """`ros2 run curinav_ros policy_node --ros-args -p NAME:=...`: NAME is a parameter of the node."""
    bad = []
    for cmd in command_lines(page):
        node = node_of(cmd)
        if node is None:
            continue
        declared = {s.name for s in importlib.import_module(f"curinav_ros.ros.{node}").PARAMS}
        for i, word in enumerate(cmd):
            if word == "-p" and i + 1 < len(cmd):
                name = cmd[i + 1].split(":=")[0]
                if name not in declared | ROS_BUILTIN_PARAMS:
                    bad.append(f"{node} -p {cmd[i + 1]}")
    assert not bad, f"{rel(page)}: undeclared parameters: {bad}"


def test_generated_tables_are_current() -> None:
    assert docs_tables.stale_blocks() == [], "run: python tools/docs_tables.py (make docs)"


def test_generated_tables_cover_both_nodes_and_the_main_commands() -> None:
    names = {m.group("name") for page in DOCS for m in docs_tables.blocks(page.read_text())}
    for node in docs_tables.NODES:
        assert {f"{node} parameters", f"{node} topics"} <= names, names
    assert {"curinav train", "curinav evaluate", "curinav map generate"} <= names, names


def test_a_stale_table_is_found(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    page = tmp_path / "page.md"
    page.write_text(
        "x\n<!-- BEGIN GENERATED: policy_node parameters -->\n| old |\n<!-- END GENERATED -->\n"
    )
    monkeypatch.setattr(docs_tables, "doc_files", lambda: [page])
    monkeypatch.setattr(docs_tables, "REPO", tmp_path)
    assert docs_tables.stale_blocks() == ["page.md: policy_node parameters"]
    assert docs_tables.main([]) == 0
    assert docs_tables.stale_blocks() == []
    assert "| `below_min_is_obstacle` |" in page.read_text()


def test_the_node_parameter_tables_match_the_specs() -> None:
    """The tables say what each node's --help says: name, default and meaning of every parameter."""
    from curinav_ros.ros.params import help_epilog

    for node in docs_tables.NODES:
        mod = importlib.import_module(f"curinav_ros.ros.{node}")
        table = docs_tables.param_table(node)
        epilog = help_epilog(mod.PARAMS, mod.TOPICS)
        for spec in mod.PARAMS:
            assert f"| `{spec.name}` |" in table
            assert spec.description in epilog and docs_tables.cell(spec.description) in table


def test_no_page_points_outside_the_repository() -> None:
    for page in DOCS:
        text = page.read_text()
        assert "../shared" not in text and "SPEC.md" not in text.replace("SPEC_NOTES.md", ""), rel(page)


def test_readme_is_short() -> None:
    n = len((REPO / "README.md").read_text().splitlines())
    assert n <= 260, n
