# pointmaml: `make demo` (the main job) and `make test` set everything up themselves.
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
FUZZ_SECONDS ?= 60
STAMP := $(BUILD)/.configured

.PHONY: all deps build test test-asan demo bench fuzz clean

all: build

deps:
	bash scripts/install-deps.sh --test

$(STAMP): CMakeLists.txt
	bash scripts/install-deps.sh
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)
	touch $(STAMP)

build: $(STAMP)
	bash scripts/install-deps.sh --test
	cmake --build $(BUILD) -j $(JOBS)

# Tests run JOBS at a time, each with LibTorch's threads: OpenMP threads that spin while they wait
# would take the cores from the other tests (5-14x slower learning tests on 2 cores), so they sleep.
test: build
	cd $(BUILD) && OMP_WAIT_POLICY=PASSIVE ctest --output-on-failure -j $(JOBS) --timeout 900

# The test suite under AddressSanitizer and UndefinedBehaviorSanitizer (torch-free parts:
# Debian's LibTorch is not built with ASan, so its tests run in the normal build).
test-asan:
	bash scripts/install-deps.sh --test
	cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPOINTMAML_SANITIZE=ON -DPOINTMAML_TORCH=OFF
	cmake --build build-asan -j $(JOBS)
	cd build-asan && ASAN_OPTIONS=detect_leaks=1 ctest --output-on-failure -j $(JOBS)

# The demo builds the command-line tools only (pointmaml and pointmaml-torch; the test binaries build with `make test`).
demo: $(STAMP)
	cmake --build $(BUILD) -j $(JOBS) --target pointmaml_main
	$(BUILD)/pointmaml demo --out demo

# The readers under libFuzzer (clang, ASan + UBSan, torch-free) for FUZZ_SECONDS each; findings
# go to build-fuzz/crashes/ and fail the target (see fuzz/run.sh).
fuzz:
	bash scripts/install-deps.sh --fuzz
	JOBS=$(JOBS) bash fuzz/run.sh $(FUZZ_SECONDS)

bench: build
	bash scripts/install-deps.sh --bench
	bash bench/run.sh $(BUILD)

clean:
	rm -rf $(BUILD) build-asan build-fuzz
