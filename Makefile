# The two commands of the README. Both bootstrap what they need (scripts/bootstrap.sh).
.PHONY: run test lint clean

run:
	@bash scripts/run.sh

test:
	@bash scripts/test.sh

lint:
	@bash -c 'source scripts/bootstrap.sh && python -m pytest tests/test_lint.py'

clean:
	rm -rf build install log .venv
