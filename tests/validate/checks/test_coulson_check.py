"""The Coulson check: the polarised render of the published layer agrees, and a biased one would not."""

import numpy as np
import pytest

from skyref.validate.checks.coulson import SETS, rendered_stokes, score


@pytest.mark.parametrize("albedo, level", SETS.values(), ids=list(SETS))
def test_the_corrected_coulson_tables_are_reproduced(albedo, level):
    """Within 0.5 % + 3σ in I and 0.005 + 3σ in Q/I and U/I (issue 17), the views not grazing
    (``validate.checks.coulson``); a 2 % brighter render or a flipped Q would not pass."""
    published, stokes, stderr = rendered_stokes(albedo, level, 2 ** 16, seed=11)
    assert score(published, stokes, stderr) <= 1.0
    assert np.all(stderr[:, 0] < 0.003 * published[:, 0])
    assert score(published, 1.02 * stokes, stderr) > 1.0
    assert score(published, stokes * [1.0, -1.0, 1.0], stderr) > 1.0
