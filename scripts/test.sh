#!/usr/bin/env bash
# The whole test suite, lint included, in .venv.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/ruff check src tests benchmarks examples
.venv/bin/ruff format --check src tests benchmarks examples
# The documentation site: a broken link, page or API reference fails here.
NO_MKDOCS_2_WARNING=1 .venv/bin/mkdocs build --strict --quiet
# One test process per core (pytest-xdist): most tests are single-threaded learning runs.
.venv/bin/pytest -q -n 2 "$@"
