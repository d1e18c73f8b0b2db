# The README's two commands: `make demo` and `make test`. Both set up .venv first.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: setup check test test-fast demo bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e ".[all]"
	touch $(STAMP)

check: setup
	$(BIN)/ruff check --select F,E9 src tests
	$(BIN)/mypy src/reactask/core src/reactask/specs src/reactask/analysis

test: setup
	$(BIN)/python -m pytest -q

test-fast: setup
	$(BIN)/python -m pytest -q -m "not slow"

demo: setup
	mkdir -p out
	$(BIN)/reactask run stacking --png out/stacking-am.png
	$(BIN)/reactask run stacking --scenario S-c --png out/stacking-S-c.png
	$(BIN)/reactask report --out out/report --episodes 20
	@echo "charts: out/stacking-am.png out/stacking-S-c.png; report: out/report/index.html"

bench: setup
	$(BIN)/reactask bench

clean:
	rm -rf $(VENV) out .pytest_cache .hypothesis
