# The two commands a newcomer needs: `make demo` and `make test`. Both install what is missing first.
SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
# ROS Python is /usr/bin/python3; a pyenv/conda python3 earlier on PATH has no ROS modules.
export PATH := /usr/bin:/bin:$(PATH)
export PYTHONDONTWRITEBYTECODE := 1

ROOT := $(CURDIR)
BUILD := $(ROOT)/build
DEVEL := $(BUILD)/devel
JOBS ?= 2
# Where the real recordings live (read in place, never copied); tests skip what is absent.
SHARED_DATA ?= $(abspath $(ROOT)/../shared/data)
export TACTILE_SHARED_DATA := $(SHARED_DATA)
ROS_SETUP := $(firstword $(wildcard /opt/ros/noetic/setup.bash))
SOURCE_ROS := $(if $(ROS_SETUP),source $(ROS_SETUP);,)
CATKIN_MAKE := catkin_make --source $(ROOT) --build $(BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	-DCATKIN_DEVEL_PREFIX=$(DEVEL) -DPYTHON_EXECUTABLE=/usr/bin/python3 -DTACTILE_SHARED_DATA=$(SHARED_DATA) \
	-DCMAKE_EXPORT_COMPILE_COMMANDS=ON
SOURCE_DEVEL := $(SOURCE_ROS) source $(DEVEL)/setup.bash;

.PHONY: setup build test sanitize lint format demo demo-video vendor-test install-demo clean

setup:
	@$(ROOT)/scripts/setup

# First configure without the devel space, then once more with it sourced: the cached test environment
# (PYTHONPATH of the rostests) is taken from the configure-time environment.
build: setup
	@if [ ! -f $(BUILD)/.configured_with_devel ]; then \
	  $(SOURCE_ROS) $(CATKIN_MAKE) -j$(JOBS); \
	  $(SOURCE_DEVEL) cmake $(BUILD) >/dev/null && touch $(BUILD)/.configured_with_devel; \
	fi
	@$(SOURCE_DEVEL) $(CATKIN_MAKE) -j$(JOBS)

test: build lint sanitize
	@rm -rf $(BUILD)/test_results
	@$(SOURCE_DEVEL) $(CATKIN_MAKE) -j$(JOBS) tests
	@$(SOURCE_DEVEL) $(CATKIN_MAKE) -j1 run_tests
	@$(SOURCE_DEVEL) catkin_test_results --verbose $(BUILD)/test_results
	@$(MAKE) --no-print-directory vendor-test install-demo

# The project cloned into src/ of a workspace beside the real control_msgs and wsg50-ros-pkg (../shared/vendor):
# built by catkin's own toplevel.cmake, the drivers' tests run there (scripts/vendor_workspace; skipped with a
# message where ../shared/vendor is absent).
vendor-test: setup
	@JOBS=$(JOBS) $(ROOT)/scripts/vendor_workspace test

# `catkin_make install` from a clean environment into build/install, and the demo run from it alone.
install-demo: setup
	@JOBS=$(JOBS) SEED=$(SEED) $(ROOT)/scripts/install_demo

# The ROS-free cores and their gtests under AddressSanitizer + UBSan (sanitize/CMakeLists.txt, its own build
# directory); any report or failing test fails the target.
SANITIZE_BUILD := $(BUILD)/sanitize
sanitize: setup
	@cmake -S $(ROOT)/sanitize -B $(SANITIZE_BUILD) -DCMAKE_BUILD_TYPE=Sanitize >/dev/null
	@$(MAKE) --no-print-directory -C $(SANITIZE_BUILD) -j$(JOBS)
	@cd $(SANITIZE_BUILD) && ctest --output-on-failure

lint: setup
	@$(ROOT)/scripts/lint

format: setup
	@$(ROOT)/scripts/lint --fix

# The whole loop in the simulated lab: measure a randomly unbalanced object, regrasp until it holds (SEED=n).
SEED ?= 1
demo: build
	@$(SOURCE_DEVEL) SEED=$(SEED) $(ROOT)/scripts/demo

# A GelSight Mini recording through the driver, and its frame rate.
demo-video: build
	@$(SOURCE_DEVEL) $(ROOT)/scripts/demo_video

clean:
	rm -rf $(BUILD)
