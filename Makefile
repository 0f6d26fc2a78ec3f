# anim-bake: one non-recursive Makefile, out-of-tree build.
#   make                 build build/anim-bake
#   make check           every test; ends with "N passed, N failed, N skipped"
#   make SAN=1 check     the same under ASan + UBSan (in build-san/)
#   make demo            the main job on the embedded default
#   make bench           benchmarks (print figures, never fail on time)
#   make fuzz            libFuzzer targets (clang); make fuzz-smoke runs each 30 s
#   make install PREFIX=/usr/local DESTDIR=

PREFIX ?= /usr/local
DESTDIR ?=
SAN ?= 0
FUZZ ?= 0
ifeq ($(FUZZ),1)
# libFuzzer builds: clang with the fuzzer instrumentation on every object.
BUILD ?= build-fuzz
override CC := clang-14
override CXX := clang++-14
SANFLAGS = -fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined -fno-omit-frame-pointer
else ifeq ($(SAN),1)
BUILD ?= build-san
SANFLAGS = -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer
else
BUILD ?= build
SANFLAGS =
endif

CC ?= cc
CXX ?= c++
PKG_CONFIG ?= pkg-config
OPT ?= -O2

# Third-party headers come in as -isystem so -Werror applies to our code only.
isystem = $(patsubst -I%,-isystem %,$(1))
PKG_CFLAGS := $(call isystem,$(shell $(PKG_CONFIG) --cflags assimp pugixml bullet cglm osmesa)) \
              -isystem /usr/include/OpenEXR -isystem /usr/include/stb
PKG_LIBS := $(shell $(PKG_CONFIG) --libs assimp pugixml bullet osmesa) -lOpenEXRCore-3_1

WARN = -Wall -Wextra -Wpedantic -Wshadow -Werror
CPPFLAGS += -I. -D_POSIX_C_SOURCE=200809L -DAB_VERSION='"$(VERSION)"'
CFLAGS += -std=c11 $(OPT) -g $(WARN) -Wstrict-prototypes $(SANFLAGS) $(PKG_CFLAGS) -MMD -MP
CXXFLAGS += -std=c++17 $(OPT) -g $(WARN) $(SANFLAGS) $(PKG_CFLAGS) -MMD -MP
LDFLAGS += $(SANFLAGS)
LDLIBS += $(PKG_LIBS) -lm -lpthread

VERSION := $(shell cat VERSION 2>/dev/null || echo 0.0.0)

LIB_C   := $(wildcard core/*.c config/*.c render/*.c)
LIB_CC  := $(wildcard core/*.cc config/*.cc)
CMD_C   := $(wildcard cmd/*.c)
EMBED   := $(sort $(shell find config/default -type f 2>/dev/null) $(wildcard render/shaders/*.glsl))
LIB_OBJ := $(LIB_C:%.c=$(BUILD)/%.o) $(LIB_CC:%.cc=$(BUILD)/%.o) $(BUILD)/gen/embedded.o
CMD_OBJ := $(CMD_C:%.c=$(BUILD)/%.o)
LIB     := $(BUILD)/libanimbake.a
BIN     := $(BUILD)/anim-bake

UNIT_SRC  := $(wildcard tests/unit/test_*.c)
UNIT_BIN  := $(UNIT_SRC:tests/unit/%.c=$(BUILD)/tests/%)
BENCH_SRC := $(wildcard tests/bench/bench_*.c)
BENCH_BIN := $(BENCH_SRC:tests/bench/%.c=$(BUILD)/bench/%)
FUZZ_SRC  := $(wildcard tests/fuzz/fuzz_*.c)
FUZZ_BIN  := $(FUZZ_SRC:tests/fuzz/%.c=$(BUILD)/fuzz/%)

.PHONY: fuzz-bins
.PHONY: all everything check demo demo-run bench install clean fuzz fuzz-smoke golden-update crosscheck lint
all: $(BIN)
# Every binary (tool, unit tests, benchmarks): CI builds this with clang too
# (make CC=clang-14 CXX=clang++-14 BUILD=build-clang everything).
everything: $(BIN) $(UNIT_BIN) $(BENCH_BIN)

$(BUILD)/%.o: %.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@

$(BUILD)/%.o: %.cc
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS) $(CXXFLAGS) -c $< -o $@

# Files the binary carries (default character, scene, shaders) become one C
# file of byte arrays, written by a tiny host tool.
$(BUILD)/gen/embed: scripts/embed.c
	@mkdir -p $(@D)
	$(CC) -std=c11 -O1 $< -o $@
$(BUILD)/gen/embedded.c: $(BUILD)/gen/embed $(EMBED)
	$(BUILD)/gen/embed $@ $(EMBED)
$(BUILD)/gen/embedded.o: $(BUILD)/gen/embedded.c
	$(CC) -std=c11 -O0 $(SANFLAGS) -c $< -o $@

# stb's implementations (render/stb.c) compute NULL + 0 and copy 0 bytes to
# NULL on some PNGs, touching no memory; the sanitizer builds drop only those
# two checks there.
ifneq ($(SANFLAGS),)
$(BUILD)/render/stb.o: CFLAGS += -fno-sanitize=pointer-overflow,nonnull-attribute
endif

$(LIB): $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(BIN): $(CMD_OBJ) $(LIB)
	$(CXX) $(LDFLAGS) $(CMD_OBJ) $(LIB) $(LDLIBS) -o $@

$(BUILD)/tests/%: tests/unit/%.c $(LIB) tests/unit/unit.h
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@.o.tmp && \
	$(CXX) $(LDFLAGS) $@.o.tmp $(LIB) $(LDLIBS) -lcmocka -o $@ && rm -f $@.o.tmp

# The regression replay compiles the fuzz targets in.
$(BUILD)/tests/test_regress: $(wildcard tests/fuzz/*.c tests/fuzz/*.h)

$(BUILD)/bench/%: tests/bench/%.c $(LIB)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@.o && $(CXX) $(LDFLAGS) $@.o $(LIB) $(LDLIBS) -o $@

$(BUILD)/fuzz/%: tests/fuzz/%.c $(LIB)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@.o && \
	$(CXX) $(LDFLAGS) -fsanitize=fuzzer $@.o $(LIB) $(LDLIBS) -o $@

# Fuzzers: `make fuzz` builds them in build-fuzz/, `make fuzz-smoke` runs each
# for FUZZ_SECONDS (default 30) after replaying its regression files;
# scripts/fuzz.sh runs long campaigns.
FUZZ_SECONDS ?= 30
fuzz:
	@$(MAKE) --no-print-directory FUZZ=1 fuzz-bins
fuzz-bins: $(FUZZ_BIN)
fuzz-smoke: fuzz
	@sh scripts/fuzz.sh --smoke $(FUZZ_SECONDS)

check: $(BIN) $(UNIT_BIN)
	@BUILD=$(BUILD) SAN=$(SAN) sh tests/run.sh

# The quick start: install what is missing, then build and run the main job.
demo:
	@sh scripts/deps.sh
	@$(MAKE) --no-print-directory demo-run
demo-run: $(BIN)
	@sh scripts/demo.sh $(BUILD)

bench: $(BIN) $(BENCH_BIN)
	@BUILD=$(BUILD) sh scripts/bench.sh

# Man pages, then cppcheck and clang-tidy on core/ (justified findings in scripts/lint.supp).
lint:
	@sh scripts/lint.sh

crosscheck: $(BIN)
	@BUILD=$(BUILD) sh scripts/crosscheck.sh

# Re-renders testdata/golden/*.png (never run by CI; look at them before committing).
golden-update: $(BIN)
	@BUILD=$(BUILD) sh scripts/golden-update.sh

install: $(BIN)
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/man/man1 $(DESTDIR)$(PREFIX)/share/man/man5
	install -m 755 $(BIN) $(DESTDIR)$(PREFIX)/bin/anim-bake
	install -m 644 man/*.1 $(DESTDIR)$(PREFIX)/share/man/man1/
	for f in man/*.5; do [ -e "$$f" ] && install -m 644 $$f $(DESTDIR)$(PREFIX)/share/man/man5/ || true; done

clean:
	rm -rf build build-san build-fuzz build-clang

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
