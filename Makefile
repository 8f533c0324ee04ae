# SATI: `make run` (the GUI) and `make test` (every test) on a fresh Debian 12 machine.
# Both depend on `make setup`, which installs only what is missing.

SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BUILD := build
JOBS ?= $(shell nproc)
VENV_STAMP := $(VENV)/.sati-test-installed
BENCH_STAMP := $(VENV)/.sati-bench-installed
CORE := $(BUILD)/cpp/sati-core

.PHONY: setup apt venv build test test-cpp test-python test-docker run bench lint docs clean

setup: apt venv build

apt:
	@scripts/install_apt.sh scripts/apt-packages.txt

venv: apt $(VENV_STAMP)

$(VENV_STAMP): pyproject.toml
	@test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --disable-pip-version-check -e '.[test]'
	@touch $@

$(BUILD)/CMakeCache.txt: CMakeLists.txt
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

build: apt $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j$(JOBS)

test: setup
	ctest --test-dir $(BUILD) --output-on-failure --no-tests=error -j$(JOBS)
	$(VENV)/bin/python -m pytest

test-cpp: setup
	ctest --test-dir $(BUILD) --output-on-failure --no-tests=error -j$(JOBS)

test-python: setup
	$(VENV)/bin/python -m pytest

# The docker compose stack for real (docs/docker.md): starts a Docker engine when none answers,
# builds both images, brings the stack up, checks it as a user would, takes it down.
# DOCKER_SKIP_OK=1 (as .ci/run sets it) turns "no Docker engine can run here" (exit 3) into a
# printed skip; any build, start or check failure still fails.
DOCKER_SKIP_OK ?=
test-docker: venv
	@status=0; PYTHON=$(VENV)/bin/python scripts/docker/test-docker.sh || status=$$?; \
	if [ $$status -eq 3 ] && [ -n "$(DOCKER_SKIP_OK)" ]; then echo "test-docker: skipped"; exit 0; fi; \
	exit $$status

run: setup
	$(VENV)/bin/sati run

$(BENCH_STAMP): pyproject.toml $(VENV_STAMP)
	$(VENV)/bin/python -m pip install --quiet --disable-pip-version-check -e '.[test,bench]'
	@touch $@

bench: setup $(BENCH_STAMP)
	$(VENV)/bin/sati bench bridge
	$(VENV)/bin/sati bench perception
	$(VENV)/bin/sati bench planning
	$(VENV)/bin/sati bench actions
	$(VENV)/bin/sati bench gui

docs: venv
	$(VENV)/bin/python scripts/render_protocol_doc.py

lint: venv
	$(VENV)/bin/python -m ruff check python tests scripts

clean:
	rm -rf $(BUILD)
