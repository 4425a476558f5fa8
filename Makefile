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
  libtinyxml2-dev libspectra-dev libmatio-dev libhdf5-dev nlohmann-json3-dev \
  pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib \
  snakemake

# Only `make bench` needs these: the PyTorch peer of the network benchmark (bench/peer_torch.py).
BENCH_PACKAGES := python3-torch

.PHONY: all deps deps-bench configure build demo test bench install clean test-asan test-tsan fuzz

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

# ---- sanitizer builds (docs/reliability.md) ------------------------------------------------------------
# Each in its own build folder, RelWithDebInfo at -O1 with assertions on; tests/sanitizers/run_tests.sh runs the
# named test binaries and fails on any report, in a test or in a tool it runs.
#   make test-asan: AddressSanitizer + UndefinedBehaviorSanitizer, the readers', writers' and model's tests.
#   make test-tsan: ThreadSanitizer, the thread pool's (kernels_ref/parallel.cpp) and the Vulkan recorder's tests.
ASAN_BUILD ?= build-asan
TSAN_BUILD ?= build-tsan
# Longest first: run_tests.sh runs JOBS at a time in this order.
ASAN_TESTS ?= test_model_train test_cli_import test_reliability_cli test_nn_network test_model_new_rat \
  test_io_keypoints test_io_safetensors test_io_surface test_arap_io test_atomic_file test_geom_mesh \
  test_reliability_numbers test_reliability_fuzz_regressions test_model_losses test_model_ridge \
  test_model_keypoint_smoothing test_adamw test_io_keypoints_stream test_cli_args test_reliability_gpu_limits
# What CI runs (.ci/run: make test-asan ASAN_TESTS='$(ASAN_CI_TESTS)'): the binaries run clean under ASan so far
# (docs/reliability.md); the rest of ASAN_TESTS joins once it has.
ASAN_CI_TESTS := test_model_train test_cli_import test_nn_network test_model_new_rat test_io_keypoints \
  test_io_safetensors test_io_surface test_arap_io test_atomic_file test_geom_mesh test_reliability_numbers \
  test_model_losses test_model_ridge test_model_keypoint_smoothing test_adamw test_io_keypoints_stream test_cli_args \
  test_reliability_gpu_limits
TSAN_TESTS ?= test_gemm test_reduce test_elementwise test_gpu_context
SANITIZER_CMAKE := -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g" -DRATBODY_BUILD_BENCH=OFF

test-asan: deps
	@[ -f $(ASAN_BUILD)/CMakeCache.txt ] || cmake -S . -B $(ASAN_BUILD) $(SANITIZER_CMAKE) -DRATBODY_SANITIZE=address
	cmake --build $(ASAN_BUILD) -j$(JOBS) --target ratbody_cli $(ASAN_TESTS)
	tests/sanitizers/run_tests.sh address $(ASAN_BUILD) $(JOBS) $(ASAN_TESTS)

test-tsan: deps
	@[ -f $(TSAN_BUILD)/CMakeCache.txt ] || cmake -S . -B $(TSAN_BUILD) $(SANITIZER_CMAKE) -DRATBODY_SANITIZE=thread
	cmake --build $(TSAN_BUILD) -j$(JOBS) --target $(TSAN_TESTS)
	tests/sanitizers/run_tests.sh thread $(TSAN_BUILD) $(JOBS) $(TSAN_TESTS)

# ---- fuzzing the readers (docs/reliability.md, "Fuzzing") ---------------------------------------------
# Only `make fuzz` needs these: clang and libFuzzer. tests/fuzz/ is a project of its own (only the readers'
# sources, with ASan + UBSan); tests/fuzz/run.sh runs each target FUZZ_SECONDS seconds (`make fuzz FUZZ_SECONDS=N`).
FUZZ_PACKAGES := clang-14 libclang-rt-14-dev
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60

fuzz: deps
	@$(MAKE) --no-print-directory deps PACKAGES="$(FUZZ_PACKAGES)"
	@[ -f $(FUZZ_BUILD)/CMakeCache.txt ] || CC=clang-14 CXX=clang++-14 cmake -S tests/fuzz -B $(FUZZ_BUILD)
	cmake --build $(FUZZ_BUILD) -j$(JOBS)
	tests/fuzz/run.sh $(FUZZ_BUILD) $(FUZZ_SECONDS)
