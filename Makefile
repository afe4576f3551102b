# imitgym: the two commands of the README, and the checks CI runs.
#   make demo   set up, build, and run the main demonstration
#   make test   set up, then every check: fmt, clippy, tests (doc-tests too), docs
SHELL := /bin/bash
CARGO ?= cargo
export CARGO_TERM_COLOR ?= never
# Binaries find libmujoco by rpath; doc-tests are linked in a temporary directory, so they
# need the loader path.
export LD_LIBRARY_PATH := $(CURDIR)/.mujoco/lib$(if $(LD_LIBRARY_PATH),:$(LD_LIBRARY_PATH))
# The on-disk demonstration cache of the tests and the demo: inside the build tree, not the
# user's cache directory (set IMITGYM_CACHE=off to compute every demonstration).
export IMITGYM_CACHE ?= $(CURDIR)/target/imitgym-cache

.PHONY: setup demo test test-50 build fmt-check clippy doc cargo-test clean-mujoco

setup:
	@./scripts/setup.sh

build: setup
	$(CARGO) build --release -p imitgym-cli

demo: build
	./target/release/imitgym demo --out out/demo

fmt-check:
	$(CARGO) fmt --all --check

clippy: setup
	$(CARGO) clippy --workspace --all-targets -- -D warnings

doc: setup
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --workspace --no-deps

cargo-test: setup
	$(CARGO) test --workspace

test: setup fmt-check clippy cargo-test doc
	@echo "make test: all checks passed"

# The shared harness run of crates/agents/tests/benchmark.rs over 50 seeds per task instead
# of CI's 3 (release build, 2 cores: about 45 minutes, 21 once the demonstrations are in
# IMITGYM_CACHE); the report goes to out/benchmark-50.json.
test-50: setup
	mkdir -p out
	IMITGYM_BENCHMARK_TRIALS=50 IMITGYM_BENCHMARK_JSON=$(CURDIR)/out/benchmark-50.json \
		$(CARGO) test --release -p imitgym-agents --test benchmark -- --nocapture

clean-mujoco:
	rm -rf .mujoco
