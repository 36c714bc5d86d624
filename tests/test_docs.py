"""The documentation as a user meets it: every Python block of the README and docs/ runs as a script
(episode counts made tiny, the code otherwise as written), every `subgoal` command line they show
parses, and the front door stays short and free of development-log references."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from subgoal.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
BLOCK = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)
TINY_EPISODES = 50


def blocks(language: str) -> list[tuple[str, str]]:
    found = []
    for page in PAGES:
        for k, match in enumerate(BLOCK.finditer(page.read_text())):
            if match.group(1) == language:
                found.append((f"{page.relative_to(ROOT)}#{k}", match.group(2)))
    return found


def tiny(code: str) -> str:
    """The snippet with every episode count (training, tests, evaluations) made tiny."""
    return re.sub(r"\bepisodes=\d[\d_]*", f"episodes={TINY_EPISODES}", code)


@pytest.mark.parametrize("where, code", blocks("python"), ids=[w for w, _ in blocks("python")])
def test_every_python_block_runs_as_a_script(tmp_path, where, code):
    script = tmp_path / "snippet.py"
    script.write_text(tiny(code))
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"{where}:\n{done.stderr[-3000:]}"


def command_lines() -> list[tuple[str, str]]:
    lines = []
    for where, code in blocks("bash"):
        for line in code.splitlines():
            line = line.split(" #")[0].strip()
            if line.startswith("subgoal ") and "<" not in line:
                lines.append((where, line))
    return lines


@pytest.mark.parametrize("where, line", command_lines(), ids=[line for _, line in command_lines()])
def test_every_command_line_shown_parses(where, line):
    args = build_parser().parse_args(shlex.split(line)[1:])
    assert args.func is not None, where


def test_the_readme_is_a_short_front_door():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 180
    cells = [cell for line in text.splitlines() if line.startswith("|") for cell in line.split("|")]
    assert max(map(len, cells)) <= 400


DEVELOPMENT_LOG = re.compile(r"#[0-9]{2}\b|rule [0-9a-f]{7}|\brows? [0-9]+|session [0-9]+|shared/reference")
MACHINE_RUN_PATH = re.compile(r"(?<![\w.])/[^\s`'\"()]*/runs/")


def found_in(pattern: re.Pattern, sources) -> list[str]:
    """Every match of ``pattern`` in the files, as ``path:line: match``."""
    return [
        f"{path.relative_to(ROOT)}:{n}: {match.group(0)}"
        for path in sources
        for n, line in enumerate(path.read_text().splitlines(), 1)
        for match in pattern.finditer(line)
    ]


def test_no_issue_numbers_commit_rules_or_row_numbers_for_users():
    sources = [*PAGES, *sorted((ROOT / "src").rglob("*.py")), *sorted((ROOT / "src").rglob("*.yaml"))]
    assert found_in(DEVELOPMENT_LOG, sources) == []


def test_no_page_names_a_run_by_the_path_of_the_machine_it_ran_on():
    """Recorded run paths are shown from their results/runs/ or runs/ folder on (``archive_name``)."""
    assert found_in(MACHINE_RUN_PATH, PAGES) == []


@pytest.mark.skipif(not (ROOT / "mkdocs.yml").is_file(), reason="no site configuration")
def test_every_page_of_docs_is_in_the_site_navigation():
    import yaml

    def names(node):
        if isinstance(node, dict):
            return [n for v in node.values() for n in names(v)]
        if isinstance(node, list):
            return [n for v in node for n in names(v)]
        return [node]

    nav = set(names(yaml.safe_load((ROOT / "mkdocs.yml").read_text())["nav"]))
    pages = {str(p.relative_to(ROOT / "docs")) for p in (ROOT / "docs").rglob("*.md")}
    assert pages - nav == set()


LINK = re.compile(r"\]\(([^)\s]+)\)")


def _tracked() -> set[Path] | None:
    """The files git tracks, or None outside a checkout (a file on disk need not be in the repo)."""
    done = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True)
    if done.returncode != 0:
        return None
    return {(ROOT / name).resolve() for name in done.stdout.decode().split("\0") if name}


def test_every_relative_link_and_figure_is_in_the_repository():
    tracked = _tracked()
    missing = []
    for page in PAGES:
        for target in LINK.findall(page.read_text()):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue
            path = (page.parent / target.split("#")[0]).resolve()
            if not path.exists() or (tracked is not None and path.is_file() and path not in tracked):
                missing.append(f"{page.relative_to(ROOT)} -> {target}")
    assert missing == []


def test_the_readme_blocks_are_their_commands_output():
    """The README's generated tables are what their commands print from the archived runs today."""
    done = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "generated_blocks.py"), "--check", str(ROOT / "README.md")],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    marker = "<!-- generated: subgoal report results/runs/studies/peers --by-world rcvl -->"
    assert marker in (ROOT / "README.md").read_text()
