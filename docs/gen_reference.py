"""Generate the configuration reference and the command reference at build time.

mkdocs-gen-files runs this file (``mkdocs.yml`` -> ``plugins: gen-files``); it writes
``reference/configuration.md`` from the config dataclasses of :mod:`mrta.config` (type,
default, unit, allowed values and the one-line ``doc=`` of every key) and
``reference/commands.md`` from the argparse parser of :func:`mrta.cli.build_parser`.
Neither page is kept in the repository, so neither can drift from the code.
Run by hand (``python docs/gen_reference.py OUT_DIR``) it writes both pages into OUT_DIR.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import types
import typing
from dataclasses import MISSING, dataclass
from pathlib import Path
from typing import Any

from mrta import config as config_module
from mrta.cli import build_parser

#: Units a ``doc=`` may end with (after its last ", "); the generator shows them in a column.
UNITS = ("s", "m", "m/s", "rad", "rad/s", "kg", "N m", "A", "A s", "V", "ohm", "K", "Hz",
         "m^2", "N", "W", "J", "N m s/rad", "ohm/K", "K/W", "J/K", "1/s")


@dataclass(frozen=True)
class KeyRow:
    """One configuration key: its dotted path (``[]`` marks a list item) and its metadata."""

    path: str
    type_name: str
    default: str
    unit: str
    allowed: str
    doc: str
    section: str


def split_unit(doc: str) -> tuple[str, str]:
    """``"nominal speed, m/s"`` -> ``("m/s", "nominal speed")``; no known unit -> ``("", doc)``."""
    head, sep, tail = doc.rpartition(", ")
    if sep and tail.strip() in UNITS:
        return tail.strip(), head
    return "", doc


def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        parts = [_type_name(a) for a in typing.get_args(tp) if a is not type(None)]
        return " | ".join(parts) + " | null"
    if origin is list:
        (inner,) = typing.get_args(tp)
        return f"list of {_type_name(inner)}"
    if dataclasses.is_dataclass(tp):
        return "mapping"
    return {int: "integer", float: "number", bool: "bool", str: "string"}.get(tp, str(tp))


def _default_text(f: dataclasses.Field[Any]) -> str:
    if f.default is not MISSING:
        value = f.default
    elif f.default_factory is not MISSING:
        value = f.default_factory()
    else:  # pragma: no cover - every config field has a default
        return ""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return "[" + ", ".join(f"{v:.6g}" if isinstance(v, float) else str(v) for v in value) + "]"
    return str(value)


def _allowed_text(meta: dict[str, Any]) -> str:
    choices = meta.get("choices")
    if choices:
        # a plugin-extensible list (mrta.registry.Choices) shows its built-in names only:
        # the site must not depend on which plugins the builder has installed
        builtin = getattr(choices, "builtin", None)
        names = ", ".join(f"`{c}`" for c in (builtin if builtin is not None else choices))
        return names + (" or a plugin's name" if builtin is not None else "")
    lo, hi = meta.get("lo"), meta.get("hi")
    parts = []
    if lo is not None:
        parts.append(f"{'>' if meta.get('lo_open') else '>='} {lo:g}")
    if hi is not None:
        parts.append(f"<= {hi:g}")
    return ", ".join(parts)


def _item_type(tp: Any) -> Any:
    """The dataclass a list field holds, or None."""
    if typing.get_origin(tp) is list:
        (inner,) = typing.get_args(tp)
        if dataclasses.is_dataclass(inner):
            return inner
    return None


def config_rows(cls: type = config_module.Config, prefix: str = "", section: str = "") -> list[KeyRow]:
    """Every leaf key of ``cls`` (recursively through nested dataclasses and lists of them)."""
    rows: list[KeyRow] = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        path = prefix + f.name
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            rows += config_rows(tp, path + ".", section or f.name)  # type: ignore[arg-type]
            continue
        meta = dict(f.metadata)
        unit, doc = split_unit(meta.get("doc", ""))
        rows.append(KeyRow(path, _type_name(tp), _default_text(f), unit, _allowed_text(meta), doc,
                           section or "top level"))
        item = _item_type(tp)
        if item is not None:
            rows += config_rows(item, path + "[].", section or f.name)
    return rows


def config_classes(cls: type = config_module.Config) -> list[tuple[str, type]]:
    """(key path, dataclass) of every config section, the root first."""
    out = [("", cls)]
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        nested = tp if dataclasses.is_dataclass(tp) else _item_type(tp)
        if nested is not None:
            suffix = "" if dataclasses.is_dataclass(tp) else "[]"
            out += [(f.name + suffix + ("." + p if p else ""), c) for p, c in config_classes(nested)]
    return out


def _cell(text: str) -> str:
    """Text safe inside a Markdown table cell (no pipes, no HTML tags, one line)."""
    return (text.replace("|", "\\|").replace("<", "&lt;").replace(">", "&gt;")
            .replace("\n", " "))


def config_markdown() -> str:
    """The configuration reference page."""
    lines = ["# Configuration reference", "",
             "Generated from the dataclasses of `mrta/config/` when the site is built: every",
             "key a YAML config (or `--set KEY=VALUE`) accepts, its type, default, unit, allowed",
             "values and description. Keys are grouped by section; `[]` marks the keys of each",
             "item of a list. Every section is optional; a missing key takes its default.", ""]
    docs = {path: (cls.__doc__ or "").strip() for path, cls in config_classes()}
    rows = config_rows()
    sections: dict[str, list[KeyRow]] = {}
    for row in rows:
        sections.setdefault(row.section, []).append(row)
    for section, srows in sections.items():
        lines += [f"## {section}" if section != "top level" else "## Top level", ""]
        for path, text in docs.items():
            if text and (path == section or (section == "top level" and path == "")
                         or path.startswith(section + ".") or path.startswith(section + "[]")):
                first = " ".join(text.split())
                lines += [f"*`{path or 'config'}`*: {_cell(first)}", ""]
        lines += ["| key | type | default | unit | allowed | description |",
                  "|---|---|---|---|---|---|"]
        lines += [f"| `{r.path}` | {_cell(r.type_name)} | `{_cell(r.default)}` | {r.unit} | "
                  f"{_cell(r.allowed)} | {_cell(r.doc)} |" for r in srows]
        lines.append("")
    return "\n".join(lines)


def _subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, str, argparse.ArgumentParser]]:
    out = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help or "" for a in action._choices_actions}
            out += [(name, helps.get(name, ""), sp) for name, sp in action.choices.items()]
    return out


def _option_row(action: argparse.Action) -> str:
    names = ", ".join(f"`{o}`" for o in action.option_strings) or f"`{action.dest}`"
    if action.metavar and action.option_strings:
        names += f" `{action.metavar}`"
    renamed = getattr(action, "new", "")
    help_text = action.help if action.help not in (None, argparse.SUPPRESS) else ""
    if renamed:
        help_text = f"old spelling, stops with an error: {renamed}"
    if action.choices and not isinstance(action, argparse._SubParsersAction):
        help_text += (" " if help_text else "") + "(" + ", ".join(map(str, action.choices)) + ")"
    default = action.default
    hidden = default is None or default is False or default == argparse.SUPPRESS or renamed
    shown = "" if hidden else f"`{default}`"
    required = "yes" if action.required or not action.option_strings else ""
    return f"| {names} | {_cell(help_text)} | {shown} | {required} |"


def commands_markdown(parser: argparse.ArgumentParser | None = None) -> str:
    """The command reference page: every subcommand, its usage, options and helps."""
    parser = parser or build_parser()
    lines = ["# Command reference", "",
             "Generated from the argparse parser (`mrta.cli.build_parser`) when the site is built.",
             "Exit code 0 on success, 2 on bad input (one line on stderr; `--debug` shows the",
             "traceback).", "", "## `mrta`", "", parser.description or "", "",
             "| option | what it does | default | required |", "|---|---|---|---|"]
    lines += [_option_row(a) for a in parser._actions
              if a.option_strings and not isinstance(a, argparse._HelpAction)]
    lines.append("")
    for name, help_text, sp in _subcommands(parser):
        # argparse's own wrapping, continuation lines shifted left by the dropped "usage: "
        usage = sp.format_usage().removeprefix("usage: ").rstrip().replace("\n       ", "\n")
        lines += [f"## `mrta {name}`", "", _cell(help_text[:1].upper() + help_text[1:]) + ".", "",
                  "```text", usage, "```", "",
                  "| argument | what it does | default | required |", "|---|---|---|---|"]
        lines += [_option_row(a) for a in sp._actions if not isinstance(a, argparse._HelpAction)]
        lines.append("")
    return "\n".join(lines)


PAGES = {"reference/configuration.md": config_markdown, "reference/commands.md": commands_markdown}


def write_pages(out_dir: Path) -> list[Path]:
    """Write both pages below ``out_dir`` (by hand, outside mkdocs)."""
    written = []
    for rel, make in PAGES.items():
        path = out_dir / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(make() + "\n", encoding="utf-8")
        written.append(path)
    return written


if __name__ == "<run_path>":  # run by mkdocs-gen-files
    import mkdocs_gen_files

    for rel, make in PAGES.items():
        with mkdocs_gen_files.open(rel, "w") as fh:
            fh.write(make() + "\n")
elif __name__ == "__main__":
    for p in write_pages(Path(sys.argv[1] if len(sys.argv) > 1 else "site_reference")):
        print(p)
