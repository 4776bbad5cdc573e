# Two commands on a fresh Debian 12 machine, at the repo root:
#   make demo   install what is missing, build, render the default scene into out/
#   make test   install what is missing, build, run every test through ctest
# Both leave the command line at build/bin/obscura.

BUILD    ?= build
JOBS     ?= $(shell nproc)
DEMO     ?= builtin:colonnade
PACKAGES := cmake ninja-build g++ pkg-config libembree-dev libtbb-dev libopenimageio-dev openimageio-tools \
            libtinygltf-dev libtinyobjloader-dev nlohmann-json3-dev libglm-dev libgtest-dev libbenchmark-dev zlib1g-dev libxxhash-dev \
            pybind11-dev python3-dev python3-numpy python3-pytest python3-openimageio python3-matplotlib python3-notebook jupyter-nbconvert
SUDO     := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: deps configure build demo test python golden options asan clang-deps asan-clang fuzz bench clean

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

# The Python module (python/), for Debian's /usr/bin/python3; prints the line that imports it.
python: configure
	cmake --build $(BUILD) -j$(JOBS) --target obscura_python
	@echo 'PYTHONPATH=$(abspath $(BUILD))/python /usr/bin/python3 -c "import obscura; print(obscura.load_scene(\"$(DEMO)\"))"'

# Rewrites tests/golden/frames.txt (the golden hashes test_golden checks) from this build: after a
# change meant to move output bits; the commit must say why. Needs ../shared (every frame).
golden: configure
	cmake --build $(BUILD) -j$(JOBS) --target golden_generate
	$(BUILD)/bin/golden_generate tests/golden/frames.txt

# Rewrites README.md's list of render's options from the option table (apps/cli/render_options.cpp),
# after a change to an option; ctest docs.ReadmeOptionListIsTheOptionTable fails until it is run.
options: configure
	cmake --build $(BUILD) -j$(JOBS) --target obscura
	$(BUILD)/bin/obscura options --readme README.md

# The whole suite under AddressSanitizer + UndefinedBehaviorSanitizer.
asan: deps
	@[ -f build-asan/build.ninja ] || cmake --preset asan
	cmake --build build-asan -j$(JOBS)
	ctest --test-dir build-asan --output-on-failure -j$(JOBS)

# clang's sanitizers, which see floats: the asan-clang preset (build-asan-clang) builds every target
# with ASan + UBSan + float-cast-overflow + float-divide-by-zero, no recovery, assertions on, and
# the libFuzzer targets; `asan-clang` runs the whole suite there (the fuzz corpus and regressions
# included, as ctests).
CLANG_PACKAGES := clang libclang-rt-14-dev
clang-deps: deps
	@missing=$$(for p in $(CLANG_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $$missing; fi
	@[ -f build-asan-clang/build.ninja ] || cmake --preset asan-clang

asan-clang: clang-deps
	cmake --build build-asan-clang -j$(JOBS)
	UBSAN_OPTIONS=print_stacktrace=1 ctest --test-dir build-asan-clang --output-on-failure -j$(JOBS)

# libFuzzer on every target (tests/fuzz/fuzz_*.cpp) in build-asan-clang for FUZZ_SECONDS in all,
# split evenly, from a random seed it prints (FUZZ_SEED=N repeats a run), starting from the kept
# corpus and regressions. Fails on any finding. FUZZ_MERGE=--merge minimises new inputs into
# tests/fuzz/corpus (commit them to keep them).
FUZZ_SECONDS ?= 300
FUZZ_MERGE ?=
FUZZ_TARGETS := fuzz_scene_loader fuzz_obj_loader fuzz_builtin_params fuzz_args fuzz_frame
fuzz: clang-deps
	cmake --build build-asan-clang --target $(FUZZ_TARGETS) -j$(JOBS)
	UBSAN_OPTIONS=print_stacktrace=1 tests/fuzz/run.sh build-asan-clang $(FUZZ_SECONDS) $(FUZZ_MERGE)

bench: build
	$(BUILD)/bin/obscura_bench --benchmark_counters_tabular=true

clean:
	rm -rf $(BUILD) build-asan build-asan-clang build-debug build-fuzz out
