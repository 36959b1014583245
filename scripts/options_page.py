#!/usr/bin/env python3
"""Regenerates the option tables of docs/options.md and the option parts of
python/cspr/_cspr.pyi from the core's option schema (cspr._cspr.option_schema()).

    python scripts/options_page.py            # rewrite the generated parts
    python scripts/options_page.py --check    # exit 1 if either is not up to date

Each option set (controller, simulation, ...) is a serde struct in cspr-core;
its fields, types, choices, defaults and doc comments are the schema. The
generated parts are:

- in docs/options.md, the block between ``<!-- generated:options -->`` and
  ``<!-- /generated:options -->``, a table per option set;
- in the stub, the block between ``# generated:option-sets`` and
  ``# /generated:option-sets`` (a TypedDict per option set, for the dicts
  that ``controller=`` and the runs of ``simulate_batch`` take), and every
  parameter line tagged ``# group.field``, rewritten with the field's type
  and default.
"""

from __future__ import annotations

import os
import re
import sys
from typing import Any, Dict, List, Optional, Sequence

import docblocks

import cspr

ROOT = docblocks.ROOT
STUB = os.path.join(ROOT, "python", "cspr", "_cspr.pyi")
STUB_BLOCK = re.compile(r"(# generated:option-sets\n).*?(# /generated:option-sets\n)", re.S)
TAGGED = re.compile(r"^(\s*)(\w+): .*,  # (\w+)\.(\w+)$", re.M)

#: Where each option set is used, for the page.
USED_BY = {
    "controller": "`CascadePD.tuned` and `CascadePD(...)` (the modes), `controller={...}` in "
    "`simulate`, `track` and the runs of `simulate_batch`, the flat controller keys of a "
    "`simulate_batch` run, the `[controller]` table of a scenario file",
    "simulation": "keywords of `simulate` and `track`, keys of a `simulate_batch` run",
    "model_error": "the `model_error` dict of a `simulate_batch` run",
    "planner": "keywords of `plan_pick_place`, `Scenario.plan`, `simulate` and the runs of "
    "`simulate_batch`, the `[planner]` table of a scenario file",
}


def python_type(field: Dict[str, Any]) -> str:
    """The annotation of a field."""
    if field["choices"]:
        t = "Literal[" + ", ".join(literal(c) for c in field["choices"]) + "]"
    else:
        t = field["type"]
    return f"Optional[{t}]" if field["nullable"] else t


def clean(doc: str) -> str:
    """A doc comment without rustdoc links, on one line."""
    doc = re.sub(r"\[`([^`]+)`\]", r"`\1`", doc)
    return " ".join(doc.split())


def literal(value: Any) -> str:
    """A Python literal, strings in double quotes (the stub's style)."""
    return '"' + value + '"' if isinstance(value, str) else repr(value)


def default_text(value: Any) -> str:
    return literal(value)


def class_name(group: str) -> str:
    return "_" + "".join(p.capitalize() for p in group.split("_")) + "Options"


def stub_block(schema: Dict[str, Dict[str, Dict[str, Any]]]) -> str:
    out: List[str] = []
    for group, fields in schema.items():
        out.append(f"class {class_name(group)}(TypedDict, total=False):")
        out.append(f'    """The {group} options (docs/options.md)."""')
        out.append("")
        for name, f in fields.items():
            out.append(f"    {name}: {python_type(f)}")
            out.append(f'    """{clean(f["doc"])}"""')
        out.append("")
    return "\n".join(out)


def stub_text(text: str, schema: Dict[str, Dict[str, Dict[str, Any]]]) -> str:
    """The stub with its generated parts rewritten."""
    if not STUB_BLOCK.search(text):
        raise SystemExit(f"{STUB} has no block `# generated:option-sets`")
    text = STUB_BLOCK.sub(lambda m: m.group(1) + stub_block(schema) + m.group(2), text)

    def line(m: "re.Match[str]") -> str:
        indent, name, group, field = m.groups()
        if group not in schema or field not in schema[group]:
            raise SystemExit(f"{STUB}: `# {group}.{field}` is not in the option schema")
        f = schema[group][field]
        return f"{indent}{name}: {python_type(f)} = {default_text(f['default'])},  # {group}.{field}"

    return TAGGED.sub(line, text)


def page_table(group: str, fields: Dict[str, Dict[str, Any]]) -> str:
    rows = ["| option | type | default | meaning |", "|---|---|---|---|"]
    for name, f in fields.items():
        t = " \\| ".join(f"`{c!r}`" for c in f["choices"]) if f["choices"] else f["type"]
        if f["nullable"]:
            t += " or None"
        rows.append(f"| `{name}` | {t} | `{default_text(f['default'])}` | {clean(f['doc'])} |")
    used = USED_BY.get(group)
    head = f"Used by: {used}.\n\n" if used else ""
    return head + "\n".join(rows)


def build(check: bool) -> Dict[str, str]:
    schema = cspr._cspr.option_schema()
    with open(STUB, encoding="utf-8") as f:
        old = f.read()
    new = stub_text(old, schema)
    if check and new != old:
        print(
            f"{os.path.relpath(STUB, ROOT)} is out of date: run python scripts/options_page.py",
            file=sys.stderr,
        )
        raise SystemExit(1)
    if not check and new != old:
        with open(STUB + ".tmp", "w", encoding="utf-8") as f:
            f.write(new)
        os.replace(STUB + ".tmp", STUB)
    return {
        "options": "\n\n".join(
            f"## {group}\n\n{page_table(group, fields)}" for group, fields in schema.items()
        )
    }


def main(argv: Optional[Sequence[str]] = None) -> int:
    return docblocks.main("docs/options.md", lambda args: build(args.check), __doc__, argv)


if __name__ == "__main__":
    sys.exit(main())
