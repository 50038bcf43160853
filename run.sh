#!/usr/bin/env bash
# Set-up and entry points for krondyn on a fresh machine.
#   ./run.sh paper   install into .venv, then reproduce the paper's Section 5 example:
#                    the closed-form M, C, g (simplified) and the feedforward experiment
#                    on Pinocchio and MuJoCo, written to out/paper/
#   ./run.sh test    install into .venv (with test dependencies), then run the whole test suite
#   ./run.sh docs    install the docs extra too, then build the documentation site into site/
#                    (MkDocs + mkdocstrings, --strict: a warning or a broken reference fails;
#                    MathJax from Debian's libjs-mathjax, installed here where apt-get can)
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
    # two workers, one test file each (the machine has two cores; files share module fixtures)
    .venv/bin/python -m pytest -q -n 2 --dist loadfile "$@"
    ;;
  docs)
    shift
    docs_stamp=.venv/.krondyn-docs-installed
    if [ ! -f "$docs_stamp" ] || [ pyproject.toml -nt "$docs_stamp" ]; then
      .venv/bin/python -m pip install -q -e '.[docs]'
      touch "$docs_stamp"
    fi
    # MathJax 2 for the math (served from the site: it builds and reads offline), from Debian's
    # libjs-mathjax or KRONDYN_MATHJAX (mkdocs_hooks.py); installed here where apt-get can
    if ! .venv/bin/python -c "import sys, mkdocs_hooks; sys.exit(mkdocs_hooks.mathjax_source() is None)" \
        && command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
      (apt-get install -y -qq --no-install-recommends libjs-mathjax || (apt-get update -qq \
        && apt-get install -y -qq --no-install-recommends libjs-mathjax)) >/dev/null 2>&1 || true
    fi
    .venv/bin/python -m mkdocs build --strict --site-dir site "$@"
    echo "site: site/index.html"
    ;;
  *)
    echo "usage: ./run.sh paper|test|docs [args]" >&2
    exit 2
    ;;
esac
