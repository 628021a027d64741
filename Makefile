# The README's commands. Each installs the Debian packages it needs when they are missing.
#   make test       Release build in build/, then the test suite (ctest, label "validate" excluded)
#   make validate   the long physics validations (ctest label "validate")
#   make bench      the benchmark programs, JSON into out/bench/
#   make asan       the whole test suite under AddressSanitizer + UBSan, in build-asan/
#   make silo       the default continuum silo, outputs and plots in out/silo/
#   make beverloo   the silo's Beverloo series and fit, in out/beverloo/
#   make resolution the silo's Qbar at four cell sizes, order and extrapolation, in out/resolution/
#   make install    PREFIX=/usr/local

JOBS   ?= $(shell nproc)
PREFIX ?= /usr/local
BUILD  ?= build

.PHONY: all deps configure build test validate bench asan install clean silo beverloo resolution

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
	@$(BUILD)/benchmarks/bench_granular --json out/bench/bench_granular.json
	@$(BUILD)/benchmarks/bench_silo --max-level 7 --json out/bench/bench_silo.json

# ctest through the asan test preset: it carries the sanitizers' runtime options
# (ASAN_OPTIONS, UBSAN_OPTIONS) and the exclusion of label validate, in one place.
asan: deps
	@cmake --preset asan > /dev/null
	@cmake --build build-asan -j $(JOBS)
	@ctest --preset asan --output-on-failure -j $(JOBS)

install: build
	@cmake --install $(BUILD) --prefix $(PREFIX)

# the default continuum silo (W = H = 90 d, L = 14.06 d) at maxlevel 7 (cells of 0.70 d at
# the outlet and the surface), to 1.5 T0, outputs and plots in out/silo/; on SILO_THREADS
# threads, 1 unless given: this tree's loops are too small to share (on this 2-core machine
# 30.3 s on one thread against 35.0 s on two, the same bits: docs/silo.md, "Two threads")
SILO_THREADS ?= 1
silo: build
	@scripts/install-deps.sh plots
	@mkdir -p out/silo
	@OMP_NUM_THREADS=$(SILO_THREADS) $(BUILD)/examples/silo --maxlevel 7 --out out/silo
	@/usr/bin/python3 examples/silo/plot_silo.py out/silo
	@echo "make silo: outputs and plots (discharge.png, free_surfaces.png, profiles_t10.png, fields_t*.png) in out/silo/"

# the Beverloo series (scripts/beverloo.py): the study's seven outlets, JOBS runs at a time
# (2 unless JOBS is given), each to T0, fitted to Qbar = C (L/d - k)^(3/2); beverloo.json
# and beverloo.png in out/beverloo/. Options (make variables):
#   make beverloo W=180 H=90 MU_S=0.32 DMU=0.88 MIX=harmonic WALLS=free-slip MAXLEVEL=7
#   make beverloo DISCRETE=1 W=30 H=30   (the Contact Dynamics silo, in out/beverloo_discrete/;
#                                         DT=0.002 CAP=20000 for its time step and sweeps cap)
# A series stopped halfway resumes when run again with the same settings: finished runs are
# reused, unfinished ones continued from their last checkpoint; FRESH=1 starts all afresh.
# THREADS=N runs each on N threads (1; the discrete series' first run, alone, on JOBS x N).
BEVERLOO_JOBS = $(if $(filter command line environment,$(origin JOBS)),$(JOBS),2)
beverloo: build
	@scripts/install-deps.sh plots
	@/usr/bin/python3 scripts/beverloo.py --jobs $(BEVERLOO_JOBS) --silo $(BUILD)/examples/silo --out out/beverloo$(if $(DISCRETE),_discrete) \
	  $(if $(W),--W $(W)) $(if $(MU_S),--mu-s $(MU_S)) $(if $(DMU),--dmu $(DMU)) $(if $(MIX),--mix $(MIX)) \
	  $(if $(WALLS),--walls $(WALLS)) $(if $(MAXLEVEL),--maxlevel $(MAXLEVEL)) $(if $(H),--H $(H)) \
	  $(if $(DISCRETE),--discrete) $(if $(DT),--dt $(DT)) $(if $(CAP),--cap $(CAP)) $(if $(FRESH),--fresh) \
	  $(if $(THREADS),--threads $(THREADS))

# the resolution study (scripts/resolution.py): the default silo to T0 at maxlevel 6 to 9
# (finest cells of 1.41 to 0.18 d), one after the other on one thread (about 1.5 hours,
# most of it maxlevel 9); resolution.json and resolution.png in out/resolution/
resolution: build
	@scripts/install-deps.sh plots
	@/usr/bin/python3 scripts/resolution.py --silo $(BUILD)/examples/silo --out out/resolution

clean:
	rm -rf $(BUILD) build-asan
