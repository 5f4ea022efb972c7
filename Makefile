# skyref set-up: `make demo` and `make test` install whatever is missing, then run.
# Works on a fresh Debian 12/13 machine as root or with sudo.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: demo test install llvm chromium clean

demo: install
	$(VENV)/bin/skyref demo

test: install chromium
	$(VENV)/bin/ruff check .
	$(PY) -m pytest
	$(VENV)/bin/skyref validate --quick --output build/validation

install: $(STAMP) llvm

# The virtual environment with the package and its test extras.
$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import ensurepip' 2>/dev/null || { \
	  echo "installing python3-venv with apt-get"; $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq python3-venv >/dev/null; }
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

# Dr.Jit needs LLVM >= 16 (Debian 12's LLVM 15 aborts); install libllvm19 when
# Dr.Jit's backend is missing or too old, then check again.
llvm: $(STAMP)
	@$(PY) -m skyref.plugins.llvm >/dev/null 2>&1 || { \
	  $(PY) -m skyref.plugins.llvm 2>/dev/null; \
	  echo "installing libllvm19 with apt-get"; \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq libllvm19 >/dev/null; }
	@$(PY) -m skyref.plugins.llvm

# The report tests load the HTML report in Debian's headless Chromium.
chromium:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing chromium with apt-get (the report is tested in a real browser)"; \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq chromium >/dev/null; }

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache
