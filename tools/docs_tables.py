"""The generated tables of README.md and docs/*.md: node parameters and topics, command options.

A generated block sits between two HTML comments:

    <!-- BEGIN GENERATED: sim_node parameters -->
    ...
    <!-- END GENERATED -->

Block names: ``sim_node parameters``, ``sim_node topics``, ``policy_node parameters``,
``policy_node topics`` (from the nodes' ``PARAMS`` / ``TOPICS``, the lists that declare the
parameters and print each node's ``--help``), and ``curinav COMMAND [SUBCOMMAND]`` (the
options of that command, from the parser ``curinav COMMAND --help`` prints).

    python tools/docs_tables.py           # rewrite every block (make docs)
    python tools/docs_tables.py --check   # exit 1 naming every block that is not current
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from types import ModuleType

REPO = Path(__file__).resolve().parents[1]
BLOCK = re.compile(
    r"(<!-- BEGIN GENERATED: (?P<name>[^>]+?) -->\n)(?P<body>.*?)(<!-- END GENERATED -->)", re.S
)
NODES = ("sim_node", "policy_node")


def doc_files() -> list[Path]:
    return [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]


def cell(text: object) -> str:
    """Text for a Markdown table cell: one line, pipes and angle brackets escaped."""
    text = " ".join(str(text).split())
    return text.replace("|", "\\|").replace("<", "&lt;").replace(">", "&gt;")


def _node_module(node: str) -> ModuleType:
    return importlib.import_module(f"curinav_ros.ros.{node}")


def param_table(node: str) -> str:
    rows = [
        "| parameter | type | default | range | meaning |",
        "|---|---|---|---|---|",
    ]
    for s in _node_module(node).PARAMS:
        rng = " / ".join(s.choices) if s.choices else s.range_text()
        default = str(s.default).lower() if isinstance(s.default, bool) else repr(s.default)
        rows.append(f"| `{s.name}` | {s.type_name} | `{default}` | {cell(rng)} | {cell(s.description)} |")
    return "\n".join(rows)


def topic_table(node: str) -> str:
    rows = ["| | name | type | QoS |", "|---|---|---|---|"]
    for direction, name, type_, qos in _node_module(node).TOPICS:
        rows.append(f"| {direction} | `{name}` | {cell(type_)} | {cell(qos)} |")
    return "\n".join(rows)


def command_parsers() -> dict[str, argparse.ArgumentParser]:
    """Every `curinav ...` parser by its command line ("curinav map generate")."""
    from curinav_ros.cli.main import build_parser

    found: dict[str, argparse.ArgumentParser] = {}

    def walk(prefix: str, parser: argparse.ArgumentParser) -> None:
        found[prefix] = parser
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    walk(f"{prefix} {name}", sub)

    walk("curinav", build_parser())
    return found


def _default_text(action: argparse.Action) -> str:
    if action.default is None or action.default is argparse.SUPPRESS:
        return ""
    if isinstance(action, (argparse._StoreTrueAction, argparse._StoreFalseAction)):
        return ""
    if isinstance(action.default, (list, tuple)):
        return "`" + " ".join(str(v) for v in action.default) + "`"
    return f"`{action.default}`"


def option_table(command: str) -> str:
    parser = command_parsers()[command]
    formatter = parser._get_formatter()
    rows = ["| option | default | meaning |", "|---|---|---|"]
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        if action.help is argparse.SUPPRESS:
            continue
        if action.option_strings:
            invocation = formatter._format_action_invocation(action)
        else:
            invocation = formatter._metavar_formatter(action, action.dest)(1)[0]
        meaning = formatter._expand_help(action) if action.help else ""
        rows.append(f"| `{cell(invocation)}` | {cell(_default_text(action))} | {cell(meaning)} |")
    return "\n".join(rows)


def generator(name: str) -> Callable[[], str]:
    """The function that makes block ``name``; ValueError for an unknown name."""
    node, _, what = name.partition(" ")
    if node in NODES and what == "parameters":
        return lambda: param_table(node)
    if node in NODES and what == "topics":
        return lambda: topic_table(node)
    if name.startswith("curinav "):
        if name not in command_parsers():
            raise ValueError(f"no command '{name}'")
        return lambda: option_table(name)
    raise ValueError(f"unknown generated block '{name}'")


def blocks(text: str) -> Iterator[re.Match[str]]:
    return BLOCK.finditer(text)


def render(text: str) -> str:
    """``text`` with every generated block made current."""

    def sub(m: re.Match[str]) -> str:
        return f"{m.group(1)}{generator(m.group('name'))()}\n{m.group(4)}"

    return BLOCK.sub(sub, text)


def stale_blocks() -> list[str]:
    """``FILE: NAME`` of every generated block whose text is not what the code generates."""
    stale = []
    for path in doc_files():
        text = path.read_text()
        for m in blocks(text):
            want = generator(m.group("name"))() + "\n"
            if m.group("body") != want:
                stale.append(f"{path.relative_to(REPO)}: {m.group('name')}")
    return stale


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="only report blocks that are not current")
    args = ap.parse_args(argv)
    if args.check:
        stale = stale_blocks()
        for line in stale:
            print(f"not current: {line} (run: python tools/docs_tables.py)", file=sys.stderr)
        return 1 if stale else 0
    for path in doc_files():
        text = path.read_text()
        new = render(text)
        if new != text:
            path.write_text(new)
            print(f"rewrote {path.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
