# ALF renderer. `make run` and `make test` install what is missing first.
CC       ?= cc
CFLAGS   ?= -std=c11 -O2 -g -march=x86-64-v3 -Wall -Wextra
CPPFLAGS += -D_POSIX_C_SOURCE=200809L -Ialf -Iengine -I/usr/include/stb
OMPFLAGS ?= -fopenmp
LDLIBS_CORE = -ltinyexr -lfftw3 -ljansson -lm
SDL_CFLAGS = $(shell pkg-config --cflags sdl2 SDL2_ttf 2>/dev/null)
SDL_LIBS   = $(shell pkg-config --libs sdl2 SDL2_ttf 2>/dev/null)
PREFIX   ?= /usr/local

# Debian 12 packages this project builds and runs with.
PKGS = gcc make pkg-config libcglm-dev libstb-dev libfftw3-dev libjansson-dev \
       libsdl2-dev libsdl2-ttf-dev fonts-dejavu-core gnuplot-nox xvfb xauth libtinyexr-dev

B = build
ALF_SRC  = $(wildcard alf/*.c)
ENG_SRC  = $(wildcard engine/*.c)
TEST_SRC = $(wildcard tests/test_*.c)
# alf-bench is built from its parts (demos/bench/bench.h lists them); the other programs from one demos/NAME.c each.
BENCH_SRC = $(wildcard demos/bench/*.c)
ALF_OBJ  = $(ALF_SRC:%.c=$(B)/obj/%.o)
ENG_OBJ  = $(ENG_SRC:%.c=$(B)/obj/%.o)
BENCH_OBJ = $(BENCH_SRC:%.c=$(B)/obj/%.o)
TESTS    = $(TEST_SRC:tests/%.c=$(B)/tests/%)
PROGS    = $(B)/alf-probe $(B)/alf-render $(B)/alf-view $(B)/alf-bench

.PHONY: all deps run demo test validate sanitize golden-update clean bench chart install gen-scenes faults fuzz \
        fuzz-build valgrind
# Keep objects: they are not intermediates to delete after linking.
.SECONDARY:
all: $(B)/.deps $(B)/libalf.a $(B)/libeng.a $(PROGS) $(TESTS)

deps: $(B)/.deps
$(B)/.deps: Makefile
	@missing=""; for p in $(PKGS); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing:$$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq$$missing || exit 1; \
	  else \
	    echo "Missing Debian packages. Install them with:"; \
	    echo "  sudo apt-get install -y$$missing"; exit 1; \
	  fi; \
	fi
	@mkdir -p $(B) && touch $@

$(B)/obj/%.o: %.c | $(B)/.deps
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(OMPFLAGS) -MMD -MP -c $< -o $@

$(B)/obj/demos/alf-view.o: CPPFLAGS += $(SDL_CFLAGS)

$(B)/libalf.a: $(ALF_OBJ)
	$(AR) rcs $@ $^
$(B)/libeng.a: $(ENG_OBJ)
	$(AR) rcs $@ $^

$(B)/alf-probe: $(B)/obj/demos/alf-probe.o $(B)/obj/demos/cli.o $(B)/libalf.a
	$(CC) $(CFLAGS) $(OMPFLAGS) $^ $(LDLIBS_CORE) -o $@
$(B)/alf-render: $(B)/obj/demos/alf-render.o $(B)/obj/demos/cli.o $(B)/libeng.a $(B)/libalf.a
	$(CC) $(CFLAGS) $(OMPFLAGS) $^ $(LDLIBS_CORE) -o $@
$(B)/alf-bench: $(BENCH_OBJ) $(B)/libeng.a $(B)/libalf.a
	$(CC) $(CFLAGS) $(OMPFLAGS) $^ $(LDLIBS_CORE) -o $@
$(B)/alf-view: $(B)/obj/demos/alf-view.o $(B)/obj/demos/cli.o $(B)/libeng.a $(B)/libalf.a
	$(CC) $(CFLAGS) $(OMPFLAGS) $^ $(SDL_LIBS) $(LDLIBS_CORE) -o $@

$(B)/tests/%: $(B)/obj/tests/%.o $(B)/libeng.a $(B)/libalf.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(OMPFLAGS) $^ $(LDLIBS_CORE) -o $@

# test_memory counts what the library allocates: malloc, calloc, realloc and
# free wrapped at link time (its own __wrap_ functions).
$(B)/tests/test_memory: $(B)/obj/tests/test_memory.o $(B)/libeng.a $(B)/libalf.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(OMPFLAGS) -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free $^ $(LDLIBS_CORE) -o $@

# The built-ins as scene files into build/scenes, each loaded back; the
# shipped assets/scenes/*.json are these (copy them over when a built-in changes).
gen-scenes: $(B)/gen_scenes
	@mkdir -p $(B)/scenes
	$(B)/gen_scenes $(B)/scenes
	@for f in $(B)/scenes/*.json; do cmp -s $$f assets/scenes/$${f##*/} || echo "differs from assets/scenes: $$f"; done
$(B)/gen_scenes: $(B)/obj/tests/gen_scenes.o $(B)/libeng.a $(B)/libalf.a
	$(CC) $(CFLAGS) $(OMPFLAGS) $^ $(LDLIBS_CORE) -o $@

# The fuzz harnesses (tests/fuzz/, issue 13): test_fuzz_replay links them with
# the normal compiler; `make fuzz` builds each under libFuzzer with clang.
# Helpers the demos share (anything in demos/ but the programs) link in too.
FUZZ_NAMES = scene obj viewscript render_cli probe_cli view_cli gather effect
FUZZ_OBJ   = $(patsubst %.c,$(B)/obj/%.o,tests/fuzz/fuzz_common.c $(FUZZ_NAMES:%=tests/fuzz/harness_%.c))
DEMO_SHARED_OBJ = $(patsubst %.c,$(B)/obj/%.o,$(filter-out demos/alf-%.c demos/embed.c,$(wildcard demos/*.c)))
$(B)/obj/tests/fuzz/harness_viewscript.o $(B)/obj/tests/fuzz/harness_view_cli.o: CPPFLAGS += $(SDL_CFLAGS)
$(B)/tests/test_fuzz_replay: $(B)/obj/tests/test_fuzz_replay.o $(FUZZ_OBJ) $(DEMO_SHARED_OBJ) $(B)/libeng.a $(B)/libalf.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(OMPFLAGS) $^ $(SDL_LIBS) $(LDLIBS_CORE) -o $@
$(B)/obj/tests/fuzz/libfuzzer_%.o: tests/fuzz/libfuzzer.c | $(B)/.deps
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) -DFUZZ_TARGET=fuzz_$* -c $< -o $@
$(B)/fuzz_%: $(B)/obj/tests/fuzz/libfuzzer_%.o $(B)/obj/tests/fuzz/harness_%.o $(B)/obj/tests/fuzz/fuzz_common.o \
             $(DEMO_SHARED_OBJ) $(B)/libeng.a $(B)/libalf.a
	$(CC) $(CFLAGS) $(OMPFLAGS) -fsanitize=fuzzer $^ $(SDL_LIBS) $(LDLIBS_CORE) -o $@

SCENES = young aperture box wavy lens fabric

# The gallery: every scene at 512x512 into build/gallery, one summary line each.
run: all
	@mkdir -p $(B)/gallery
	@for s in $(SCENES); do $(B)/alf-render $$s -o $(B)/gallery/$$s.png || exit 1; done
	@$(B)/alf-render young --white -o $(B)/gallery/young-white.png
	@$(B)/alf-render aperture --distance 3000 -o $(B)/gallery/aperture-far.png
	@$(B)/alf-render lens --fnumber 16 -o $(B)/gallery/lens-f16.png
	@echo "gallery written to $(B)/gallery/"

demo: run

golden-update: all
	$(B)/tests/test_render --update

validate: all
	@$(B)/tests/test_optics

test: all
	@sh tests/run.sh $(TESTS)

# Planted faults (tests/faults/plants.txt): each, in its own copy of the tree
# with the golden frames re-blessed, must make a passing check fail. Every
# plant with every test takes long: PLANT=name runs one, and
# FAULTS_ARGS=--catchers runs only each plant's expected test programs.
faults:
	@sh tests/faults/run.sh $(FAULTS_ARGS) $(PLANT)

# Speed against accuracy (issue 5): CSVs into build/bench; a full run takes several minutes (longer while
# other work shares the cores). alf-bench --quick (tests/test_bench) is the short one.
bench: $(B)/alf-bench
	$(B)/alf-bench --out $(B)/bench

# The charts (PNG) from those CSVs, with gnuplot.
chart:
	@test -s $(B)/bench/young.csv || { echo "no CSVs in $(B)/bench: run 'make bench' first"; exit 1; }
	gnuplot -e "dir='$(B)/bench'" tests/bench/chart.gp
	@ls $(B)/bench/*.png

# make sanitize: everything built into build/san under ASan and UBSan, and
# make test run there; the tests run build/san's programs (check_build_dir in
# tests/check.h). float-cast-overflow is not in gcc's "undefined" (the fuzzers
# found such conversions); any report stops the program, so its test fails.
# tests/lsan.supp holds the leaks inside system libraries, never the
# project's own. The window (test_view, under xvfb-run) draws through SDL's
# software framebuffer: Mesa's GL driver leaks 112 bytes per run (valgrind
# names swrast_dri.so) and is unloaded before LeakSanitizer reports, so no
# suppression could name it; alf-view's own window code runs either way.
SAN_FLAGS = -fsanitize=address,undefined,float-cast-overflow
SAN_ENV = UBSAN_OPTIONS=print_stacktrace=1 LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp:print_suppressions=0 \
          SDL_RENDER_DRIVER=software SDL_FRAMEBUFFER_ACCELERATION=0
sanitize:
	$(SAN_ENV) $(MAKE) B=build/san \
	  CFLAGS="-std=c11 -O1 -g $(SAN_FLAGS) -fno-sanitize-recover=undefined,float-cast-overflow -fno-omit-frame-pointer -Wall -Wextra" \
	  test

# make valgrind: memcheck over alf-render of every scene at 64x64 and a
# 30-frame headless alf-view at its default size (tests/test_valgrind.c
# --full, which make test runs at 32x32); a memory error or a definite or
# indirect leak fails it. Installs Debian's valgrind as root, else says how.
valgrind: $(B)/alf-render $(B)/alf-view $(B)/tests/test_valgrind
	@command -v valgrind >/dev/null || { \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing: valgrind"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq valgrind || exit 1; \
	  else \
	    echo "make valgrind needs valgrind. Install it with:"; \
	    echo "  sudo apt-get install -y valgrind"; exit 1; \
	  fi; }
	@$(B)/tests/test_valgrind --full

# make fuzz [FUZZ_SECONDS=60]: each harness under libFuzzer (clang, ASan,
# UBSan, OpenMP on one thread) for FUZZ_SECONDS, one at a time, niced. The corpus
# grows in build/fuzz/corpus/NAME (seeded from tests/fuzz/corpus/NAME); a
# crash, a broken property or an input slower than FUZZ_TIMEOUT seconds is
# written to build/fuzz/artifacts/NAME/ and stops the run: fix it, then keep
# the input in tests/fuzz/regress/NAME/ for make test.
FUZZ_SECONDS ?= 60
FUZZ_TIMEOUT ?= 10
FUZZ_B = build/fuzz
FUZZ_CFLAGS = -std=c11 -O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined \
              -fno-omit-frame-pointer -Wall -Wextra
FUZZ_ENV = OMP_NUM_THREADS=1 ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 SDL_VIDEODRIVER=dummy
fuzz-build:
	@command -v clang >/dev/null || { echo "make fuzz needs clang and libFuzzer: apt-get install clang libclang-rt-14-dev"; exit 1; }
	$(MAKE) --no-print-directory B=$(FUZZ_B) CC=clang CFLAGS="$(FUZZ_CFLAGS)" $(FUZZ_NAMES:%=$(FUZZ_B)/fuzz_%)
fuzz: fuzz-build
	@for n in $(FUZZ_NAMES); do \
	  mkdir -p $(FUZZ_B)/corpus/$$n $(FUZZ_B)/artifacts/$$n; \
	  echo "== fuzz_$$n: $(FUZZ_SECONDS) s"; \
	  $(FUZZ_ENV) nice -n 10 $(FUZZ_B)/fuzz_$$n $(FUZZ_B)/corpus/$$n tests/fuzz/corpus/$$n tests/fuzz/regress/$$n \
	    -max_total_time=$(FUZZ_SECONDS) -timeout=$(FUZZ_TIMEOUT) -rss_limit_mb=2048 -max_len=4096 \
	    -artifact_prefix=$(CURDIR)/$(FUZZ_B)/artifacts/$$n/ -print_final_stats=1 >$(FUZZ_B)/$$n.log 2>&1; rc=$$?; \
	  grep -E "^#[0-9]+ +(DONE|INITED)|stat::number_of_executed_units|stat::average_exec_per_sec" $(FUZZ_B)/$$n.log | tail -n 3; \
	  if [ $$rc -ne 0 ]; then echo "!! fuzz_$$n found something: $(FUZZ_B)/$$n.log, $(FUZZ_B)/artifacts/$$n/"; exit 1; fi; \
	done

clean:
	rm -rf $(B)

# make install [PREFIX=/usr/local] [DESTDIR=]: the optics library alone, for
# an engine with its own rasteriser (alf/alf_effect.h): PREFIX/lib/libalf.a,
# alf.h and alf_effect.h in PREFIX/include/alf/ (include <alf/alf_effect.h>),
# and PREFIX/lib/pkgconfig/alf.pc. libalf.a is built with $(OMPFLAGS), so it
# calls the OpenMP runtime (gcc's: -lgomp) - linked, not forced on the
# caller's compile. The .pc holds the absolute prefix; DESTDIR is not in it.
PC_OMP_LIBS ?= $(if $(strip $(OMPFLAGS)),-lgomp)
install: $(B)/libalf.a alf/alf.h alf/alf_effect.h
	install -d $(DESTDIR)$(PREFIX)/lib/pkgconfig $(DESTDIR)$(PREFIX)/include/alf
	install -m 644 $(B)/libalf.a $(DESTDIR)$(PREFIX)/lib/libalf.a
	install -m 644 alf/alf.h alf/alf_effect.h $(DESTDIR)$(PREFIX)/include/alf/
	printf '%s\n' 'prefix=$(abspath $(PREFIX))' 'libdir=$${prefix}/lib' 'includedir=$${prefix}/include' '' \
	  'Name: alf' 'Description: Augmented Light Field wave optics: gather, planner, spectrum, engine plugin' \
	  'Version: 0.1' 'Libs: -L$${libdir} -lalf -lfftw3 -lm $(PC_OMP_LIBS)' 'Cflags: -I$${includedir}' \
	  > $(DESTDIR)$(PREFIX)/lib/pkgconfig/alf.pc

-include $(shell find $(B)/obj -name '*.d' 2>/dev/null)
