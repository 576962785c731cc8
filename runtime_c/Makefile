# Makefile -- ctgen C runtime: the ctgen_sim program for one generated
# robot, the robot-independent static library, and the unit tests.
#
#   make -C runtime_c ROBOT=planar2 GEN_DIR=/abs/generated/planar2 BUILD_DIR=/abs/build
#       -> $(BUILD_DIR)/ctgen_sim
#   make -C runtime_c lib   BUILD_DIR=...   -> $(BUILD_DIR)/libctgen_runtime.a
#   make -C runtime_c check BUILD_DIR=...   -> builds and runs the unit tests
#   make -C runtime_c check-sim ROBOT=... GEN_DIR=... BUILD_DIR=...
#       -> builds ctgen_sim and runs tests/test_cli.sh against it
#   make -C runtime_c call ROBOT=... GEN_DIR=... BUILD_DIR=...
#       -> $(BUILD_DIR)/ctgen_call: every generated function at seeded inputs
#   make -C runtime_c firmware ROBOT=... GEN_DIR=... BUILD_DIR=...
#       -> $(BUILD_DIR)/libctgen_<robot>_firmware.a: the generated code (one
#          object per function, so a firmware links only what it calls), the
#          binding (controller table), the controller step, the trajectories,
#          nothing that does I/O
#   make -C runtime_c sim-objects|bench-objects|call-objects ...
#       -> a program's own objects, without the generated code (ctgen runs nm
#          on them to compile only the generated functions they call)
#
# The generated sources are $(GEN_DIR)/<robot>_<quantity>.c for every function
# the header lists in <R>_FUNCTIONS(X), compiled into $(BUILD_DIR)/gen/ and
# archived as $(BUILD_DIR)/libctgen_<robot>_generated.a, which the programs
# link; GEN_LIB=/abs/lib.a links a library built elsewhere instead (ctgen's
# build cache), and nothing of the generated code is compiled here.
#
# REAL=float builds everything, the generated code included, in single
# precision. Objects go to BUILD_DIR only, never into the source tree.

ROBOT ?= planar2
SRC_DIR := $(patsubst %/,%,$(dir $(abspath $(lastword $(MAKEFILE_LIST)))))
GEN_DIR ?= $(abspath $(SRC_DIR)/../generated/$(ROBOT))
BUILD_DIR ?= /tmp/ctgen_runtime_build/$(ROBOT)
ROBOT_UC := $(shell printf '%s' '$(ROBOT)' | tr '[:lower:]' '[:upper:]')

CC ?= cc
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -Werror -pedantic
# The generated file is compiled with the same flags unless told otherwise.
GEN_CFLAGS ?= $(CFLAGS)
LDFLAGS ?=
LDLIBS ?= -lm
AR ?= ar
REAL ?= double

ifeq ($(REAL),float)
REAL_FLAGS := -DCTGEN_REAL=float -Dcasadi_real=float
else ifeq ($(REAL),double)
REAL_FLAGS :=
else
$(error REAL must be double or float, not '$(REAL)')
endif

# The header's "#define <R>_FUNCTIONS(X) X(M) X(N) ..." ('.' matches the '#', which
# make would read as a comment).
GEN_FUNCTIONS := $(shell sed -n 's/^.define $(ROBOT_UC)_FUNCTIONS(X) //p' '$(GEN_DIR)/$(ROBOT).h' 2>/dev/null)
GEN_SRCS := $(patsubst X(%),$(GEN_DIR)/$(ROBOT)_%.c,$(GEN_FUNCTIONS))
GEN_OBJS := $(patsubst X(%),$(BUILD_DIR)/gen/$(ROBOT)_%.o,$(GEN_FUNCTIONS))
GEN_LIB ?=
GEN_ARCHIVE := $(if $(GEN_LIB),$(GEN_LIB),$(BUILD_DIR)/libctgen_$(ROBOT)_generated.a)

ROBOT_FLAGS := -DCTGEN_ROBOT=$(ROBOT) -DCTGEN_ROBOT_UC=$(ROBOT_UC) \
               -DCTGEN_ROBOT_HEADER='"$(ROBOT).h"' -I$(GEN_DIR)
# LAWS=fixed binds the laws with a fixed model only: no adaptive or robust law,
# so neither their code nor <r>_theta and <r>_M is linked (a firmware that runs
# ct_pd; ctgen simulate for a run that uses neither). Default: every law.
LAWS ?= all
ifeq ($(LAWS),fixed)
ROBOT_FLAGS += -DCTGEN_BIND_ADAPTIVE=0 -DCTGEN_BIND_ROBUST=0
else ifneq ($(LAWS),all)
$(error LAWS must be all or fixed, got $(LAWS))
endif
ALL_CPPFLAGS := -I$(SRC_DIR) $(REAL_FLAGS) $(CPPFLAGS)
DEPFLAGS = -MMD -MP

RUNTIME_SRCS := status.c trajectory.c task_trajectory.c rk4.c closed_loop.c csv.c controller_step.c noise.c
RUNTIME_OBJS := $(RUNTIME_SRCS:%.c=$(BUILD_DIR)/runtime/%.o)
ROBOT_OBJS := $(BUILD_DIR)/robot/robot_binding.o $(BUILD_DIR)/robot/sim_main.o \
              $(BUILD_DIR)/robot/sample_file.o
# MUJOCO_DIR=<the mujoco wheel's package folder> builds ctgen_sim with MuJoCo's
# physics as a plant (--mujoco-model; mujoco_plant.c), linked against the
# wheel's libmujoco.so.<version> with an rpath to it. MuJoCo's headers are
# included as system headers: they are not C99-pedantic clean.
MUJOCO_DIR ?=
ifneq ($(MUJOCO_DIR),)
# MUJOCO_LIB: the library's file name (it carries the version), found by default
MUJOCO_LIB ?= $(notdir $(firstword $(wildcard $(MUJOCO_DIR)/libmujoco.so.*)))
ifeq ($(wildcard $(MUJOCO_DIR)/$(MUJOCO_LIB)),)
$(error no libmujoco.so.* in MUJOCO_DIR=$(MUJOCO_DIR))
endif
ROBOT_OBJS += $(BUILD_DIR)/robot/mujoco_plant.o
$(BUILD_DIR)/robot/sim_main.o $(BUILD_DIR)/robot/mujoco_plant.o: \
    ALL_CPPFLAGS += -DCTGEN_WITH_MUJOCO -isystem $(MUJOCO_DIR)/include
LDLIBS += $(MUJOCO_DIR)/$(MUJOCO_LIB) -Wl,-rpath,$(MUJOCO_DIR)
endif
LIB := $(BUILD_DIR)/libctgen_runtime.a
SIM := $(BUILD_DIR)/ctgen_sim
BENCH := $(BUILD_DIR)/ctgen_bench
# BENCH_BOOK=yes adds the textbook's hand-written planar2 law to ctgen_bench.
BENCH_BOOK ?= no
BENCH_OBJS := $(BUILD_DIR)/robot/bench_main.o $(BUILD_DIR)/robot/robot_binding.o
# BENCH_REGRESSOR=yes times <r>_regressor and <r>_regressor_base too (a chain has them).
BENCH_REGRESSOR ?= no
ifeq ($(BENCH_REGRESSOR),yes)
$(BUILD_DIR)/robot/bench_main.o: ROBOT_FLAGS += -DCTGEN_BENCH_REGRESSOR
endif
ifeq ($(BENCH_BOOK),yes)
BENCH_OBJS += $(BUILD_DIR)/runtime/book_ct_planar2.o
$(BUILD_DIR)/robot/bench_main.o: ROBOT_FLAGS += -DCTGEN_BENCH_BOOK_PLANAR2
endif
TEST := $(BUILD_DIR)/test_runtime
# STARTUP=file.c links a start-up file first into ctgen_sim and ctgen_call (bare-metal
# targets: vector table, FPU on; see startup_mps2_an386.c).
STARTUP ?=
STARTUP_OBJ := $(if $(STARTUP),$(BUILD_DIR)/startup.o)
CALL := $(BUILD_DIR)/ctgen_call
CALL_OBJS := $(BUILD_DIR)/robot/call_main.o $(BUILD_DIR)/robot/robot_binding.o
# What a controller needs on a target without an OS: no stdio, no malloc.
FIRMWARE := $(BUILD_DIR)/libctgen_$(ROBOT)_firmware.a
FIRMWARE_OBJS := $(GEN_OBJS) $(BUILD_DIR)/robot/robot_binding.o \
                 $(BUILD_DIR)/runtime/controller_step.o $(BUILD_DIR)/runtime/trajectory.o \
                 $(BUILD_DIR)/runtime/task_trajectory.o $(BUILD_DIR)/runtime/status.o

.PHONY: all sim bench lib check check-sim call firmware clean check-gen-dir \
        sim-objects bench-objects call-objects
.DEFAULT_GOAL := sim

all: sim lib check
sim: $(SIM)
bench: $(BENCH)
lib: $(LIB)
call: $(CALL)
firmware: $(FIRMWARE)
sim-objects: $(STARTUP_OBJ) $(ROBOT_OBJS)
bench-objects: $(BENCH_OBJS)
call-objects: $(STARTUP_OBJ) $(CALL_OBJS)

check: $(TEST)
	$(TEST)

check-sim: $(SIM)
	sh $(SRC_DIR)/tests/test_cli.sh $(SIM)

check-gen-dir:
	@test -f '$(GEN_DIR)/$(ROBOT).h' && test -n '$(GEN_FUNCTIONS)' || \
	  { echo "runtime_c: no $(ROBOT).h listing $(ROBOT_UC)_FUNCTIONS in GEN_DIR=$(GEN_DIR)" >&2; exit 2; }

$(SIM): $(STARTUP_OBJ) $(ROBOT_OBJS) $(GEN_ARCHIVE) $(LIB)
	$(CC) $(CFLAGS) $(LDFLAGS) -o $@ $(STARTUP_OBJ) $(ROBOT_OBJS) $(GEN_ARCHIVE) $(LIB) $(LDLIBS)

$(BENCH): $(BENCH_OBJS) $(GEN_ARCHIVE) $(LIB)
	$(CC) $(CFLAGS) $(LDFLAGS) -o $@ $(BENCH_OBJS) $(GEN_ARCHIVE) $(LIB) $(LDLIBS)

$(CALL): $(STARTUP_OBJ) $(CALL_OBJS) $(GEN_ARCHIVE)
	$(CC) $(CFLAGS) $(LDFLAGS) -o $@ $(STARTUP_OBJ) $(CALL_OBJS) $(GEN_ARCHIVE) $(LDLIBS)

ifeq ($(GEN_LIB),)
$(GEN_ARCHIVE): $(GEN_OBJS)
	rm -f $@
	$(AR) rcs $@ $^
endif

$(BUILD_DIR)/startup.o: $(STARTUP)
	@mkdir -p $(@D)
	$(CC) $(ALL_CPPFLAGS) $(CFLAGS) -c $< -o $@

$(FIRMWARE): $(FIRMWARE_OBJS)
	rm -f $@
	$(AR) rcs $@ $^

$(LIB): $(RUNTIME_OBJS)
	rm -f $@
	$(AR) rcs $@ $^

$(TEST): $(BUILD_DIR)/tests/test_runtime.o $(LIB)
	$(CC) $(CFLAGS) $(LDFLAGS) -o $@ $^ $(LDLIBS)

$(BUILD_DIR)/runtime/%.o: $(SRC_DIR)/%.c
	@mkdir -p $(@D)
	$(CC) $(ALL_CPPFLAGS) $(CFLAGS) $(DEPFLAGS) -c $< -o $@

$(BUILD_DIR)/tests/%.o: $(SRC_DIR)/tests/%.c
	@mkdir -p $(@D)
	$(CC) $(ALL_CPPFLAGS) $(CFLAGS) $(DEPFLAGS) -c $< -o $@

$(BUILD_DIR)/robot/%.o: $(SRC_DIR)/%.c | check-gen-dir
	@mkdir -p $(@D)
	$(CC) $(ALL_CPPFLAGS) $(ROBOT_FLAGS) $(CFLAGS) $(DEPFLAGS) -c $< -o $@

$(BUILD_DIR)/gen/%.o: $(GEN_DIR)/%.c | check-gen-dir
	@mkdir -p $(@D)
	$(CC) $(ALL_CPPFLAGS) $(GEN_CFLAGS) $(DEPFLAGS) -c $< -o $@

clean:
	rm -rf '$(BUILD_DIR)'

-include $(wildcard $(BUILD_DIR)/*/*.d)
