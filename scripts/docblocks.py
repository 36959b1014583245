"""Generated blocks in hand-written Markdown pages, and the ``--check`` mode
of every docs script.

A page is prose with generated blocks between ``<!-- generated:NAME -->``
and ``<!-- /generated:NAME -->``; a docs script computes the blocks and
:func:`main` rewrites only those (or, with ``--check``, fails if they are
out of date). Usage in a docs script::

    import docblocks

    def build(args) -> dict:            # NAME -> block text, measured here
        ...

    if __name__ == "__main__":
        sys.exit(docblocks.main("docs/page.md", build, __doc__))
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from typing import Callable, Dict, Iterable, Optional, Sequence

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _pattern(name: str) -> "re.Pattern[str]":
    n = re.escape(name)
    return re.compile(rf"(<!-- generated:{n} -->\n)(?:.*?\n)?(<!-- /generated:{n} -->)", re.S)


def names(text: str) -> list:
    """The names of the generated blocks of `text`, in order."""
    return re.findall(r"<!-- generated:([\w.:-]+) -->", text)


def fill(text: str, blocks: Dict[str, str], page: str = "the page") -> str:
    """`text` with each block of `blocks` replaced; a block missing from
    `text` is an error (SystemExit naming it)."""
    for name, body in blocks.items():
        pat = _pattern(name)
        if not pat.search(text):
            raise SystemExit(f"{page} has no block `generated:{name}`")
        text = pat.sub(lambda m: m.group(1) + body.rstrip("\n") + "\n" + m.group(2), text)
    return text


def block(text: str, name: str) -> Optional[str]:
    """The body of block `name` in `text`, or None."""
    m = re.search(
        rf"<!-- generated:{re.escape(name)} -->\n(.*?)<!-- /generated:{re.escape(name)} -->",
        text,
        re.S,
    )
    return None if m is None else m.group(1).rstrip("\n")


def main(
    page: str,
    build: Callable[[argparse.Namespace], Dict[str, str]],
    doc: str,
    argv: Optional[Sequence[str]] = None,
    add_arguments: Optional[Callable[[argparse.ArgumentParser], None]] = None,
    unchecked: Iterable[str] = (),
) -> int:
    """The command line of a docs script for `page` (relative to the repo):
    rewrites its generated blocks from ``build(args)``, or with ``--check``
    exits 1 (naming the blocks) if any differs. Blocks named in `unchecked`
    (timings of this machine) are rewritten but not compared by ``--check``.
    `build` may raise :class:`Skip` to skip the check with its reason."""
    ap = argparse.ArgumentParser(description=doc.strip().splitlines()[0])
    ap.add_argument("--check", action="store_true", help=f"fail if {page} is not up to date")
    if add_arguments is not None:
        add_arguments(ap)
    args = ap.parse_args(argv)
    path = os.path.join(ROOT, page)
    with open(path, encoding="utf-8") as f:
        old = f.read()
    try:
        blocks = build(args)
    except Skip as e:
        print(f"{page}: check skipped: {e}", file=sys.stderr)
        return 0
    new = fill(old, blocks, page)
    if args.check:
        skip = set(unchecked)
        stale = [n for n in blocks if n not in skip and block(new, n) != block(old, n)]
        if stale:
            script = os.path.relpath(sys.argv[0], ROOT) if sys.argv[0] else "the docs script"
            print(
                f"{page} is out of date (blocks {', '.join(stale)}): run python {script}",
                file=sys.stderr,
            )
            return 1
        print(f"{page}: up to date ({len(blocks) - len(skip & set(blocks))} blocks checked)")
        return 0
    if new != old:
        tmp = path + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(new)
        os.replace(tmp, path)
    return 0


class Skip(Exception):
    """Raised by a build function that cannot run here (a missing tool or
    data): the check is skipped with this reason."""


def timing_main(page: str, name: str, measure: Callable[[int], str], doc: str,
                repeats: int) -> int:
    """The command line of a timing script: measures with
    ``measure(repeats)``, prints the text and writes it into block `name`
    of `page` (``--print``: print only). The block holds timings of this
    machine, so ``--check`` does not compare it."""

    def options(ap: argparse.ArgumentParser) -> None:
        ap.add_argument("--repeats", type=int, default=repeats,
                        help=f"timed runs (default {repeats})")
        ap.add_argument("--print", action="store_true", help="print the table, change nothing")

    def build(args: argparse.Namespace) -> Dict[str, str]:
        text = measure(args.repeats)
        print(text)
        if args.print:
            raise SystemExit(0)
        return {name: text}

    return main(page, build, doc, add_arguments=options, unchecked=(name,))
