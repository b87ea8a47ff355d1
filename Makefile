# towerscan: `make serve` and `make test` set up a fresh Debian 12 machine.
BUILD_DIR ?= build
ASAN_DIR  ?= build-asan
FUZZ_DIR  ?= build-fuzz
# Seconds per fuzz target in `make fuzz`.
SECONDS   ?= 60
DATA_DIR  ?= ./var
JOBS      ?= $(shell nproc)
CMAKE_GENERATOR ?= Ninja

.PHONY: deps configure build test serve bench test-asan fuzz format clean

deps:
	@bash deploy/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -G $(CMAKE_GENERATOR) -DCMAKE_BUILD_TYPE=Release >/dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j $(JOBS)

# Serving needs only the towerscan binary, not the tests and benches `build` makes.
serve: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS) --target towerscan
	$(BUILD_DIR)/towerscan serve --data-dir $(DATA_DIR)

bench: build
	bash bench/run.sh $(BUILD_DIR)

test-asan: deps
	@cmake -S . -B $(ASAN_DIR) -G $(CMAKE_GENERATOR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTOWERSCAN_SANITIZE=ON >/dev/null
	@cmake --build $(ASAN_DIR) -j $(JOBS)
	ctest --test-dir $(ASAN_DIR) --output-on-failure -j $(JOBS)

# Each libFuzzer target for SECONDS, one at a time at nice 19 (docs/FUZZING.md).
fuzz: deps
	@bash deploy/install-fuzz-deps.sh
	@CC=clang CXX=clang++ cmake -S . -B $(FUZZ_DIR) -G $(CMAKE_GENERATOR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTOWERSCAN_FUZZ=ON >/dev/null
	@cmake --build $(FUZZ_DIR) -j $(JOBS) --target fuzz_all
	bash tests/fuzz/run.sh $(FUZZ_DIR) $(SECONDS)

format:
	@git ls-files '*.cpp' '*.h' | xargs clang-format -i

clean:
	rm -rf $(BUILD_DIR) $(ASAN_DIR) $(FUZZ_DIR)
