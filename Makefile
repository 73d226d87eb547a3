# elastokin — every target sets itself up first; `make demo` and `make test` work on a fresh machine.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: setup demo test bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[plot,fea,test]'
	touch $(STAMP)

demo: setup
	$(VENV)/bin/elastokin reproduce --out out/reproduce

test: setup
	$(PY) -m pytest -q

bench: setup
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 NUMBA_NUM_THREADS=1 \
	  $(PY) bench/run.py

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info
