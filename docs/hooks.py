"""mkdocs hooks: the pages' generated parts, made at build time from the code itself.

A page asks for one with a marker line (nothing generated is committed, so it cannot drift):

- ``<!-- washsim3d:cli -->``: the command-line reference, walked from the parser
  (washsim3d.cli_parser.build_parser);
- ``<!-- washsim3d:format NAME -->``: file format NAME's keys (washsim3d.inputs.reference);
- ``<!-- washsim3d:parameters -->``: every machine parameter path;
- ``<!-- washsim3d:include PATH -->``: a repository file (e.g. mjcf/washer/README.md), so
  that the docs show it instead of copying it.
"""

from __future__ import annotations

import argparse
import os
import re
from pathlib import Path
from typing import Any

from markdown import Markdown
from markdown.extensions import Extension
from markdown.preprocessors import Preprocessor
from mkdocs.plugins import event_priority

ROOT = Path(__file__).resolve().parents[1]
MARKER = re.compile(r"^<!-- washsim3d:(\w+)(?: (\S+))? -->$", re.MULTILINE)


def _cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, str, argparse.ArgumentParser]]:
    """(name, one-line help, parser) of each subcommand, in the parser's order."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help or "" for a in action._choices_actions}
            return [(name, helps.get(name, ""), p) for name, p in action.choices.items()]
    return []


def _option_rows(parser: argparse.ArgumentParser) -> list[str]:
    rows = []
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        name = ", ".join(f"`{s}`" for s in action.option_strings) or f"`{action.metavar or action.dest}`"
        if action.choices is not None:
            takes = " \\| ".join(f"`{c}`" for c in action.choices)
        elif action.nargs == 0:
            takes = "flag"
        else:
            takes = f"`{action.metavar or action.dest.upper()}`"
        default = action.default
        shown = "" if default in (None, False, argparse.SUPPRESS) or action.nargs == 0 else f"`{default}`"
        required = "yes" if action.required or not action.option_strings and action.nargs != "?" else ""
        rows.append(f"| {name} | {takes} | {shown} | {required} | {_cell(action.help or '')} |")
    return rows


def cli_markdown(parser: argparse.ArgumentParser, prog: str = "washsim3d", level: int = 2) -> str:
    """Every command of ``parser`` (recursively): its help, description, usage and options."""
    lines: list[str] = []
    for name, help_text, sub in _subcommands(parser):
        lines += [f"{'#' * level} `{prog} {name}`", ""]
        if help_text:
            lines += [help_text[:1].upper() + help_text[1:] + ".", ""]
        if sub.description and sub.description != help_text:
            lines += [sub.description, ""]
        lines += ["```text", sub.format_usage().strip(), "```", ""]
        rows = _option_rows(sub)
        if rows:
            lines += ["| argument | takes | default | required | help |", "| --- | --- | --- | --- | --- |"]
            lines += [*rows, ""]
        nested = cli_markdown(sub, f"{prog} {name}", level + 1)
        if nested:
            lines.append(nested)
    return "\n".join(lines)


def _anchor(name: str) -> str:
    """The id the toc extension gives the heading ``washsim3d NAME`` (in backticks)."""
    return "washsim3d-" + name.replace(" ", "-")


def _include(path: str) -> str:
    """``path``'s text, its headings without their issue numbers (a reader of the docs cannot
    see the tracker; the file itself keeps them)."""
    text = (ROOT / path).read_text()
    return re.sub(r"^(#+ .*?)\s*\(issue \d+[^)]*\)$", r"\1", text, flags=re.MULTILINE)


def _generate(kind: str, arg: str | None) -> str:
    if kind == "cli":
        from washsim3d.cli_parser import build_parser

        os.environ["COLUMNS"] = "100"  # usage lines wrapped the same on every terminal
        parser = build_parser()
        top = ["```text", parser.format_usage().strip(), "```", "", parser.description or "", ""]
        top += ["| command | what it does |", "| --- | --- |"]
        top += [f"| [`{name}`](#{_anchor(name)}) | {_cell(text)} |" for name, text, _ in _subcommands(parser)]
        return "\n".join(top) + "\n\n" + cli_markdown(parser)
    if kind == "format":
        from washsim3d.inputs.reference import format_markdown

        return format_markdown(arg)
    if kind == "parameters":
        from washsim3d.inputs.reference import parameters_markdown

        return parameters_markdown()
    if kind == "include":
        return _include(arg)
    raise ValueError(f"unknown docs marker washsim3d:{kind}")


def on_page_markdown(markdown: str, **kwargs: object) -> str:
    return MARKER.sub(lambda m: _generate(m.group(1), m.group(2)), markdown)


class _DoctestBlocks(Preprocessor):
    """Docstrings' ``>>>`` examples as code blocks (Markdown would read them as quotes):
    each run of ``>>>``/``...`` lines outside a fence becomes a ```pycon fence."""

    def run(self, lines: list[str]) -> list[str]:
        out: list[str] = []
        in_fence = in_example = False
        for line in lines:
            if line.lstrip().startswith("```"):
                in_fence = not in_fence
            example = not in_fence and re.match(r"^\s*(>>>|\.\.\.)( |$)", line) is not None
            if example and not in_example:
                out += ["", "```pycon"]
            elif in_example and not example:
                out += ["```", ""]
            in_example = example
            out.append(line.strip() if example else line)
        return out + (["```"] if in_example else [])


class _DoctestExtension(Extension):
    def extendMarkdown(self, md: Markdown) -> None:  # noqa: N802 (Python-Markdown's name)
        md.preprocessors.register(_DoctestBlocks(md), "washsim3d_doctest", 30)


@event_priority(100)  # before mkdocstrings reads the extensions
def on_config(config: Any, **kwargs: object) -> Any:
    config.markdown_extensions.append(_DoctestExtension())
    return config
