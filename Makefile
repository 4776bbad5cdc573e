# Two commands on a fresh Debian 12 machine, at the repo root:
#   make demo   install what is missing, build, render the default scene into out/
#   make test   install what is missing, build, run every test through ctest
# Both leave the command line at build/bin/obscura.

BUILD    ?= build
JOBS     ?= $(shell nproc)
DEMO     ?= builtin:colonnade
PACKAGES := cmake ninja-build g++ pkg-config libembree-dev libtbb-dev libopenimageio-dev openimageio-tools \
            libtinygltf-dev libtinyobjloader-dev nlohmann-json3-dev libglm-dev libgtest-dev libbenchmark-dev zlib1g-dev libxxhash-dev
SUDO     := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: deps configure build demo test golden asan fuzz bench clean

# Installs only the Debian packages that are missing (dpkg-query), so a ready machine does nothing.
deps:
	@missing=$$(for p in $(PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing: $$missing"; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $$missing; \
	fi

configure: deps
	@[ -f $(BUILD)/build.ninja ] || cmake --preset release

build: configure
	cmake --build $(BUILD) -j$(JOBS)

demo: build
	$(BUILD)/bin/obscura render $(DEMO) --ao gtao --buffers --inspect --out out

test: build
	ctest --test-dir $(BUILD) --output-on-failure -j$(JOBS)

# Rewrites tests/golden/frames.txt (the golden hashes test_golden checks) from this build: after a
# change meant to move output bits; the commit must say why. Needs ../shared (every frame).
golden: configure
	cmake --build $(BUILD) -j$(JOBS) --target golden_generate
	$(BUILD)/bin/golden_generate tests/golden/frames.txt

# The whole suite under AddressSanitizer + UndefinedBehaviorSanitizer.
asan: deps
	@[ -f build-asan/build.ninja ] || cmake --preset asan
	cmake --build build-asan -j$(JOBS)
	ctest --test-dir build-asan --output-on-failure -j$(JOBS)

# libFuzzer on the scene loader (clang, ASan + UBSan) in build-fuzz, for FUZZ_SECONDS; the seed
# corpus is copied from ../shared/scenes at run time. Prints the executions; fails on any finding.
FUZZ_SECONDS ?= 60
FUZZ_PACKAGES := clang libclang-rt-14-dev
fuzz: deps
	@missing=$$(for p in $(FUZZ_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $$missing; fi
	@[ -f build-fuzz/build.ninja ] || CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DOBSCURA_FUZZ=ON -DOBSCURA_BUILD_TESTS=OFF -DOBSCURA_BUILD_BENCH=OFF
	cmake --build build-fuzz --target fuzz_scene_loader -j$(JOBS)
	tests/fuzz/run.sh build-fuzz $(FUZZ_SECONDS)

bench: build
	$(BUILD)/bin/obscura_bench --benchmark_counters_tabular=true

clean:
	rm -rf $(BUILD) build-asan build-debug build-fuzz out
