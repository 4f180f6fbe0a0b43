# Two commands do everything on a fresh machine: `make report` and `make test`.
VENV := .venv
PY := $(VENV)/bin/python
SSGI := $(VENV)/bin/ssgi
REPORT_DIR := reports/out

.PHONY: setup report gate test clean

setup:
	@bash tools/setup.sh

report: setup
	@$(SSGI) report --out $(REPORT_DIR)

# The CI gate: the whole library's report at default settings, judged by the shipped bounds.
gate: report
	@$(SSGI) check --report $(REPORT_DIR)/report.json --junit $(REPORT_DIR)/junit.xml

# The gate first, then the suite; the suite reuses the gate's report (tests/reports/gate_report.py)
# and runs even when the gate failed, so one run shows both.
test:
	@bash tools/setup.sh test
	@status=0; \
	$(SSGI) report --out $(REPORT_DIR) && \
	$(SSGI) check --report $(REPORT_DIR)/report.json --junit $(REPORT_DIR)/junit.xml || status=1; \
	SSGI_GATE_REPORT=$(REPORT_DIR)/report.json $(PY) -m pytest -q --durations=30 || status=1; \
	exit $$status

clean:
	rm -rf $(REPORT_DIR) .pytest_cache
