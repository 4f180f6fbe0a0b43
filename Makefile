# Two commands do everything on a fresh machine: `make report` and `make test`.
VENV := .venv
PY := $(VENV)/bin/python
SSGI := $(VENV)/bin/ssgi
REPORT_DIR := reports/out

.PHONY: setup report test clean

setup:
	@bash tools/setup.sh

report: setup
	@$(SSGI) report --out $(REPORT_DIR)

test:
	@bash tools/setup.sh test
	@$(PY) -m pytest -q

clean:
	rm -rf $(REPORT_DIR) .pytest_cache
