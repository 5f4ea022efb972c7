"""The Coulson check: the polarised render of the published layer agrees, and a biased one would not."""

import numpy as np
import pytest

from skyref.validate.checks.coulson import rendered_stokes, score
from skyref.validate.coulson_tables import TABLES


@pytest.mark.parametrize("albedo", sorted(TABLES))
def test_the_corrected_coulson_tables_are_reproduced(albedo):
    """Within 0.5 % + 3σ in I and 0.005 + 3σ in Q/I and U/I (issue 17), the views not grazing
    (``validate.checks.coulson``); a 2 % brighter render or a flipped Q would not pass."""
    published, stokes, stderr = rendered_stokes(albedo, 2 ** 16, seed=11)
    assert score(published, stokes, stderr) <= 1.0
    assert np.all(stderr[:, 0] < 0.003 * published[:, 0])
    assert score(published, 1.02 * stokes, stderr) > 1.0
    assert score(published, stokes * [1.0, -1.0, 1.0], stderr) > 1.0
