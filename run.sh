#!/usr/bin/env bash
# Set-up and entry points for krondyn on a fresh machine.
#   ./run.sh paper   install into .venv, then reproduce the paper's Section 5 example:
#                    the closed-form M, C, g (simplified) and the feedforward experiment
#                    on Pinocchio and MuJoCo, written to out/paper/
#   ./run.sh test    install into .venv (with test dependencies), then run the whole test suite
#   ./run.sh docs    install the docs extra too, then build the documentation site into site/
#                    (MkDocs + mkdocstrings, --strict: a warning or a broken reference fails)
set -euo pipefail
cd "$(dirname "$0")"
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
stamp=.venv/.krondyn-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  .venv/bin/python -m pip install -q --upgrade pip >/dev/null
  .venv/bin/python -m pip install -q -e '.[test,all]'
  touch "$stamp"
fi
case "${1:-}" in
  paper)
    shift
    .venv/bin/krondyn derive paper-3link --simplify
    .venv/bin/krondyn paper --output out/paper "$@"
    echo "report: out/paper/report.md (figures torques.png, tracking.png; results.json)"
    ;;
  test)
    shift
    .venv/bin/python -m pytest -q "$@"
    ;;
  docs)
    shift
    docs_stamp=.venv/.krondyn-docs-installed
    if [ ! -f "$docs_stamp" ] || [ pyproject.toml -nt "$docs_stamp" ]; then
      .venv/bin/python -m pip install -q -e '.[docs]'
      touch "$docs_stamp"
    fi
    .venv/bin/python -m mkdocs build --strict --site-dir site "$@"
    echo "site: site/index.html"
    ;;
  *)
    echo "usage: ./run.sh paper|test|docs [args]" >&2
    exit 2
    ;;
esac
