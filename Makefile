# Set-up and the two everyday commands. Each target installs whatever is missing first:
#   make demo   run the shipped network (and the flat-seabed quickstart) on the shipped example survey
#   make test   run the test suite
# Override the interpreter with `make PYTHON=python3.12 ...`.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.sssbathy-installed

.PHONY: demo test install system-deps clean

demo: $(STAMP)
	$(BIN)/sssbathy run examples/fcn.yaml
	$(BIN)/sssbathy run examples/quickstart.yaml

test: $(STAMP)
	$(BIN)/python -m pytest

install: $(STAMP)

# open3d needs libusb-1.0 at import time; install it with apt when it is missing and we can.
# QGIS's Python API (python3-qgis, with GDAL's own utilities) lets the tests open the outputs in
# QGIS; it is installed when apt can, and the tests that need it are skipped when it is not there.
system-deps:
	@if ! ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'; then \
		if command -v apt-get >/dev/null 2>&1; then \
			SUDO=$$( [ "$$(id -u)" -eq 0 ] || echo sudo ); \
			$$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq libusb-1.0-0; \
		else \
			echo "install libusb-1.0 with your system's package manager (open3d needs it)"; exit 1; \
		fi; \
	fi
	@if ! /usr/bin/python3 -c 'import qgis.core' >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1; then \
		SUDO=$$( [ "$$(id -u)" -eq 0 ] || echo "sudo -n" ); \
		( $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq python3-qgis >/dev/null ) \
			|| echo "python3-qgis not installed: the tests that open outputs in QGIS will be skipped"; \
	fi

# Every package at the version in constraints.txt (pyproject.toml has ranges). torch is installed
# first, so that pip takes the CPU wheel and never a CUDA build.
$(STAMP): pyproject.toml constraints.txt | system-deps
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt torch
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[test]'
	touch $(STAMP)

clean:
	rm -rf $(VENV) examples/out .pytest_cache
