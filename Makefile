# The README's two front-door commands, and what they need.
PYTHON ?= python3.11
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out

.PHONY: demo test setup clean

MINUTES ?= 2

demo: $(VENV)/.installed   ## set up (once), search the default game, write pictures of the result
	$(BIN)/beyond-grid search MouseCats --minutes $(MINUTES) --out $(OUT)/search/mousecats --overwrite
	@test -f $(OUT)/search/mousecats/best.dsl || { echo "no program found in $(MINUTES) minutes (scoring the game's own policy comes first and took them): try make demo MINUTES=5" >&2; exit 1; }
	$(BIN)/beyond-grid render MouseCats --policy @$(OUT)/search/mousecats/best.dsl -o $(OUT)/mousecats.gif
	@echo "the program: $(OUT)/search/mousecats/best.dsl; pictures: $(OUT)/search/mousecats/best.png, progress.png, $(OUT)/mousecats.gif"

test: $(VENV)/.installed   ## set up (once) and run the test suite
	$(BIN)/python -m pytest

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	mkdir -p $(OUT)
	touch $@

clean:
	rm -rf $(VENV) $(OUT)
