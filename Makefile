# OctoPath's commands. Each target installs what it needs into .venv first, so a fresh clone
# needs nothing but python3 and cargo.
SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c

VENV ?= .venv
PY := $(VENV)/bin/python
CARGO ?= cargo
export PYO3_PYTHON := $(abspath $(PY))
export VIRTUAL_ENV := $(abspath $(VENV))

.PHONY: demo test test-rust test-python bench lint install clean wheel-aarch64 test-aarch64 fuzz

## demo: install, then run the main job on the built-in defaults (writes out/demo/)
demo: install
	$(VENV)/bin/octopath demo --out out/demo

## test: install, then run every Rust and Python test
test: install test-rust test-python

# `--workspace` includes the fuzz crate: its tests replay fuzz/corpus/ plus seeded mutations on
# stable Rust (the short, deterministic run of the fuzz suite).
test-rust:
	$(CARGO) test --workspace --locked

## fuzz: the long fuzz run: each cargo-fuzz target (nightly toolchain, `cargo install
## cargo-fuzz`) for FUZZ_SECONDS, new inputs kept under target/fuzz-corpus/, then the
## hypothesis array properties with many more examples
FUZZ_SECONDS ?= 300
FUZZ_TARGETS := pandar_packet calibration_csv octree_bt octree_ot planner_grid
fuzz: install
	for t in $(FUZZ_TARGETS); do \
		mkdir -p target/fuzz-corpus/$$t; \
		$(CARGO) +nightly fuzz run --fuzz-dir fuzz --features libfuzzer $$t \
			target/fuzz-corpus/$$t fuzz/corpus/$$t -- \
			-max_total_time=$(FUZZ_SECONDS) -timeout=30 -rss_limit_mb=4096; \
	done
	HYPOTHESIS_PROFILE=fuzz $(PY) -m pytest tests/test_fuzz_arrays.py -q

test-python: install
	$(PY) -m pytest

## bench: benchmarks against the named peers (ratios; results under benches/results/)
bench: install
	$(PY) benches/run.py

## lint: formatting, clippy, ruff, and vermin (the Python code runs on 3.8, as pyproject says)
lint: $(VENV)/.deps
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets --locked -- -D warnings
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/vermin -q -t=3.8- --no-tips --no-eval-annotations --violations python tests benches scripts

# The virtual environment and the Python dependencies (redone when pyproject.toml changes; pip
# keeps what is already installed, so PyTorch, a few GB, is downloaded once).
$(PY):
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

$(VENV)/.deps: pyproject.toml | $(PY)
	$(PY) -m pip install -q "maturin>=1.9.4,<2"
	$(PY) -m pip install -q $$($(PY) scripts/extras.py dev plot data train serve cluster robot)
	touch $@

## install: build the extension (release) and install the package into .venv
install: $(VENV)/.deps
	$(VENV)/bin/maturin develop --release --quiet

## wheel-aarch64: cross-build the abi3 manylinux2014_aarch64 wheel (Jetson, JetPack 5) into
## dist/aarch64/; installs Debian's Rust, qemu and mmdebstrap with apt-get (root) when missing
wheel-aarch64: $(VENV)/.deps
	scripts/aarch64/deps.sh
	scripts/aarch64/wheel.sh $(VENV)

## test-aarch64: run scripts/aarch64/smoke.py on that wheel in an arm64 bullseye root under qemu
## and on the x86_64 build, and compare the results
test-aarch64: install wheel-aarch64
	scripts/aarch64/test.sh $(VENV)

clean:
	rm -rf target $(VENV) out
