# The README's two commands: `make demo` and `make test`.
# Both install what is missing (Debian 12 packages), configure and build in build/, then run.
BUILD    ?= build
JOBS     ?= 2
BUILD_TYPE ?= Release

# Every package the build, the tests and the benchmarks use (see README.md, "Dependencies").
PACKAGES := cmake make g++ pkg-config \
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers vulkan-tools \
  glslc glslang-tools spirv-tools \
  libeigen3-dev libsuitesparse-dev libcgal-dev libopencv-dev libopenexr-dev \
  libgtest-dev libgmock-dev libbenchmark-dev libopenblas-dev \
  libtinyxml2-dev libspectra-dev libmatio-dev libhdf5-dev nlohmann-json3-dev

# Only `make bench` needs these: the PyTorch peer of the network benchmark (bench/peer_torch.py).
BENCH_PACKAGES := python3-torch

.PHONY: all deps deps-bench configure build demo test bench install clean

all: build

# Idempotent and quiet: apt-get runs only when a package is missing.
deps:
	@missing=$$(for p in $(PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "ratbody: installing missing packages:" $$missing; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing >/dev/null || exit 1; \
	fi

deps-bench:
	@$(MAKE) --no-print-directory deps PACKAGES="$(BENCH_PACKAGES)"

configure: deps
	@[ -f $(BUILD)/CMakeCache.txt ] || cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE)

build: configure
	cmake --build $(BUILD) -j$(JOBS)

demo: build
	./$(BUILD)/ratbody demo

test: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

bench: build deps-bench
	./$(BUILD)/bench/ratbody_bench
	/usr/bin/python3 bench/peer_torch.py

install: build
	cmake --install $(BUILD)

clean:
	rm -rf $(BUILD)
