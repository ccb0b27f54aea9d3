# gaitd build.  `make run` and `make test` are the whole quick start; each
# first installs what it is missing (scripts/deps.sh: `make run` only what
# building and running need, `make test` the test tools too, `make bench`
# what the benchmarks use).
#
# Out-of-tree builds: BUILD (objects, tests) and BIN (the daemon) may be set,
# e.g. `make BUILD=/tmp/b BIN=/tmp/b/bin check`; SAN=1 adds ASan+UBSan.

BUILD ?= build
BIN   ?= bin
SAN   ?= 0
CC    ?= gcc

PKG_MODULES := libmicrohttpd jansson sqlite3 zlib
SUNDIALS_LIBS := -lsundials_cvode -lsundials_nvecserial -lsundials_sunmatrixdense \
                 -lsundials_sunlinsoldense -lsundials_sunnonlinsolfixedpoint

PKG_CFLAGS := $(shell pkg-config --cflags $(PKG_MODULES) 2>/dev/null)
PKG_LIBS   := $(shell pkg-config --libs $(PKG_MODULES) 2>/dev/null)
TEST_LIBS  := $(shell pkg-config --libs cmocka libcurl 2>/dev/null)

WARN    := -Wall -Wextra -Werror -Wno-unused-parameter
CFLAGS  ?= -O2 -g
CFLAGS  += -std=gnu11 -pthread $(WARN) -Icore -Iapi -Iserver -Itests/support -Ithird_party $(PKG_CFLAGS) -MMD -MP
LDLIBS  := $(PKG_LIBS) $(SUNDIALS_LIBS) -lnlopt -lm -pthread
ifeq ($(SAN),1)
CFLAGS  += -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
LDFLAGS += -fsanitize=address,undefined
endif
# SAN=fuzz: the libFuzzer build (clang), see "Fuzzing" below.
ifeq ($(SAN),fuzz)
CFLAGS  += -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer \
           -fno-sanitize-recover=undefined
endif

CORE_SRC    := $(wildcard core/*.c)
# Vendored code (third_party/, each with its licence) is built into the library that uses it.
API_SRC     := $(wildcard api/*.c)
SERVER_SRC  := $(filter-out server/main.c,$(wildcard server/*.c))
SUPPORT_SRC := $(wildcard tests/support/*.c)
TEST_SRC    := $(wildcard tests/test_*.c)
# Tests that are scripts (run once, by the plain build: they check files, not code).
SCRIPT_TESTS := $(wildcard tests/test_*.sh tests/test_*.py)
BENCH_SRC   := $(wildcard tests/bench/bench_*.c)

obj = $(patsubst %.c,$(BUILD)/obj/%.o,$(1))
CORE_LIB    := $(BUILD)/libgaitd_core.a
API_LIB     := $(BUILD)/libgaitd_api.a
SERVER_LIB  := $(BUILD)/libgaitd_server.a
SUPPORT_LIB := $(BUILD)/libgaitd_testsupport.a
GAITD       := $(BIN)/gaitd
TESTS       := $(patsubst tests/%.c,$(BUILD)/tests/%,$(TEST_SRC))
BENCHES     := $(patsubst tests/bench/%.c,$(BUILD)/bench/%,$(BENCH_SRC))
# The browser test (headless Chromium) runs once, against the plain build.
ifeq ($(SAN),1)
TESTS := $(filter-out $(BUILD)/tests/test_dashboard_browser,$(TESTS))
endif

.PHONY: all deps deps-run deps-test deps-bench run test check check-san bench bench-run clean fuzz fuzz-build fuzz-replay
# Keep intermediate objects (test and bench .o files) so rebuilds stay incremental.
.SECONDARY:
all: $(GAITD)

deps: deps-test
deps-run deps-test deps-bench:
	@sh scripts/deps.sh $(patsubst deps-%,%,$@)

$(BUILD)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -c $< -o $@

$(CORE_LIB): $(call obj,$(CORE_SRC))
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^
$(API_LIB): $(call obj,$(API_SRC))
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^
# openapi.yaml is embedded in the daemon (GET /openapi.yaml works from any
# directory); od and sed are in coreutils/sed, so no extra package is needed.
OPENAPI_C := $(BUILD)/gen/openapi_yaml.c
OPENAPI_O := $(BUILD)/obj/gen/openapi_yaml.o
$(OPENAPI_C): openapi.yaml
	@mkdir -p $(dir $@)
	@{ echo '/* generated from openapi.yaml by the Makefile; do not edit */'; \
	  echo 'extern const unsigned char srv_openapi_yaml[];'; \
	  echo 'extern const unsigned long srv_openapi_yaml_len;'; \
	  echo 'const unsigned char srv_openapi_yaml[] = {'; \
	  od -An -v -tx1 openapi.yaml | sed 's/\([0-9a-f][0-9a-f]\)/0x\1,/g'; \
	  echo '0x00 };'; \
	  echo "const unsigned long srv_openapi_yaml_len = $$(wc -c < openapi.yaml);"; } > $@.tmp && mv $@.tmp $@
$(OPENAPI_O): $(OPENAPI_C)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -c $< -o $@

# The dashboard and the API docs (every file under server/dashboard/ and
# server/docs/) are embedded by scripts/embed_assets.sh: .incbin of each file
# and of its `gzip -n` copy in one assembler file, plus a small C table, so
# the multi-megabyte bundles are never turned into C source.  The list file
# changes only when files are added or removed, which regenerates the table.
STATIC_FILES := $(shell find server/dashboard server/docs -type f 2>/dev/null | LC_ALL=C sort)
STATIC_GEN   := $(BUILD)/gen/static
STATIC_LIST  := $(STATIC_GEN)/files.txt
STATIC_O     := $(BUILD)/obj/gen/static_assets.o $(BUILD)/obj/gen/static_table.o
.PHONY: static-list
$(STATIC_LIST): static-list
	@mkdir -p $(dir $@)
	@echo '$(STATIC_FILES)' | cmp -s - $@ || echo '$(STATIC_FILES)' > $@
$(STATIC_GEN)/static_assets.S $(STATIC_GEN)/static_table.c &: $(STATIC_FILES) $(STATIC_LIST) scripts/embed_assets.sh
	sh scripts/embed_assets.sh $(STATIC_GEN) $(STATIC_FILES)
$(BUILD)/obj/gen/static_assets.o: $(STATIC_GEN)/static_assets.S
	@mkdir -p $(dir $@)
	$(CC) -c $< -o $@
$(BUILD)/obj/gen/static_table.o: $(STATIC_GEN)/static_table.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -c $< -o $@

$(SERVER_LIB): $(call obj,$(SERVER_SRC)) $(OPENAPI_O) $(STATIC_O)
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^
$(SUPPORT_LIB): $(call obj,$(SUPPORT_SRC))
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^

LIBS_ALL := $(SERVER_LIB) $(API_LIB) $(CORE_LIB)

$(GAITD): $(call obj,server/main.c) $(LIBS_ALL)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS)

$(BUILD)/tests/%: $(call obj,tests/%.c) $(SUPPORT_LIB) $(LIBS_ALL)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS) $(TEST_LIBS)

$(BUILD)/bench/%: $(call obj,tests/bench/%.c) $(SUPPORT_LIB) $(LIBS_ALL)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS) $(TEST_LIBS)

# Build, then start the daemon in the foreground (cache under ./var/).  The
# shell execs gaitd, so the daemon is make's own child: a SIGTERM sent to
# `make run` is passed on to it (GNU make forwards SIGTERM to its children),
# Ctrl-C reaches it directly, and nothing is left running re-parented.
run: deps-run
	@$(MAKE) --no-print-directory all
	@mkdir -p var
	@echo "gaitd: GAITD_CACHE=$${GAITD_CACHE:-var/gaitd-cache.sqlite} exec $(GAITD)"
	@GAITD_CACHE=$${GAITD_CACHE:-var/gaitd-cache.sqlite} exec $(GAITD)

# Every test, once normally and once under AddressSanitizer + UBSan; the last
# line is the combined tally of both builds, "N passed, N failed", and the
# exit status is non-zero if any test failed or a build did not compile.
test: deps-test
	@rm -f $(BUILD)/tally build-san/tally $(FUZZ_BUILD)/tally
	@$(MAKE) --no-print-directory TALLY=no check; \
	 $(MAKE) --no-print-directory TALLY=no check-san; \
	 $(MAKE) --no-print-directory fuzz-replay; \
	 sh tests/run.sh --tally $(BUILD)/tally build-san/tally $(FUZZ_BUILD)/tally

# The npm test tools pinned by tests/tools/package-lock.json (the OpenAPI
# linter of tests/test_openapi_lint.sh), for `make check` too; scripts/deps.sh
# test writes the same stamp.
TOOLS_STAMP := tests/tools/node_modules/.package-lock.json.installed
$(TOOLS_STAMP): tests/tools/package-lock.json
	cd tests/tools && npm ci --no-audit --no-fund --loglevel=error
	cp tests/tools/package-lock.json $@

# Plain build only (the fast check); ends with its own tally line.
check: $(GAITD) $(TESTS) $(if $(filter 1,$(SAN)),,$(TOOLS_STAMP))
	@sh tests/run.sh $(BUILD) $(GAITD) $(if $(filter 1,$(SAN)),sanitized,plain) \
	   $(TESTS) $(if $(filter 1,$(SAN)),,$(SCRIPT_TESTS)); \
	 $(if $(filter no,$(TALLY)),,sh tests/run.sh --tally $(BUILD)/tally)

check-san:
	@$(MAKE) --no-print-directory BUILD=build-san BIN=build-san/bin SAN=1 check

# The HTTP benchmark's reference: a minimal libmicrohttpd server answering a
# constant JSON body (not a bench_*.c, so it is not run as a benchmark itself).
CEILING := $(BUILD)/ceiling/ceiling
$(CEILING): tests/bench/ceiling/ceiling.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -o $@ $< $(LDFLAGS) $(PKG_LIBS) -pthread

# deps first, then a fresh make (pkg-config flags are read after the install).
bench: deps-bench
	@$(MAKE) --no-print-directory bench-run
bench-run: $(GAITD) $(BENCHES) $(CEILING)
	@sh tests/bench/run.sh $(BUILD) $(GAITD) $(BENCHES)

# ---- Fuzzing: tests/fuzz/fuzz_api.c under libFuzzer + ASan + UBSan ----
# `make test` replays the committed corpus once (fuzz-replay: every file run
# once, no exploration); `make fuzz FUZZ_SECONDS=600` explores, new inputs
# going to build-fuzz/corpus and crashes/slow inputs to build-fuzz/ (copy
# the ones worth keeping into tests/fuzz/corpus).
FUZZ_BUILD   := build-fuzz
FUZZER       := $(FUZZ_BUILD)/fuzz/fuzz_api
FUZZ_CORPUS  := tests/fuzz/corpus
FUZZ_DICT    := tests/fuzz/api.dict
FUZZ_SECONDS ?= 60
$(BUILD)/fuzz/fuzz_api: $(call obj,tests/fuzz/fuzz_api.c server/cache_key.c server/sha256.c) $(API_LIB) $(CORE_LIB)
	@mkdir -p $(dir $@)
	$(CC) -fsanitize=fuzzer,address,undefined -o $@ $^ $(LDLIBS)
fuzz-build:
	@$(MAKE) --no-print-directory BUILD=$(FUZZ_BUILD) BIN=$(FUZZ_BUILD)/bin CC=clang SAN=fuzz $(FUZZER)
fuzz-replay: fuzz-build
	@FUZZER=$(FUZZER) FUZZ_CORPUS=$(FUZZ_CORPUS) sh tests/run.sh $(FUZZ_BUILD) $(GAITD) fuzz tests/fuzz/replay.sh
fuzz: deps-test
	@$(MAKE) --no-print-directory fuzz-build
	@mkdir -p $(FUZZ_BUILD)/corpus
	ASAN_OPTIONS=detect_leaks=1 $(FUZZER) -dict=$(FUZZ_DICT) -max_total_time=$(FUZZ_SECONDS) \
	  -timeout=30 -report_slow_units=1 -rss_limit_mb=4096 -artifact_prefix=$(FUZZ_BUILD)/ \
	  $(FUZZ_BUILD)/corpus $(FUZZ_CORPUS)

clean:
	rm -rf build build-san build-fuzz bin

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
