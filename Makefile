# collinear: a thin wrapper around CMake. Quick start on a fresh machine:
#   make demo    installs what is missing, builds Release, runs the main job on its default
#   make test    installs what is missing, builds Release, runs the test suite through ctest
MAKEFLAGS += --no-print-directory
BUILD_DIR ?= build
BUILD_TYPE ?= Release
JOBS ?= $(shell nproc)
CTEST_ARGS ?=

.PHONY: all deps configure build test test-long demo bench install clean format

all: build

deps:
	@scripts/install_deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) > $(BUILD_DIR).configure.log 2>&1 \
	  || (cat $(BUILD_DIR).configure.log; exit 1)

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

# The unit suite: everything except the long accuracy and soak runs.
test: build
	cd $(BUILD_DIR) && ctest -LE long --output-on-failure -j $(JOBS) $(CTEST_ARGS)

# Long accuracy and soak runs (ctest -L long).
test-long: build
	cd $(BUILD_DIR) && ctest -L long --output-on-failure $(CTEST_ARGS)

demo: build
	$(BUILD_DIR)/bin/collinear demo

bench: build
	@for b in $(BUILD_DIR)/bin/bench_*; do echo "== $$b"; $$b; done

install: build
	cmake --install $(BUILD_DIR) --prefix $(or $(PREFIX),/usr/local)

format:
	clang-format -i $$(git ls-files '*.h' '*.cc')

clean:
	rm -rf $(BUILD_DIR) $(BUILD_DIR).configure.log
