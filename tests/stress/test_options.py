"""Every execution implements every option of the specification that the stress configs use.

The opt-in Config options (morton_axes, morton_extended, radius_schedule) change the codes or the
search, so an execution that refuses one (with a ConfigError, rather than build a different tree)
has not mirrored the specification yet. This test names what each execution still refuses.
"""

from __future__ import annotations

import pytest

from ploc.reference.tools.stress.cases import STANDARD, get_case
from ploc.reference.tools.stress.runner import check_case
from tests.conftest import execution_params, require_execution


@pytest.mark.parametrize("impl", execution_params(include_sequential=False))
def test_every_stress_config_is_implemented(impl):
    require_execution(impl)
    case = get_case("centroids_in_a_plane")  # a flat axis, so morton_axes="nonflat" changes the codes
    assert case.configs == STANDARD
    outcome = check_case(case, impl)
    assert not outcome.failures, "\n".join(outcome.failures)
    assert not outcome.refused, f"{impl} does not implement:\n" + "\n".join(outcome.refused)
