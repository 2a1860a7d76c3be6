# The two user commands. Both install what is missing, configure and build first.
#   make demo   run the simulated worksite with both services and write a report
#   make test   run every test (ctest), fail on any failure
SHELL := /bin/bash
JOBS ?= $(shell nproc)
BUILD ?= build
PRESET ?= default
SCENARIO ?= gentle

.PHONY: all deps configure build demo test acceptance results sweep reliability test-asan test-fuzz test-arm64 fuzz clean format package

all: build

deps:
	@./deploy/install-deps.sh

$(BUILD)/build.ninja: | deps
	cmake --preset $(PRESET)

configure: deps $(BUILD)/build.ninja

build: configure
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	./tests/demo/run-demo.sh $(BUILD) $(SCENARIO)

# Every test, including the closed-loop acceptance runs (label `acceptance`; the real-time
# distributed one runs alone). `make acceptance` runs only those.
test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 900
	$(if $(filter default,$(PRESET)),$(MAKE) test-fuzz)

# The sanitizer stage of `make test` (docs/testing.md "Fuzzing"): clang 14 with ASan + UBSan in
# $(FUZZ_BUILD) (preset `fuzz`), only the fuzz targets and the unit tests of the cores and
# decoders built; each fuzz target runs FUZZ_CI_SECONDS from its corpus (ctest label `fuzz`),
# then those unit tests (label `unit`) run in that build.
FUZZ_BUILD ?= build-fuzz
FUZZ_CI_SECONDS ?= 25
CCACHE := $(shell command -v ccache 2>/dev/null)
FUZZ_CONFIGURE = cmake --preset fuzz -DDOZER_FUZZ_SECONDS=$(FUZZ_CI_SECONDS) \
	$(if $(CCACHE),-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
test-fuzz: deps
	$(FUZZ_CONFIGURE)
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target dozer_sanitizer_ci
	cd $(FUZZ_BUILD) && ctest --output-on-failure -j $(JOBS) -L fuzz
	cd $(FUZZ_BUILD) && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
		ctest --output-on-failure -j $(JOBS) -L unit --timeout 300

# A longer fuzzing campaign: FUZZ_SECONDS per target (default 600), FUZZ_TARGETS (default all),
# new inputs kept in $(FUZZ_BUILD)/fuzz/corpus-<target>, the figures in
# $(FUZZ_BUILD)/fuzz/campaign/summary.md (the table of docs/testing.md).
FUZZ_SECONDS ?= 600
FUZZ_TARGETS ?=
fuzz: deps
	$(FUZZ_CONFIGURE)
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target dozer_sanitizer_ci
	./tests/fuzz/campaign.sh $(FUZZ_BUILD) $(FUZZ_SECONDS) $(FUZZ_TARGETS)

acceptance: build
	cd $(BUILD) && ctest --output-on-failure --timeout 900 -L acceptance

# The closed-loop figures of docs/results.md: 3 scenarios × feedforward on/off, in-process.
results: build
	./tests/results/results.sh $(BUILD)

# The closed-loop distributions of docs/results.md "Sweeps": config/sweeps/full.yaml (the shipped
# scenarios × 20 seeds × feedforward on/off), JOBS dozer-sim processes at a time, into out/sweep
# (runs.csv, table.csv, ratios.csv, table.md); goals reported, not asserted (SWEEP_SPEC, SWEEP_OUT).
SWEEP_SPEC ?= config/sweeps/full.yaml
SWEEP_OUT ?= out/sweep
sweep: build
	$(BUILD)/bin/dozer-sweep $(SWEEP_SPEC) --jobs $(JOBS) --out $(SWEEP_OUT)

# The fault matrix of docs/reliability.md: every fault-injection test (label `faults`, the real
# processes in network namespaces; needs root), then the table regenerated from their records.
reliability: build
	rm -rf $(BUILD)/faults
	cd $(BUILD) && ctest --output-on-failure --timeout 900 -L faults
	$(BUILD)/bin/faults_table $(BUILD)/faults docs/reliability.md

# Every test in the Debug + ASan + UBSan build (preset asan, build-asan/; docs/testing.md,
# "Sanitizers"): the asan test preset's ASAN_OPTIONS/UBSAN_OPTIONS, timeouts scaled by
# DOZER_TEST_TIMEOUT_SCALE. Any sanitizer report fails the test that produced it.
# The map update's NEON branches (the Jetson) against the reference loop, cross-compiled for
# aarch64 and run under qemu-user (installs g++-aarch64-linux-gnu and qemu-user when missing).
test-arm64:
	./tests/arm64/parity.sh build-arm64

test-asan:
	$(MAKE) build BUILD=build-asan PRESET=asan
	ctest --preset asan -j $(JOBS) --timeout 3600

format:
	git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

# Debian packages (dozer-common, dozer-mapping, dozer-control, dozer-tools) in $(BUILD)/packages;
# docs/operations.md says how to install them.
package: build
	cd $(BUILD) && cpack --config CPackConfig.cmake -G DEB -B $(abspath $(BUILD))/packages
	@ls -1 $(BUILD)/packages/*.deb

clean:
	rm -rf $(BUILD)
