# hexapod - top-level entry points. `make help` lists them.
#
#   make setup     install what is missing (apt packages, .venv, host package)
#   make firmware  AVR ELF + HEX for the ArbotiX-M (build/avr/hexapod.{elf,hex})
#   make native    portable core, native tests, virtual servos, emulator
#   make test      everything above, then every test (native, host, emulated)
#   make bench     cycle counts in simavr and host throughput, `bench <name> ...`
#   make fuzz      bounded libFuzzer runs of the packet parsers
#   make demo      the main job on the emulated robot (or PORT=/dev/ttyUSB0)

SHELL := /bin/bash
ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
VENV := $(ROOT)/.venv
PY := $(VENV)/bin/python
JOBS ?= 2
# Build folder (one per developer tree if you like: make BUILD=$PWD/build-x test).
BUILD ?= $(ROOT)/build
export HEXAPOD_BUILD := $(BUILD)
APT_PACKAGES := gcc-avr avr-libc binutils-avr simavr libsimavr-dev libelf-dev \
                libgtest-dev cmake make g++ clang libclang-rt-14-dev pkg-config python3-venv
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: help setup apt venv firmware native test test-native test-host bench fuzz demo clean

help:
	@sed -n 's/^#   //p' $(firstword $(MAKEFILE_LIST))

setup: apt venv

# Install the Debian packages only when a tool or header is missing.
apt:
	@missing=""; \
	for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "setup: installing$$missing"; \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	fi

$(VENV)/.installed: host/pyproject.toml
	@[ -x $(PY) ] || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e 'host[test]'
	@touch $@

venv: $(VENV)/.installed

$(BUILD)/avr/Makefile:
	cmake -S . -B $(BUILD)/avr -DCMAKE_TOOLCHAIN_FILE=cmake/avr-gcc.cmake -DCMAKE_BUILD_TYPE=MinSizeRel

$(BUILD)/native/Makefile:
	cmake -S . -B $(BUILD)/native -DCMAKE_BUILD_TYPE=RelWithDebInfo

firmware: apt $(BUILD)/avr/Makefile
	cmake --build $(BUILD)/avr -j$(JOBS)

native: apt $(BUILD)/native/Makefile
	cmake --build $(BUILD)/native -j$(JOBS)

test-native: native
	ctest --test-dir $(BUILD)/native --output-on-failure --no-tests=error

test-host: setup firmware native
	$(PY) -m pytest

test: setup firmware native test-native test-host

bench: setup firmware native
	bash tools/run_benches.sh

fuzz: apt
	bash tests/fuzz/run.sh

demo: setup firmware native
	$(VENV)/bin/hexapod demo $(if $(PORT),--port $(PORT)) $(if $(OUT),--out $(OUT))

clean:
	rm -rf $(BUILD)
