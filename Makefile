# Set-up is idempotent: each target installs what it needs when it is missing.
PY ?= python3
STAMP := .install-stamp
DOCS_STAMP := .docs-stamp
# Small dense products are 2-3x slower with threaded OpenBLAS on 2 shared cores (measured,
# docs/bim.md); the solver's hot loops are its own numba kernels.
export OPENBLAS_NUM_THREADS ?= 1

.PHONY: install run test test-study test-fast bench lint clean docs

install: $(STAMP)

# (no system packages: shtns, which needed libfftw3-dev, was measured and dropped, docs/bim.md)
$(STAMP): pyproject.toml
	$(PY) -m pip install -q -e '.[test]'
	@touch $(STAMP)

$(DOCS_STAMP): pyproject.toml
	$(PY) -m pip install -q -e '.[test,docs]'
	@touch $(STAMP) $(DOCS_STAMP)

## the main job on its embedded default: the paper's tables and figures under out/
run: install
	$(PY) -m validation run

## the full test suite (fast + slow validation tests), as CI runs it
test: install
	$(PY) -m pytest

## the full-equation studies kept as tests (tens of minutes; not part of make test / CI)
test-study: install
	$(PY) -m pytest -m study

## the fast suite only
test-fast: install
	$(PY) -m pytest -m "not slow and not study"

bench: install
	$(PY) scripts/bench_reduced.py
	$(PY) scripts/bench_bim.py

lint: install
	$(PY) -m ruff check bim reduced validation tests scripts

clean:
	rm -rf out .pytest_cache docs/_build docs/reference docs/auto_examples $(STAMP) $(DOCS_STAMP)

## the API reference and the executed examples (Sphinx, warnings as errors) under docs/_build
docs: $(DOCS_STAMP)
	$(PY) -m sphinx -W --keep-going -b html docs docs/_build/html
