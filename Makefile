# hslds: one-command set-up. `make reproduce` and `make test` both create .venv if missing.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: venv test reproduce bench lint clean clean-cache

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	# compile the numba solvers once (about 1.5 min on 2 cores), so that no run's timing or
	# progress bar includes it; `hslds warmup` prints the time
	$(BIN)/hslds warmup
	touch $(STAMP)

venv: $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q

reproduce: $(STAMP)
	$(BIN)/hslds reproduce --out out/

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

clean: clean-cache
	rm -rf $(VENV) out .pytest_cache

# numba's cache does not notice edits to the files a cached function calls
# (the next run then compiles again, and says so; `hslds warmup` does it at once)
clean-cache:
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
