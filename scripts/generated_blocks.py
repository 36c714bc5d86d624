"""Rewrites the generated blocks of markdown pages from the commands that generate them.

A block is the text between a line ``<!-- generated: COMMAND -->`` and the next line
``<!-- end generated -->``; COMMAND is a `subgoal` command line, run from the repository's root.

    python scripts/generated_blocks.py README.md            # rewrite the blocks in place
    python scripts/generated_blocks.py --check README.md    # exit 1 if a block is not its command's output
"""

from __future__ import annotations

import argparse
import re
import shlex
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"^<!-- generated: (.+?) -->\n(.*?)^<!-- end generated -->$", re.S | re.M)


def output(command: str) -> str:
    argv = shlex.split(command)
    if argv[0] != "subgoal":
        raise SystemExit(f"generated_blocks: only subgoal commands generate blocks, not {argv[0]!r}")
    done = subprocess.run(
        [sys.executable, "-m", "subgoal.cli", *argv[1:]], cwd=ROOT, capture_output=True, text=True, check=False
    )
    if done.returncode != 0:
        raise SystemExit(f"generated_blocks: {command!r} failed: {done.stderr.strip()}")
    return done.stdout


def regenerated(text: str) -> str:
    return BLOCK.sub(lambda m: f"<!-- generated: {m.group(1)} -->\n{output(m.group(1))}<!-- end generated -->", text)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pages", type=Path, nargs="+")
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if a block is stale")
    args = parser.parse_args()
    stale = []
    for page in args.pages:
        text = page.read_text()
        fresh = regenerated(text)
        if fresh != text:
            stale.append(str(page))
            if not args.check:
                page.write_text(fresh)
    if args.check and stale:
        print(f"generated blocks out of date: {', '.join(stale)} (python scripts/generated_blocks.py PAGE)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
