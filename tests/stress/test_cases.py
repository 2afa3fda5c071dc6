"""Every stress case, built by every registered PLOC execution: a valid tree, the sequential
reference's whole trace, termination, and no exception, for each of the case's configs. For the
sequential execution itself the comparison is with a second run (determinism); its correctness is
judged by the first-principles trace checker, in the last test.

An execution may refuse a config it does not implement (a ConfigError naming the option): that
is checked by test_options.py, so here it only removes the config from the comparison. One xdist
group per case, so the reference runs of a case are built once and shared by every execution.
"""

from __future__ import annotations

import pytest

from ploc.reference.tools.stress.cases import CASES
from ploc.reference.tools.stress.runner import case_input, check_case, reference_runs
from tests.conftest import execution_params, require_execution
from tests.oracles.trace_checker import check_trace

CASE_PARAMS = [pytest.param(case, id=case.name, marks=pytest.mark.xdist_group(f"stress-{case.name}")) for case in CASES]


@pytest.mark.parametrize("impl", execution_params())
@pytest.mark.parametrize("case", CASE_PARAMS)
def test_stress_case(case, impl):
    require_execution(impl)
    outcome = check_case(case, impl)
    assert not outcome.failures, f"{case.name} ({case.what}) with {impl}:\n" + "\n".join(outcome.failures)
    assert outcome.passed + len(outcome.refused) == outcome.configs
    assert outcome.passed >= 1, f"{impl} refused every config of {case.name}: {outcome.refused}"


@pytest.mark.parametrize("case", CASE_PARAMS)
def test_the_reference_runs_follow_the_rules(case):
    """Every execution above is compared with the sequential runs; these are judged apart, by the
    first-principles trace checker (tests/oracles), so the comparison has an independent anchor."""
    runs, problems = reference_runs(case.name)
    assert not problems, problems
    _, boxes = case_input(case.name)
    for run in runs:
        check_trace(run.trace, boxes, run.config)
