# The two user commands. Both install what is missing, configure and build first.
#   make demo   run the simulated worksite with both services and write a report
#   make test   run every test (ctest), fail on any failure
SHELL := /bin/bash
JOBS ?= $(shell nproc)
BUILD ?= build
PRESET ?= default
SCENARIO ?= gentle

.PHONY: all deps configure build demo test acceptance results reliability test-asan clean format package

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

acceptance: build
	cd $(BUILD) && ctest --output-on-failure --timeout 900 -L acceptance

# The closed-loop figures of docs/results.md: 3 scenarios × feedforward on/off, in-process.
results: build
	./tests/results/results.sh $(BUILD)

# The fault matrix of docs/reliability.md: every fault-injection test (label `faults`, the real
# processes in network namespaces; needs root), then the table regenerated from their records.
reliability: build
	rm -rf $(BUILD)/faults
	cd $(BUILD) && ctest --output-on-failure --timeout 900 -L faults
	$(BUILD)/bin/faults_table $(BUILD)/faults docs/reliability.md

# Every test in the Debug + ASan + UBSan build (preset asan, build-asan/; docs/testing.md,
# "Sanitizers"): the asan test preset's ASAN_OPTIONS/UBSAN_OPTIONS, timeouts scaled by
# DOZER_TEST_TIMEOUT_SCALE. Any sanitizer report fails the test that produced it.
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
