# regensus — the two commands: `make run` and `make test`.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
OUT    ?= out/default-study
# the committed lock (exact versions, `make lock` refreshes it); `make test LOCK=` installs without it
LOCK   ?= requirements.lock
PIN    := $(if $(LOCK),-c $(LOCK),)

.PHONY: run test fuzz lint format bench clean lock

$(VENV)/.installed: pyproject.toml $(LOCK)
	@echo "installing regensus and its dependencies into $(VENV) (first time: about 1-2 min) ..."
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --progress-bar on -e . $(PIN)
	$(PY) -m regensus.warmup
	touch $@

$(VENV)/.installed-test: $(VENV)/.installed pyproject.toml $(LOCK)
	@echo "installing the test extras into $(VENV) ..."
	$(PY) -m pip install --quiet -e '.[test]' $(PIN)
	touch $@

$(VENV)/.installed-lint: $(VENV)/.installed pyproject.toml $(LOCK)
	$(PY) -m pip install --quiet -e '.[lint]' $(PIN)
	touch $@

run: $(VENV)/.installed
	$(VENV)/bin/regensus run --output $(OUT)

test: $(VENV)/.installed-test
	$(PY) -m pytest

# the fuzz suite with many more examples than CI's bounded run (tests/test_fuzz.py)
fuzz: $(VENV)/.installed-test
	REGENSUS_FUZZ_EXAMPLES=$${REGENSUS_FUZZ_EXAMPLES:-1000} $(PY) -m pytest tests/test_fuzz.py -q

lint: $(VENV)/.installed-lint
	$(VENV)/bin/ruff check src tests bench
	$(VENV)/bin/ruff format --check src tests bench
	$(VENV)/bin/mypy

format: $(VENV)/.installed-lint
	$(VENV)/bin/ruff check --fix src tests bench
	$(VENV)/bin/ruff format src tests bench

bench: $(VENV)/.installed-test
	$(PY) bench/run_all.py

# refresh the lock: resolve the newest versions allowed by pyproject.toml in a scratch venv, freeze them
lock:
	rm -rf .venv-lock
	$(PYTHON) -m venv .venv-lock
	.venv-lock/bin/python -m pip install --quiet --upgrade pip
	.venv-lock/bin/python -m pip install --quiet -e '.[test,lint]'
	{ echo "# regensus's locked install: exact versions of every package of \`pip install -e '.[test,lint]'\`, resolved on"; \
	  echo "# $$(date -u +%Y-%m-%d) for CPython 3.11 on Linux x86-64. \`make run\` and \`make test\` install with \`-c requirements.lock\`;"; \
	  echo "# \`make lock\` refreshes it from the lower bounds of pyproject.toml; \`make test LOCK=\` installs without it."; \
	  .venv-lock/bin/python -m pip freeze --exclude-editable | grep -v -i '^regensus'; } > requirements.lock.new
	mv requirements.lock.new requirements.lock
	rm -rf .venv-lock
	@echo "requirements.lock refreshed: review 'git diff requirements.lock', then run make test"

clean:
	rm -rf $(VENV) out .pytest_cache
