# The README's commands. Each installs the Debian packages it needs when they are missing.
#   make test       Release build in build/, then the test suite (ctest, label "validate" excluded)
#   make validate   the long physics validations (ctest label "validate")
#   make bench      the benchmark programs, JSON into out/bench/
#   make asan       the whole test suite under AddressSanitizer + UBSan, in build-asan/
#   make install    PREFIX=/usr/local

JOBS   ?= $(shell nproc)
PREFIX ?= /usr/local
BUILD  ?= build

.PHONY: all deps configure build test validate bench asan install clean silo

all: build

deps:
	@scripts/install-deps.sh

configure: deps
	@cmake --preset release -B $(BUILD) > /dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

test: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -LE validate

validate: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -L validate

bench: build
	@mkdir -p out/bench
	@$(BUILD)/benchmarks/bench_tree --json out/bench/bench_tree.json
	@$(BUILD)/benchmarks/bench_kernels --json out/bench/bench_kernels.json
	@$(BUILD)/benchmarks/bench_poisson --json out/bench/bench_poisson.json
	@$(BUILD)/benchmarks/bench_viscosity --json out/bench/bench_viscosity.json
	@$(BUILD)/benchmarks/bench_cavity --json out/bench/bench_cavity.json
	@$(BUILD)/benchmarks/bench_vof --json out/bench/bench_vof.json
	@$(BUILD)/benchmarks/bench_contact --json out/bench/bench_contact.json

# ctest through the asan test preset: it carries the sanitizers' runtime options
# (ASAN_OPTIONS, UBSAN_OPTIONS) and the exclusion of label validate, in one place.
asan: deps
	@cmake --preset asan > /dev/null
	@cmake --build build-asan -j $(JOBS)
	@ctest --preset asan --output-on-failure -j $(JOBS)

install: build
	@cmake --install $(BUILD) --prefix $(PREFIX)

silo:
	@echo "make silo: the continuum silo is not built yet (see issues)" >&2; exit 1

clean:
	rm -rf $(BUILD) build-asan
