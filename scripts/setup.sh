#!/usr/bin/env bash
# Creates .venv (if missing) and installs subgoal with its test and documentation tools and the
# continuous worlds' MuJoCo packages. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
if ! .venv/bin/python -c "import subgoal, pytest, ruff, hypothesis, mkdocs, gymnasium_robotics" 2>/dev/null || [ pyproject.toml -nt .venv/.installed ]; then
  .venv/bin/pip install -q --upgrade pip
  .venv/bin/pip install -q -e ".[dev,docs,continuous]"
  touch .venv/.installed
fi
