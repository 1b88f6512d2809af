# The two commands of README.md, and a few conveniences. Every target first
# runs the dependency installer, which does nothing when all is present.
BUILD_DIR ?= build
TSAN_BUILD_DIR ?= build-tsan
RELEASE_BUILD_DIR ?= build-release
FUZZ_BUILD_DIR ?= build-fuzz
# Seconds each fuzz harness runs: `make fuzz` for a real run, CI a short one.
FUZZ_SECONDS ?= 600
CI_FUZZ_SECONDS ?= 10
# Empty: every harness; else some of them by name (tests/fuzz/README.md).
FUZZ_HARNESSES ?=
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
# The Debian layout, as a package build configures it (cmake/LsreInstallLayout.cmake):
# `cmake --install` and `cpack -G DEB` in build/ put lsred in /usr/sbin, its
# configuration in /etc/lsre. A bare cmake configure installs under its prefix.
INSTALL_LAYOUT = -DCMAKE_INSTALL_PREFIX=/usr -DCMAKE_INSTALL_SYSCONFDIR=/etc -DCMAKE_INSTALL_LOCALSTATEDIR=/var

.PHONY: all deps configure build test test-tsan build-release fuzz run bench format clean

all: build

deps:
	@bash tools/install-dependencies.sh

configure: deps
	cmake -S . -B $(BUILD_DIR) -G Ninja $(INSTALL_LAYOUT) $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD_DIR) -j $(JOBS)

# Everything: the full build and all tests, then the rt tests again under
# ThreadSanitizer (the hand-over structures must be race-free, not just pass),
# then the libraries a package build once broke, built as Release.
test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j $(JOBS)
	$(MAKE) --no-print-directory test-tsan
	$(MAKE) --no-print-directory build-release
	$(MAKE) --no-print-directory fuzz FUZZ_SECONDS=$(CI_FUZZ_SECONDS)

test-tsan: deps
	cmake -S . -B $(TSAN_BUILD_DIR) -G Ninja -DLSRE_SANITIZE=thread -DLSRE_WITH_TORCH=OFF -DLSRE_WITH_CUDA=OFF
	cmake --build $(TSAN_BUILD_DIR) -j $(JOBS) --target rt_tests frame_history_tests
	ctest --test-dir $(TSAN_BUILD_DIR) --output-on-failure -j $(JOBS) -L rt

# A package build uses -DCMAKE_BUILD_TYPE=Release (-O3), where GCC 12 warns
# (as errors here) about things -O2 does not see. Every build type builds the
# whole tree; CI builds these three, the ones that once failed at -O3.
build-release: deps
	cmake -S . -B $(RELEASE_BUILD_DIR) -G Ninja -DCMAKE_BUILD_TYPE=Release -DLSRE_WITH_CUDA=OFF
	cmake --build $(RELEASE_BUILD_DIR) -j $(JOBS) --target lsre_rt lsre_daemon_core lsre_train

# The readers of what others write under libFuzzer (tests/fuzz/README.md):
# every input ever found replayed from tests/fuzz/regressions/, then each
# harness fuzzed for FUZZ_SECONDS from the project's own files.
fuzz: deps
	CXX=clang++-14 cmake -S tests/fuzz -B $(FUZZ_BUILD_DIR) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
	cmake --build $(FUZZ_BUILD_DIR) -j $(JOBS)
	sh tests/fuzz/run-fuzzers.sh $(FUZZ_BUILD_DIR) $(FUZZ_SECONDS) $(FUZZ_HARNESSES)

# The main job: lsred with the committed reference model on a simulated drive
# (a school bus stopped ahead, unsafe from 4.5 s to 6.4 s), replayed in real
# time and stopped with SIGINT once the clip is over; halfway, `lsre monitor`
# prints the DDS report it receives. (`lsre monitor` without --once in another
# terminal is the live view.)
run: build
	$(BUILD_DIR)/tools/lsre sim --scenario school_bus --seed 4 --out $(BUILD_DIR)/demo --force > /dev/null
	timeout --signal=INT 13 $(BUILD_DIR)/daemon/lsred --config config/demo.toml \
	  --replay $(BUILD_DIR)/demo/school_bus_indist_0000 & pid=$$!; \
	  sleep 4; $(BUILD_DIR)/tools/lsre monitor --cyclonedds-config file://$(CURDIR)/config/cyclonedds.xml --once; \
	  wait $$pid; status=$$?; test $$status -eq 0 || test $$status -eq 124

bench: build
	cmake --build $(BUILD_DIR) --target bench

format:
	git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	rm -rf $(BUILD_DIR) $(TSAN_BUILD_DIR) $(RELEASE_BUILD_DIR) $(FUZZ_BUILD_DIR)
