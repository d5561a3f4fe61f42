# trn -- `make help` lists the targets. Everything runs inside .venv, created on first use.
SHELL := /bin/bash
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
OUTPUT_DIR ?= $(or $(TRN_OUTPUT_DIR),$(CURDIR)/outputs)
UI_PORT ?= 5000
UI_STORE ?= sqlite:///$(OUTPUT_DIR)/mlflow.db

# torch first, at versions that exist as local wheels on the reference machines (x86_64: a CUDA
# build that also runs on CPU; aarch64: a CPU build). Override for your cluster, e.g.
#   make install TORCH_SPEC="torch==2.14.1 torchvision==0.29.1 --index-url https://download.pytorch.org/whl/cu126"
ifeq ($(shell uname -m),aarch64)
TORCH_SPEC ?= torch==2.9.1 torchvision==0.24.1
else
TORCH_SPEC ?= torch==2.14.1 torchvision==0.29.1
endif
EXTRAS ?= dev
# Test processes (pytest-xdist): one per core; most tests start `python -m trn.run` in a subprocess.
TEST_WORKERS ?= auto

.PHONY: help install test test-full test-slow lint format bench ui info world data train characterize quantize mc mc-1km mc-1km-guarded compare report smoke clean clean-all

help: ## list the targets
	@awk 'BEGIN {FS = ":.*## "} /^[a-zA-Z0-9_-]+:.*## / {printf "  %-13s %s\n", $$1, $$2}' $(MAKEFILE_LIST)

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
		{ echo "trn needs Python >= 3.11; set PYTHON=python3.11"; exit 1; }
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install $(TORCH_SPEC)
	$(PY) -m pip install -e '.[$(EXTRAS)]'
	touch $(STAMP)

install: $(STAMP) ## create .venv and install trn editable with the dev tools (EXTRAS=dev,slurm for SLURM)

test: $(STAMP) ## run the fast test suite (installs first if needed; TEST_WORKERS=1 for one process)
	$(PY) -m pytest -n $(TEST_WORKERS)

test-full: $(STAMP) ## run every test, the slow ones too
	$(PY) -m pytest -m "" -n $(TEST_WORKERS)

test-slow: $(STAMP) ## run the slow tests but the every-experiment smoke run (CI runs them after the fast suite)
	$(PY) -m pytest -m "slow and not smoke" -n $(TEST_WORKERS)

lint: $(STAMP) ## ruff: lint and format check
	$(PY) -m ruff check trn tests
	$(PY) -m ruff format --check trn tests

format: $(STAMP) ## ruff: fix what can be fixed and format
	$(PY) -m ruff check --fix trn tests
	$(PY) -m ruff format trn tests

bench: $(STAMP) ## speed/memory benchmarks, each printed as a ratio to its baseline measured in the same run
	$(PY) -m trn.bench

info: $(STAMP) ## print the composed config and library versions (python -m trn.run task=info)
	$(PY) -m trn.run task=info

world: $(STAMP) ## build the synthetic Moon (all tiles; cached) and its figure in experiments/world/
	$(PY) -m trn.run +experiment=build_world

data: $(STAMP) ## render the paper's train / trajectory / characterization datasets (cached by config hash)
	$(PY) -m trn.run +experiment=make_datasets

train: $(STAMP) ## train the CPU detector on the train dataset (python -m trn.run +experiment=train_detector)
	$(PY) -m trn.run +experiment=train_detector

characterize: $(STAMP) ## the paper's 6,500-image sensor characterization (writes experiments/characterize_6500/)
	$(PY) -m trn.run +experiment=characterize_6500

quantize: $(STAMP) ## the shipped detector's int8 network (models/unetpp_cpu/detector_int8.pt), checked against the float one
	$(PY) -m trn.run +experiment=quantize

mc: $(STAMP) ## the main job: the paper's 50-trial Monte Carlo from 5 km (python -m trn.run +experiment=mc_5km)
	$(PY) -m trn.run +experiment=mc_5km

mc-1km: $(STAMP) ## the paper's 500-trial bearing-only descent Monte Carlo from 1 km per axis, bare quadrant spread
	$(PY) -m trn.run +experiment=mc_1km_500

mc-1km-guarded: $(STAMP) ## the same with trn's guards on the quadrant spread (+experiment=mc_1km_500_guarded)
	$(PY) -m trn.run +experiment=mc_1km_500_guarded

compare: $(STAMP) ## a sweep's runs side by side (PARENT=<run id>; default: the latest sweep)
	$(PY) -m trn.run task=compare logger=none parent=$(or $(PARENT),latest)

report: $(STAMP) ## rewrite experiments/<name>/README.md from the MLflow store
	$(PY) -m trn.run task=report logger=none

smoke: $(STAMP) ## every experiment on the tiny world with tiny counts (the real-image ones score nac_dev whole: long)
	$(PY) -m trn.workflow.smoke

ui: $(STAMP) ## MLflow UI on the project store at http://127.0.0.1:5000 (UI_PORT=... to change)
	@mkdir -p $(OUTPUT_DIR)
	@# MLflow 3 opens on its GenAI pages unless asked for the model-training ones (its workflowType switch).
	@echo "trn: the runs: http://127.0.0.1:$(UI_PORT)/#/experiments?workflowType=machine_learning"
	$(VENV)/bin/mlflow server --backend-store-uri $(UI_STORE) --host 127.0.0.1 --port $(UI_PORT) --workers 1

clean: ## remove run folders and caches of tools (keeps the MLflow store and outputs/cache)
	rm -rf $(OUTPUT_DIR)/runs $(OUTPUT_DIR)/multiruns .pytest_cache .ruff_cache
	find . -name __pycache__ -type d -not -path './$(VENV)/*' -prune -exec rm -rf {} +

clean-all: clean ## also remove the MLflow store, its artifacts and outputs/cache (keeps .venv)
	rm -rf $(OUTPUT_DIR)/mlflow.db $(OUTPUT_DIR)/mlflow.db.lock $(OUTPUT_DIR)/mlartifacts $(OUTPUT_DIR)/cache
