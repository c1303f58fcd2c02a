# One study as make targets: a target per case, then the merge. `make -j N` runs N cases at
# once; an interrupted run resumes (finished cases keep their records in WORK).
# Called by the top-level Makefile (make study-<name>); by hand:
#   make -f studies/study.mk SPEC=studies/energy.toml OUT=reports/energy WORK=build/study-cases/energy
KELVIN ?= build/kelvin
SIZE   ?= report
ifeq ($(SPEC),)
$(error SPEC=studies/<name>.toml is required)
endif
ifeq ($(OUT),)
$(error OUT=<folder for the tables> is required)
endif
WORK ?= $(OUT)/cases

N := $(shell $(KELVIN) study $(SPEC) --size $(SIZE) --count)
ifeq ($(N),)
$(error $(KELVIN) study $(SPEC) --count failed)
endif
CASES := $(addprefix case-,$(shell seq 0 $$(( $(N) - 1 ))))
# Several cases at once on one terminal would garble their progress lines.
QUIET := $(if $(findstring j,$(filter-out --%,$(MAKEFLAGS)))$(findstring jobserver,$(MAKEFLAGS)),-q,)

.PHONY: all merge $(CASES)
all: merge

$(CASES): case-%:
	@$(KELVIN) study $(SPEC) --size $(SIZE) --out $(OUT) --work $(WORK) --case $* $(QUIET)

# --gate: the tables are written either way, but an unexpected gate verdict fails the target.
# Then the study's figures (gnuplot), when it has a script in studies/figures/.
NAME := $(basename $(notdir $(SPEC)))
merge: $(CASES)
	@$(KELVIN) study $(SPEC) --size $(SIZE) --out $(OUT) --work $(WORK) --merge --gate
	@if [ -f studies/figures/$(NAME).gp ]; then bash studies/figures/make_figures.sh $(OUT) $(NAME); fi
