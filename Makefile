# The README's two front-door commands, and what they need.
PYTHON ?= python3.11
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out

.PHONY: demo test setup clean

demo: $(VENV)/.installed   ## set up (once), play the default game, write a picture
	$(BIN)/beyond-grid play Chase --policy reference --seeds 5
	$(BIN)/beyond-grid render Chase --policy reference --seed 1 -o $(OUT)/chase.gif
	$(BIN)/beyond-grid render Chase --policy reference --seed 1 -o $(OUT)/chase.png
	@echo "pictures in $(OUT)/"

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
