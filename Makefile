# The two commands of the README. Both bootstrap what they need (scripts/bootstrap.sh).
.PHONY: run test scenarios lint clean

run:
	@bash scripts/run.sh

test:
	@bash scripts/test.sh

scenarios:  # the paper's experiments and the fault scenarios in simulation (tests/test_scenarios.py), ~35 min on 2 cores
	@bash scripts/test.sh tests/test_scenarios.py -m scenario -s

lint:
	@bash -c 'source scripts/bootstrap.sh && python -m pytest tests/test_lint.py'

clean:
	rm -rf build install log .venv
