"""Progress off a terminal: a line at least every ``LOG_EVERY_S``, also from inside one step."""

from helpers import strut_chain

import materials
from integrators import Newton, progress


def test_a_step_that_iterates_long_still_says_it_moves(monkeypatch, capsys):
    """With ``LOG_EVERY_S`` = 0 every solver iteration is "long": each prints a line naming
    the step still iterating (stderr captured, so not a terminal), and the run leaves no
    progress object behind."""
    spec, protocol = strut_chain([1.0, 2.0], max_strain=5e-5)
    law = materials.CSL(materials.load_parameters().csl)
    monkeypatch.setattr(progress, "LOG_EVERY_S", 0.0)
    Newton(steps=3).integrate(spec, law, protocol, progress=True)
    lines = [line for line in capsys.readouterr().err.splitlines() if "still iterating" in line]
    assert len(lines) >= 3 and all(line.startswith("cslbench: Newton: ") for line in lines)
    assert "step 1 still iterating" in lines[0]
    assert progress._running() == []
