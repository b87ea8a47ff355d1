# towerscan: `make serve` and `make test` set up a fresh Debian 12 machine.
BUILD_DIR ?= build
ASAN_DIR  ?= build-asan
DATA_DIR  ?= ./var
JOBS      ?= $(shell nproc)
CMAKE_GENERATOR ?= Ninja

.PHONY: deps configure build test serve bench test-asan format clean

deps:
	@bash deploy/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -G $(CMAKE_GENERATOR) -DCMAKE_BUILD_TYPE=Release >/dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j $(JOBS)

serve: build
	$(BUILD_DIR)/towerscan serve --data-dir $(DATA_DIR)

bench: build
	bash bench/run.sh $(BUILD_DIR)

test-asan: deps
	@cmake -S . -B $(ASAN_DIR) -G $(CMAKE_GENERATOR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTOWERSCAN_SANITIZE=ON >/dev/null
	@cmake --build $(ASAN_DIR) -j $(JOBS)
	ctest --test-dir $(ASAN_DIR) --output-on-failure -j $(JOBS)

format:
	@git ls-files '*.cpp' '*.h' | xargs clang-format -i

clean:
	rm -rf $(BUILD_DIR) $(ASAN_DIR)
