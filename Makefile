# collinear: a thin wrapper around CMake. Quick start on a fresh machine:
#   make demo    installs what is missing, builds Release, runs the main job: the live tracker on
#                the virtual GigE rig serving the rendered room (scripts/demo_live.sh)
#   make demo-survey  the survey demo of the room rig (`collinear demo`)
#   make test    installs what is missing, builds Release, runs the test suite through ctest
MAKEFLAGS += --no-print-directory
BUILD_DIR ?= build
BUILD_TYPE ?= Release
JOBS ?= $(shell nproc)
CTEST_ARGS ?=

.PHONY: all deps configure build test test-long demo demo-survey bench install clean format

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

# The live job (issue 5): render the room once (cached in $(BUILD_DIR)/demo), serve it as GigE
# cameras in a private network namespace, track it live, print the report.
demo: build
	@scripts/demo_live.sh $(BUILD_DIR)

# The survey of the room rig (resection + intersection against the truth).
demo-survey: build
	$(BUILD_DIR)/bin/collinear demo

bench: build
	@for b in $(BUILD_DIR)/bin/bench_*; do echo "== $$b"; $$b; done

install: build
	cmake --install $(BUILD_DIR) --prefix $(or $(PREFIX),/usr/local)

format:
	clang-format -i $$(git ls-files '*.h' '*.cc')

clean:
	rm -rf $(BUILD_DIR) $(BUILD_DIR).configure.log
