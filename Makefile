# The two commands of the README: `make demo` and `make test`. Both set everything up first:
# a virtualenv in .venv with the package and its test extras, and an ipopt executable (scripts/).
# Finished steps are not redone: the venv and the install are stamp targets, the ipopt script
# returns at once when .venv/bin/ipopt (or the user's own ipopt) already works.

VENV    ?= .venv
PY      := $(VENV)/bin/python
STAMP   := $(VENV)/.robocop-installed
export MPLBACKEND ?= Agg

.PHONY: setup ipopt demo test test-slow compare lint clean

setup: $(STAMP) ipopt

$(PY):
	bash scripts/bootstrap_python.sh $(VENV)

# the suite also runs the CasADi notebooks, Dask sweeps, MuJoCo loops, a scipy class file and nosnoc: make installs those extras
$(STAMP): setup.cfg pyproject.toml | $(PY)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test,compare,distributed,sim,pyrobocop,nonsmooth]'
	touch $@

ipopt: | $(PY)
	bash scripts/provision_ipopt.sh $(VENV)

demo: setup
	$(PY) examples/pushing_obstacles.py

# one pytest worker per CPU; a test file stays on one worker (its module fixtures are computed once)
test: setup
	$(PY) -m pytest -q -n auto --dist loadfile tests

# the long cases the suite runs in a short version (marked `slow`)
test-slow: setup
	$(PY) -m pytest -q -n auto --dist loadfile -m slow tests

compare: setup
	$(PY) comparisons/run_all.py

lint: $(STAMP)
	$(VENV)/bin/ruff check . && $(VENV)/bin/ruff format --check .

clean:
	rm -rf $(VENV) .local build *.egg-info examples/output
