# gcnsim: every target installs what it needs first (scripts/setup.sh is idempotent and fast when set up).
PY := .venv/bin/python
JOBS ?= 2

.PHONY: setup test report bench clean

setup:
	@scripts/setup.sh

test: setup
	$(PY) -m pytest -n $(JOBS) tests

report: setup
	.venv/bin/gcnsim report --out reports --jobs $(JOBS)

bench: setup
	$(PY) benchmarks/run.py

clean:
	rm -rf .venv .gcnsim-cache build *.egg-info
