#!/usr/bin/env bash
# The mechanical part of the lint clean-up, in order, from the checkout root (the .venv built by
# scripts/venv-run, ruff 0.17.7 from PyPI in a scratch venv: RUFF=/path/to/ruff). Prints the
# docstrings and lines left for a human; then check with ament_flake8 / ament_pep257.
set -euo pipefail
RUFF="${RUFF:-ruff}"
VENV="${VENV:-.venv}"
FILES=(salience_ros test launch bench setup.py tools)
REPORT="$(mktemp)"
FORMAT=(--line-length 99 --target-version py311 --config "format.quote-style='single'")
CHECK=(--line-length 99 --target-version py311
  --config "lint.flake8-quotes.inline-quotes='single'"
  --config "lint.flake8-quotes.multiline-quotes='double'"
  --config "lint.flake8-quotes.docstring-quotes='double'"
  --config "lint.isort.force-sort-within-sections=true"
  --config "lint.isort.case-sensitive=false"
  --config "lint.isort.order-by-type=false"
  --config "lint.isort.combine-as-imports=true"
  --config "lint.isort.relative-imports-order='closest-to-furthest'"
  --config "lint.isort.known-third-party=['salience_ros','support','launch','launch_ros','bench']"
  --config "lint.pydocstyle.convention='pep257'")
flake8() { "$VENV/bin/ament_flake8" "${FILES[@]}" > "$REPORT" 2>&1 || true; }

# 1. Layout, quotes, import order (google style), ruff's docstring fixes.
"$RUFF" format "${FORMAT[@]}" "${FILES[@]}"
"$RUFF" check "${CHECK[@]}" --select Q,I,D --fix \
  --ignore D100,D101,D102,D103,D104,D105,D106,D107,D203,D212,D404,D401 "${FILES[@]}" || true
"$RUFF" format "${FORMAT[@]}" "${FILES[@]}"
# 2. Docstring summaries: one line, a period, "Return ..." (left ones: write a spec, docedit.py).
python3 tools/lint/docfix.py $(git ls-files '*.py')
# 3. ament_pep257 checks D213: a multi-line docstring's summary on its second line.
"$RUFF" check --target-version py311 --select D213 --fix "${FILES[@]}" || true
# 4. Long strings, comments and docstring paragraphs split or re-wrapped, then re-laid out.
for _ in 1 2 3; do
  flake8
  python3 tools/lint/wrap.py "$REPORT" > /dev/null
  "$RUFF" format "${FORMAT[@]}" "${FILES[@]}"
done
# 5. E203 (ruff puts spaces around a slice's colon): after the last ruff format.
flake8
python3 tools/lint/wrap.py "$REPORT"
# 6. The Apache-2.0 header on new files.
python3 tools/lint/add_copyright.py "$(date +%Y)" setup.py \
  $(git ls-files 'salience_ros/*.py' 'salience_ros/*.c' 'salience_ros/*.h' 'test/*.py' \
    'launch/*.py' 'bench/*.py' 'scripts/*.py' 'tools/*.py')
rm -f "$REPORT"
