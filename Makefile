# taperarm — every target bootstraps .venv when it is missing.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: setup derive test bench reproduce docs clean

$(STAMP): pyproject.toml setup.py
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

# Regenerates generated/ deterministically (fixed hash seed: SymPy's CSE order depends on it).
derive: $(STAMP)
	PYTHONHASHSEED=0 $(PY) -m derive

# Both cores; a module's tests stay on one worker (its module-scoped fixtures are computed once).
test: $(STAMP)
	$(PY) -m pytest -n 2 --dist loadscope

bench: $(STAMP)
	$(VENV)/bin/taperarm bench

# The report, then its section on the nonlinear reference (validation/, the dev extra's Exudyn: about 35 s more).
reproduce: $(STAMP)
	$(VENV)/bin/taperarm reproduce --out reproduce/
	PYTHONPATH=. OPENBLAS_NUM_THREADS=1 $(PY) -m validation.report_section reproduce/

# The documentation site (mkdocs.yml, pages under docs/) into site/; --strict: a broken link fails the build.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

clean:
	rm -rf $(VENV) build dist *.egg-info runtime/*.egg-info
