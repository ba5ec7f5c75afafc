# luxpaint build. One tree of sources, three builds side by side:
#   build/host  native, -O2        build/asan  native, ASan+UBSan        build/arm  aarch64 (runtime only)
# Sources are found by wildcard, so a new module is a new .c file and nothing else:
#   core/ hal/ config/  -> the runtime library (every program and test links it)
#   render/             -> OSMesa + libpng (luxpaint and tests/test_render*.c)
#   bake/               -> Embree + assimp, host only (luxbake and tests/test_bake*.c)
#   cli/luxpaint.c cli/lp_*.c -> luxpaint;  cli/luxbake.c cli/lb_*.c -> luxbake
#   tests/test_*.c      -> one test binary each;  tests/it_*.sh -> integration scripts

VERSION := 0.1.0
MODE ?= host
B := build/$(MODE)

ifeq ($(MODE),arm)
  CC := aarch64-linux-gnu-gcc
  OPT := -O2 -g
  DEPSET := arm
else ifeq ($(MODE),asan)
  CC := gcc
  OPT := -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all
  DEPSET := host
else
  CC := gcc
  OPT := -O2 -g
  DEPSET := host
endif

# OLA (hal/ola.cc, C++ behind a C interface) is linked into luxpaint only. Its arm64 -dev
# package cannot sit beside the amd64 ola, so MODE=arm takes it from build/sysroot-arm.
ifeq ($(MODE),arm)
  CXX := aarch64-linux-gnu-g++
  ARM_SYSROOT := build/sysroot-arm
  OLA_SYSROOT_PKGS := libola-dev libola1 libprotobuf-dev libprotobuf32
  OLA_STAMP := $(ARM_SYSROOT)/.stamps/libprotobuf32
  OLA_CPPFLAGS := -isystem $(ARM_SYSROOT)/usr/include
  OLA_LIBDIR := $(ARM_SYSROOT)/usr/lib/aarch64-linux-gnu
  OLA_LIBS := -L$(OLA_LIBDIR) -Wl,-rpath-link,$(OLA_LIBDIR) -lola -lolacommon -lprotobuf
else
  CXX := g++
  OLA_STAMP :=
  OLA_CPPFLAGS :=
  OLA_LIBS := -lola -lolacommon -lprotobuf
endif
CXXFLAGS = -std=c++11 -Wall -Wextra -Wshadow -Wconversion -Werror $(OPT) -pthread

WARN := -std=c11 -Wall -Wextra -Wshadow -Wconversion -Werror
CPPFLAGS := -D_POSIX_C_SOURCE=200809L -DLUX_VERSION='"$(VERSION)"' -I. -I/usr/include/modbus
CFLAGS := $(WARN) $(OPT) -pthread
LDFLAGS := $(filter -fsanitize=%,$(OPT)) -pthread

RT_LIBS := -lmodbus -linih -lzstd -lz -lm
RENDER_LIBS := -lOSMesa -lpng
SERVE_LIBS := -lwebsockets -ljpeg  # luxpaint serve (cli/lp_serve*.c): HTTP/WebSocket, JPEG
ifeq ($(MODE),arm)
  # libwebsockets-dev:arm64 cannot sit beside the amd64 one (lws_config.h differs): its
  # headers and link library come from build/sysroot-arm (tools/arm_sysroot.sh)
  ARM_SYSROOT := build/sysroot-arm
  CPPFLAGS_SERVE := -I$(ARM_SYSROOT)/usr/include
  # the sysroot's libwebsockets.so points at a .so.17 that lives outside it (from
  # libwebsockets17:arm64), so link that by name rather than the static archive beside it
  # (libjpeg62-turbo-dev:arm64 is multi-arch: it sits beside the amd64 one, no sysroot)
  SERVE_LIBS := -l:libwebsockets.so.17 -ljpeg -Wl,-rpath-link,/usr/lib/aarch64-linux-gnu
endif
BAKE_LIBS := -lembree3 -lassimp

RT_SRC := $(wildcard core/*.c hal/*.c config/*.c)
RENDER_SRC := $(wildcard render/*.c)
BAKE_SRC := $(wildcard bake/*.c)
LP_SRC := cli/luxpaint.c $(wildcard cli/lp_*.c)
LB_SRC := cli/luxbake.c $(wildcard cli/lb_*.c)
TEST_SRC := $(wildcard tests/test_*.c)
ifeq ($(MODE),arm)
  TEST_SRC := $(filter-out tests/test_bake%,$(TEST_SRC))
endif

obj = $(patsubst %.c,$(B)/obj/%.o,$(1))
RT_OBJ := $(call obj,$(RT_SRC))
OLA_OBJ := $(patsubst %.cc,$(B)/obj/%.o,$(wildcard hal/*.cc))
RENDER_OBJ := $(call obj,$(RENDER_SRC))
BAKE_OBJ := $(call obj,$(BAKE_SRC))
# venue.ini -> bake (cli/lb_venue.c): luxbake's glue over config/ and bake/, which the bake
# tests and benchmarks call too (bake/ itself never includes config/: tests/it_deps.sh)
BAKE_GLUE := $(call obj,cli/lb_venue.c)
TESTS := $(patsubst tests/%.c,$(B)/tests/%,$(TEST_SRC))

BENCH_SRC := $(wildcard bench/bench_*.c)
BENCH_PROGS := $(patsubst bench/%.c,$(B)/bench/%,$(BENCH_SRC))

PROGS := $(B)/bin/luxpaint
ifneq ($(MODE),arm)
  PROGS += $(B)/bin/luxbake
endif

.SECONDARY:
.PHONY: bench-progs all deps test test-host test-asan test-arm check demo bench clean help
all: $(PROGS)

# Installs missing Debian packages; a no-op (a few dpkg queries) when all are present.
deps:
	@tools/deps.sh $(DEPSET)

$(B)/obj/%.o: %.c | deps
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) -MMD -MP -c $< -o $@

$(B)/obj/%.o: %.cc | deps $(OLA_STAMP)
	@mkdir -p $(dir $@)
	$(CXX) $(CPPFLAGS) $(OLA_CPPFLAGS) $(CXXFLAGS) -MMD -MP -c $< -o $@

ifeq ($(MODE),arm)
$(OLA_STAMP):
	tools/arm_sysroot.sh $(OLA_SYSROOT_PKGS)
endif

# serve: the page is built into the binary (.incbin), and the arm build reads the
# libwebsockets headers from the sysroot
$(B)/obj/cli/lp_serve_page.o: cli/serve_page.html
$(call obj,$(wildcard cli/lp_serve*.c)): CPPFLAGS += $(CPPFLAGS_SERVE)
ifeq ($(MODE),arm)
$(call obj,$(wildcard cli/lp_serve*.c)): $(ARM_SYSROOT)/.stamps/libwebsockets-dev
$(ARM_SYSROOT)/.stamps/libwebsockets-dev:
	tools/arm_sysroot.sh libwebsockets-dev
endif

$(B)/lib/libluxrt.a: $(RT_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^

$(B)/bin/luxpaint: $(call obj,$(LP_SRC)) $(RENDER_OBJ) $(OLA_OBJ) $(B)/lib/libluxrt.a
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) -o $@ $^ $(SERVE_LIBS) $(RENDER_LIBS) $(OLA_LIBS) $(RT_LIBS)

$(B)/bin/luxbake: $(call obj,$(LB_SRC)) $(BAKE_OBJ) $(B)/lib/libluxrt.a
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) -o $@ $^ $(BAKE_LIBS) $(RT_LIBS)

# Tests: test_render* link the renderer, test_bake* the baker, the rest only the runtime.
$(B)/tests/test_render%: $(B)/obj/tests/test_render%.o $(RENDER_OBJ) $(B)/lib/libluxrt.a
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) -o $@ $^ $(RENDER_LIBS) $(RT_LIBS)

$(B)/tests/test_bake%: $(B)/obj/tests/test_bake%.o $(BAKE_GLUE) $(BAKE_OBJ) $(B)/lib/libluxrt.a
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) -o $@ $^ $(BAKE_LIBS) $(RT_LIBS)

# The shadow-map visibility test compares the renderer with the baker, and the painting
# test paints on shipped venues it bakes: they link both.
$(B)/tests/test_bake_direct $(B)/tests/test_bake_rpaint: $(B)/tests/%: $(B)/obj/tests/%.o $(RENDER_OBJ) $(BAKE_GLUE) $(BAKE_OBJ) $(B)/lib/libluxrt.a
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) -o $@ $^ $(RENDER_LIBS) $(BAKE_LIBS) $(RT_LIBS)

# The targets parser without the painter: the runtime library less core/paint.o, so a
# call from config/ into painting fails to link.
$(B)/lib/libluxrt_nopaint.a: $(filter-out $(B)/obj/core/paint.o,$(RT_OBJ))
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^

$(B)/tests/test_targets_plain: $(B)/obj/tests/test_targets_plain.o $(B)/lib/libluxrt_nopaint.a
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) -o $@ $^ $(RT_LIBS)

# Tile binning has no GL: its test links render/rnd_bin.o and the runtime alone.
$(B)/tests/test_rnd_bin: $(B)/obj/tests/test_rnd_bin.o $(B)/obj/render/rnd_bin.o $(B)/lib/libluxrt.a
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) -o $@ $^ $(RT_LIBS)

$(B)/tests/%: $(B)/obj/tests/%.o $(B)/lib/libluxrt.a
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) -o $@ $^ $(RT_LIBS)

# Benchmark programs (host only) may use every part of the code.
$(B)/bench/%: $(B)/obj/bench/%.o $(RENDER_OBJ) $(BAKE_GLUE) $(BAKE_OBJ) $(B)/lib/libluxrt.a
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) -o $@ $^ $(RENDER_LIBS) $(BAKE_LIBS) $(RT_LIBS)

-include $(shell find build/$(MODE)/obj -name '*.d' 2>/dev/null)

# The heap-call counter serve's test preloads (host build only: ASan has its own malloc).
ifeq ($(MODE),host)
SHIMS := $(B)/tests/shim_alloc.so
endif
$(B)/tests/shim_alloc.so: tests/shim_alloc.c
	@mkdir -p $(dir $@)
	$(CC) -O2 -g -fPIC -shared -Wall -Wextra -Werror -o $@ $< -ldl

# Build and run this MODE's tests (unit binaries and integration scripts).
check: $(PROGS) $(TESTS) $(SHIMS)
	@MODE=$(MODE) tests/run.sh $(B)

test-host:
	@$(MAKE) --no-print-directory MODE=host check
test-asan:
	@$(MAKE) --no-print-directory MODE=host all
	@$(MAKE) --no-print-directory MODE=asan check
test-arm:
	@$(MAKE) --no-print-directory MODE=host all
	@$(MAKE) --no-print-directory MODE=arm check

# The README's test command: native, sanitizers, then aarch64 under qemu.
test:
	@tools/deps.sh host
	@tools/deps.sh arm
	@tools/deps.sh test
	@$(MAKE) --no-print-directory test-host
	@$(MAKE) --no-print-directory test-asan
	@$(MAKE) --no-print-directory test-arm
	@echo "make test: host, asan and arm suites all passed"

# The README's main-job command: bake the sample venue and run the runtime half on it.
demo:
	@tools/deps.sh demo
	@$(MAKE) --no-print-directory MODE=host all
	@tools/demo.sh build/host

bench-progs: $(BENCH_PROGS)

bench:
	@tools/deps.sh bench
	@$(MAKE) --no-print-directory MODE=host all bench-progs
	@bench/run.sh build/host

clean:
	rm -rf build

help:
	@echo "targets: all test test-host test-asan test-arm demo bench clean"
