# Two entry points: `make demo` and `make test`. Both (re)build .venv from pyproject.toml when it
# is missing or older than pyproject.toml.
#
# A smaller install (docvo runs on the CPU; PyPI's torch brings ~3 GB of CUDA libraries):
#   make demo TORCH_INDEX_URL=https://download.pytorch.org/whl/cpu   torch from that index first
#   make demo VENV_FLAGS=--system-site-packages                      reuse a torch already installed
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
TORCH_INDEX_URL ?=
VENV_FLAGS ?=

.PHONY: demo test notebooks docs bench checkpoint confirmatory clean-venv

define make_venv
	@test -x $(PY) || $(PYTHON) -m venv $(VENV_FLAGS) $(VENV)
	$(PIP) install -q --upgrade pip
	$(if $(TORCH_INDEX_URL),$(PIP) install -q torch --index-url $(TORCH_INDEX_URL))
endef

$(VENV)/.runtime: pyproject.toml
	$(make_venv)
	$(PIP) install -q -e .
	@touch $@

# docvo and its test extras in one pip call (one resolution, one editable build: about a minute less
# on a fresh machine than installing the runtime first); it provides the runtime too.
$(VENV)/.dev: pyproject.toml
	$(make_venv)
	$(PIP) install -q -e '.[dev]'
	@touch $(VENV)/.runtime $@

demo: $(VENV)/.runtime
	$(VENV)/bin/docvo demo

# One test process per core (pytest-xdist; tests are handed out one by one, except that modules
# marked xdist_group, whose module-scoped fixtures are costly, stay on one process), each with one
# thread for torch, numba and BLAS: pools that each start a thread per core on every process would
# oversubscribe the machine many times over.
TEST_THREADS := OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=1
test: $(VENV)/.dev
	$(TEST_THREADS) $(PY) -m pytest -q -n auto --dist loadgroup

# The lessons in JupyterLab: right-click a notebooks/NN_*.py file, Open With > Jupytext Notebook.
$(VENV)/.notebooks: pyproject.toml $(VENV)/.runtime
	$(PIP) install -q -e '.[notebooks]'
	@touch $@

notebooks: $(VENV)/.notebooks
	$(VENV)/bin/jupyter lab notebooks/

# The documentation site (mkdocs.yml: the pages in docs/ and the API reference from the docstrings)
# into site/; --strict turns every warning (a broken link or anchor, a docstring griffe cannot
# read) into an error. `make test` builds it too, into a temporary folder.
$(VENV)/.docs: pyproject.toml $(VENV)/.runtime
	$(PIP) install -q -e '.[docs]'
	@touch $@

docs: $(VENV)/.docs
	NO_MKDOCS_2_WARNING=1 $(PY) -m mkdocs build --strict

bench: $(VENV)/.dev
	$(PY) benchmarks/bench_correction.py

# The shipped demo networks, package data (docvo/networks/shipped/tiny_street/, in the wheel): street
# seeds 1-3 to train, 4 to validate; the demo's seed 0 stays held out. About 45 min on one core of
# this 2-core machine.
CKPT_DATA := data/train
CKPT_RUN := out/train_tiny_street
CKPT_DIR := docvo/networks/shipped/tiny_street
checkpoint: $(VENV)/.runtime
	rm -rf $(CKPT_RUN)
	for s in 1 2 3 4; do $(VENV)/bin/docvo render --scene street --frames 200 --size 416x128 --seed $$s --out $(CKPT_DATA)/street_s$$s; done
	$(VENV)/bin/docvo train --data $(CKPT_DATA)/street_s1 $(CKPT_DATA)/street_s2 $(CKPT_DATA)/street_s3 \
		--val $(CKPT_DATA)/street_s4 --config tiny --steps 1000 --seed 0 --threads 1 --out $(CKPT_RUN)
	mkdir -p $(CKPT_DIR)
	for f in networks.pt config.json history.json; do cp $(CKPT_RUN)/$$f $(CKPT_DIR)/.$$f.tmp && mv $(CKPT_DIR)/.$$f.tmp $(CKPT_DIR)/$$f; done

# The README's verdicts: every study on the confirmatory seeds (1000 and up, which nothing else
# uses), one campaign each into $(CONFIRM_OUT)/PRESET. Hours on two cores: run it in the
# background; cells are kept in each OUT/cells/, so rerunning `make confirmatory` continues where a
# stopped run left off, and `docvo study ... --report-only` redraws a report from them.
# `make -k confirmatory` goes on past a study whose hypotheses failed (exit 1). Cheapest first: the
# ablation (96 cells, about 4 hours on two workers) comes last.
CONFIRM_SEEDS ?= 1000-1015
CONFIRM_OUT ?= out/confirmatory
WORKERS ?= 2
STUDY := $(VENV)/bin/docvo study --seeds $(CONFIRM_SEEDS) --workers $(WORKERS) --no-progress
confirmatory: $(VENV)/.runtime
	$(STUDY) --preset basin --scene street room --out $(CONFIRM_OUT)/basin
	$(STUDY) --preset sweeps --out $(CONFIRM_OUT)/sweeps
	$(STUDY) --preset masks --out $(CONFIRM_OUT)/masks
	$(STUDY) --preset lr --tuning-seeds 100-107 --out $(CONFIRM_OUT)/lr
	$(STUDY) --preset optimizers --out $(CONFIRM_OUT)/optimizers
	$(STUDY) --preset mask-quality --size 416x128 --out $(CONFIRM_OUT)/mask-quality
	$(STUDY) --preset equal-time-sequence --out $(CONFIRM_OUT)/equal-time-sequence
	$(STUDY) --preset optimizers-sequence --out $(CONFIRM_OUT)/optimizers-sequence
	$(STUDY) --preset ablation --scene street street-occluders street-traffic street-busy street-glossy street-exposure \
		--out $(CONFIRM_OUT)/ablation

clean-venv:
	rm -rf $(VENV)
