# FlexArm CoSim entry points. Fresh machine: `make install && make test`.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
COSIM := $(VENV)/bin/cosim

SCENARIO ?=

.PHONY: install engine fmus test bench clean cosim regress bless plots

install: $(VENV)/.installed engine fmus

# the native stepping core (cosim/master/c/engine.c); built on first use too, cached by source hash
engine: $(VENV)/.installed
	$(PY) -m cosim.master.native_build

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $@

fmus: $(VENV)/.installed
	$(COSIM) build

test: $(VENV)/.installed
	$(PY) -m pytest -q

cosim: $(VENV)/.installed
	$(COSIM) run $(if $(SCENARIO),$(SCENARIO),--all)
	$(if $(SCENARIO),,$(COSIM) sweep deluca_stiffness && $(COSIM) sweep kwonbook_stiffness)
	$(if $(SCENARIO),,$(COSIM) report)

regress: $(VENV)/.installed
	$(COSIM) regress

bless: $(VENV)/.installed
	@test -n "$(SCENARIO)" || { echo "make bless SCENARIO=name: which reference to replace?"; exit 2; }
	$(COSIM) run $(SCENARIO)
	$(COSIM) bless $(SCENARIO)

plots: $(VENV)/.installed
	$(COSIM) run $(if $(SCENARIO),$(SCENARIO),--all) > /dev/null
	-$(COSIM) compare $(if $(SCENARIO),$(SCENARIO),--all)
	$(PY) -c 'from cosim.reports.flexible import plot_all; print(*plot_all(), sep="\n")'
	$(PY) -c 'from cosim.reports.shaping import plot; print(plot())'

bench: $(VENV)/.installed
	$(PY) bench/run.py

clean:
	rm -rf fmus results build *.egg-info cosim/master/c/_build
