# Thin wrapper over CMake for the user's commands. See README.md.
BUILD ?= build
JOBS  ?= $(shell nproc)
OUT   ?= out
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release

.PHONY: all deps configure build test test-baseline test-cpu-models gate sanitize fuzz reference study bench bench-pysph docs-keys clean adapt-merger

# The studies of reports/: `make study` runs them all at report size, `make study-NAME`
# one of them. Cases run as separate make targets: `make -j2 study` uses both cores.
STUDIES := circulation energy schemes controls pv pv-ppc patch-pv resolution n-fixed-alpha n-joint n-fixed-ratio stability-map quadrature merger sph-circulation integrators-circulation alpha nonrotating av-loops xsph disorder

all: build

# Debian packages the build needs (root, or sudo when available).
deps:
	bash .ci/install-deps

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) $(CMAKE_FLAGS)

configure: $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# The whole test suite (unit, regression). Under a few minutes on 2 cores.
test: build
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

# The whole suite again with the kernels forced to the baseline target (KELVIN_SIMD; `make test`
# runs the best target this CPU has), so both arithmetic paths are tested by one binary.
BASELINE_SIMD ?= sse2
test-baseline: build
	KELVIN_SIMD=$(BASELINE_SIMD) ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

# The binary on CPU models it was not built on, under QEMU user-mode emulation (qemu-user):
# Haswell (AVX2, no AVX-512) and Nehalem (SSE4.2): the kernels chosen, the SIMD kernel tests,
# and the reference case bitwise against the same target forced here (docs/determinism.md).
# About 1 minute on a quiet machine. CI runs it after `make test-baseline`.
test-cpu-models: build
	tests/cpu_models/run.sh $(BUILD)

# Only the CI gate: second-order circulation at smoke size and every negative control caught.
gate: build
	ctest --test-dir $(BUILD) --output-on-failure -L gate

# The whole suite under AddressSanitizer and UndefinedBehaviorSanitizer in its own build folder
# (about 12 min to build on 2 cores, 1 min to run). CI runs it after `make test`.
ASAN_BUILD ?= build-asan
sanitize:
	cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DKELVIN_BUILD_BENCH=OFF \
	  "-DCMAKE_CXX_FLAGS=-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
	cmake --build $(ASAN_BUILD) -j $(JOBS)
	ctest --test-dir $(ASAN_BUILD) --output-on-failure -j $(JOBS) --timeout 900

# libFuzzer on the case-file parser (with the --set overrides) and the study-file parser,
# under ASan and UBSan, built with clang in its own folder (fuzz/CMakeLists.txt: the parsers
# instrumented, the solver library linked as it is; about 3 min to build on 2 cores). Each target runs FUZZ_RUNS inputs from a fresh copy of its seed corpus
# (fuzz/corpus/, never written to) with a fixed seed in one process, so a run is repeatable; any
# crash, sanitizer report, leak, timeout or escaped exception fails the target, and libFuzzer
# leaves the input in $(FUZZ_BUILD)/artifacts/. CI runs it after `make sanitize`.
FUZZ_BUILD ?= build-fuzz
FUZZ_RUNS  ?= 100000
# fuzz_faults: each input is two short runs of the solver (about 5 ms); fuzz_cli: each command
# line one process (about 50 ms at the small size on a quiet machine; 0.35 s measured on this
# 2-core machine at load 20). Together about 2 minutes quiet, up to 6 minutes loaded.
FUZZ_FAULT_RUNS ?= 5000
FUZZ_CLI_RUNS   ?= 1000
# Without address-space randomisation (setarch -R, when the machine allows it) libFuzzer's
# comparison tables, keyed by code and heap addresses, are the same on every run, so the same
# seed gives the same inputs and the same coverage.
FUZZ_NOASLR := $(shell setarch $$(uname -m) -R true 2>/dev/null && echo setarch $$(uname -m) -R)
FUZZ_ARGS  ?= -seed=1 -runs=$(FUZZ_RUNS) -max_len=4096 -timeout=20 -rss_limit_mb=2048 -reload=0 \
  -print_final_stats=1 -dict=fuzz/toml.dict
fuzz:
	CC=clang CXX=clang++ cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DKELVIN_FUZZ=ON \
	  -DKELVIN_BUILD_TESTS=OFF -DKELVIN_BUILD_BENCH=OFF -DKELVIN_OPENMP=OFF
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzz_config fuzz_study fuzz_faults fuzz_cli
	cmake --build $(BUILD) -j $(JOBS) --target kelvin
	rm -rf $(FUZZ_BUILD)/corpus-work $(FUZZ_BUILD)/artifacts
	mkdir -p $(FUZZ_BUILD)/corpus-work/faults $(FUZZ_BUILD)/artifacts
	cp -R fuzz/corpus/config fuzz/corpus/study $(FUZZ_BUILD)/corpus-work/
	$(FUZZ_NOASLR) $(FUZZ_BUILD)/fuzz/fuzz_config $(FUZZ_ARGS) -artifact_prefix=$(FUZZ_BUILD)/artifacts/config- $(FUZZ_BUILD)/corpus-work/config
	$(FUZZ_NOASLR) $(FUZZ_BUILD)/fuzz/fuzz_study $(FUZZ_ARGS) -artifact_prefix=$(FUZZ_BUILD)/artifacts/study- $(FUZZ_BUILD)/corpus-work/study
	$(FUZZ_NOASLR) $(FUZZ_BUILD)/fuzz/fuzz_faults -seed=1 -runs=$(FUZZ_FAULT_RUNS) -max_len=64 -timeout=20 \
	  -rss_limit_mb=2048 -reload=0 -print_final_stats=1 -artifact_prefix=$(FUZZ_BUILD)/artifacts/faults- \
	  $(FUZZ_BUILD)/corpus-work/faults
	$(FUZZ_BUILD)/fuzz/fuzz_cli $(BUILD)/kelvin $(FUZZ_CLI_RUNS) 1 $(FUZZ_BUILD)/cli-work

# The reference case of docs/method.md section 6 to T = 15 revolutions: diagnostics.csv, circulation.csv,
# loops.csv and summary.json in $(OUT)/two_vortex/.
reference: build
	$(BUILD)/kelvin run studies/two_vortex.toml --out $(OUT)/two_vortex

# Every study, then reports/README.md (every table and figure, with what made it).
# Artificial viscosity along 16 loops (studies/av-loops.toml, a case file, not a study recipe): the
# viscous run, its inviscid control, then reports/av-loops/summary.md (studies/figures/av-loops.sh).
study-av-loops: build
	$(BUILD)/kelvin run studies/av-loops.toml --out reports/av-loops/run
	$(BUILD)/kelvin run studies/av-loops.toml --set sph.viscosity_alpha=0 --set sph.viscosity_beta=0 --out reports/av-loops/inviscid
	bash studies/figures/av-loops.sh reports/av-loops

# The adapted loops of the merger study (docs/method.md section 5.2, docs/studies.md "Adapted
# loops"): the uniform case with its snapshots as pilot 0, `kelvin adapt` on it (iteration 1,
# the densities in studies/merger.toml), the adapted run as pilot 1 and `kelvin adapt` on that
# (iteration 2), each output with the pilot's loop diagnostics into reports/merger/adapt_*.txt.
# About 20 s. The study file is not rewritten: compare its variants' density lines with
# reports/merger/adapt_iteration1*.txt.
MERGER_PILOT := $(BUILD)/adapt-merger
MERGER_SETS := --set initial.q_amp=0.5 --set rings[0].M=51200 \
  --set 'rings[0].sample_M=[100, 200, 400, 800, 1600, 3200, 6400, 12800, 25600, 51200]' \
  --set 'output.revolutions=[3, 6, 15]' --set output.diagnostics_every=10 \
  --set 'output.snapshots=[3, 6, 15]' --set output.snapshot_grid=32
adapt-merger: build
	$(BUILD)/kelvin run studies/two_vortex.toml --out $(MERGER_PILOT)/pilot0 -q $(MERGER_SETS)
	$(BUILD)/kelvin adapt $(MERGER_PILOT)/pilot0 --modes 64 --floor 0.1 --curvature 1 --out reports/merger/adapt_iteration1.txt
	$(BUILD)/kelvin adapt $(MERGER_PILOT)/pilot0 --modes 64 --floor 0.1 --curvature 0 --out reports/merger/adapt_iteration1_stretch.txt
	grep -v '^#' reports/merger/adapt_iteration1.txt | sed 's/^/--set\n/' | xargs -d '\n' \
	  $(BUILD)/kelvin run studies/two_vortex.toml --out $(MERGER_PILOT)/pilot1 -q $(MERGER_SETS)
	$(BUILD)/kelvin adapt $(MERGER_PILOT)/pilot1 --modes 64 --floor 0.1 --curvature 1 --out reports/merger/adapt_iteration2.txt

# Disorder over time (studies/disorder.toml, a case file): SPH with four kernels and HPM to t = 4, then
# reports/disorder/summary.md and disorder.png (studies/figures/disorder.sh).
DISORDER_KERNELS := wendland_c2 cubic_spline gaussian gaussian_c2
study-disorder: build
	for k in $(DISORDER_KERNELS); do $(BUILD)/kelvin run studies/disorder.toml --set sph.kernel=$$k --out reports/disorder/$$k -q || exit 1; done
	$(BUILD)/kelvin run studies/disorder.toml --set method.name=hpm --set time.dt=0.01 --out reports/disorder/hpm -q
	bash studies/figures/disorder.sh reports/disorder

study: $(addprefix study-,$(STUDIES))
	$(BUILD)/kelvin report --reports reports

# The stability map: its three slices (4, 16, 64 particles per cell), then the joined table and figure.
study-stability-map: study-stability-ppc4 study-stability-ppc16 study-stability-ppc64
	bash studies/figures/stability_map.sh reports reports/stability-map

study-%: build
	$(MAKE) --no-print-directory -f studies/study.mk SPEC=studies/$*.toml OUT=reports/$* \
	  WORK=$(BUILD)/study-cases/$* KELVIN=$(BUILD)/kelvin

# Google Benchmark timing runs into reports/bench/: JSON per suite and README.md (medians,
# spread, machine load, CPU SIMD flags and the kernels' SIMD target, the targets (docs/performance.md) as
# ratios between benchmarks of the same run). About 8 minutes. The repetitions are interleaved
# at random across each suite, so that the shared host's slow and fast minutes fall on every
# benchmark alike rather than on all repetitions of one (the targets compare benchmarks with
# each other: kernels with plain loops, 128^2 with 1024^2, with tracers against without).
# `make bench BENCH_SIMD=avx2` runs the suites with KELVIN_SIMD=avx2 (the kernels' target; sse2,
# avx2, avx512) into reports/bench/avx2/. bench_threads (2 threads with a busy core: kelvin's
# policy, passive wait with the count chosen by calibration, against 1 thread; passive and
# libgomp's default with the count fixed beside it) runs each case in a fresh process, 3
# repetitions. The triad (the memory bound) allocates three arrays of 4/3 x the last-level
# cache each, 2 GiB in all on a machine that reports a 508 MiB L3. Negative control of the
# busy-core target: `make bench BENCH_ENV_EXTRA=KELVIN_ADAPTIVE_THREADS=0 BENCH_OUT=/tmp/nc` must
# report it missed.
BENCH_ARGS ?= --benchmark_repetitions=7 --benchmark_min_time=0.15 --benchmark_enable_random_interleaving=true
BENCH_THREADS_ARGS ?= --benchmark_repetitions=3 --benchmark_enable_random_interleaving=true
BENCH_SIMD ?=
BENCH_OUT ?= reports/bench$(if $(BENCH_SIMD),/$(BENCH_SIMD))
BENCH_ENV_EXTRA ?=
BENCH_ENV := $(if $(BENCH_SIMD),KELVIN_SIMD=$(BENCH_SIMD)) $(BENCH_ENV_EXTRA)
bench: build
	mkdir -p $(BENCH_OUT)
	$(BENCH_ENV) $(BUILD)/bench/bench_hpm $(BENCH_ARGS) --benchmark_out=$(BENCH_OUT)/.bench_hpm.json.tmp --benchmark_out_format=json
	mv $(BENCH_OUT)/.bench_hpm.json.tmp $(BENCH_OUT)/bench_hpm.json
	$(BENCH_ENV) OMP_NUM_THREADS=1 $(BUILD)/bench/bench_sph $(BENCH_ARGS) --benchmark_out=$(BENCH_OUT)/.bench_sph.json.tmp --benchmark_out_format=json
	mv $(BENCH_OUT)/.bench_sph.json.tmp $(BENCH_OUT)/bench_sph.json
	$(BENCH_ENV) $(BUILD)/bench/bench_threads $(BENCH_THREADS_ARGS) --benchmark_out=$(BENCH_OUT)/.bench_threads.json.tmp --benchmark_out_format=json
	mv $(BENCH_OUT)/.bench_threads.json.tmp $(BENCH_OUT)/bench_threads.json
	$(BUILD)/bench/bench_summary $(BENCH_OUT)/.README.md.tmp "$$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)" \
	  $(BENCH_OUT)/bench_hpm.json $(BENCH_OUT)/bench_sph.json $(BENCH_OUT)/bench_threads.json
	mv $(BENCH_OUT)/.README.md.tmp $(BENCH_OUT)/README.md

# Optional, not part of CI: kelvin's fixed-kernel SPH step against PySPH on the same case
# (needs Debian's python3-pysph: apt-get install -y python3-pysph). Writes reports/bench/pysph.md.
bench-pysph: build
	/usr/bin/python3 bench/pysph_compare.py --kelvin-bench $(BUILD)/bench/bench_sph --out reports/bench/pysph.md

# docs/keys.md is the output of `kelvin keys` (Config.DocumentedKeyTableIsCurrent checks it).
docs-keys: build
	$(BUILD)/kelvin keys > docs/.keys.md.tmp
	mv docs/.keys.md.tmp docs/keys.md

clean:
	rm -rf $(BUILD) $(ASAN_BUILD)
