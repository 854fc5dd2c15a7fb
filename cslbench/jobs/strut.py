"""The single-strut job: a ``StrutTest`` run at each of its rates (or through its history) and
its rows, metadata, figure and spec written side by side."""

from __future__ import annotations

import numpy as np
import pandas as pd

from integrators.base import interruption_reason
from integrators.progress import status

from ..driver import run
from ..io.output import staged
from ..io.results import Result, write_json
from ..spec import spec_text
from ..spec.strut import StrutTest

COARSE_FRACTION = 0.2
"""A strain step above this fraction of the elastic limit strain σ_t/E0 does not resolve the
peak (about five steps up to it): warned, not refused."""


def warn_coarse_step(strain_step: float, ps, law, specimen) -> None:
    """A warning on stderr where ``strain_step`` exceeds ``COARSE_FRACTION`` of the strut's
    elastic limit strain σ_t/E0."""
    limit = ps.csl.sigma_t / float(np.asarray(law.elastic_stiffness(specimen.struts))[0, 0])
    if strain_step > COARSE_FRACTION * limit:
        status(
            f"warning: strain_step = {strain_step:g} is more than a fifth of the elastic limit strain "
            f"sigma_t/E0 = {limit:.3g}: the peak is not resolved"
        )


def run_strut_test(test: StrutTest, out, *, progress=None, figure: bool = True):
    """Run ``test`` and write ``out/results.csv`` (tidy, one block per rate with column
    rate_per_s), ``meta.json``, ``spec.toml`` and (``figure``) ``curves.png``.  Returns
    (rows, meta, the names written, the interruption's reason or None): an interrupt keeps
    the finished runs and the one under way up to where it stopped."""
    runs = test.build()
    frames, metas, interrupted = [], [], None
    for i, built in enumerate(runs):
        rate = built.rate
        if rate is not None and i == 0:
            warn_coarse_step(test.strain_step, test.parameters, built.material, built.specimen)
        try:
            res = run(*built, progress=progress, law_name=test.law)
        except KeyboardInterrupt as exc:  # between the steps (a compile, the rows' assembly)
            if not frames:
                raise
            interrupted = interruption_reason(exc)
            metas.append({"rate_per_s": rate, "rows": 0, "interrupted": True, "interrupted_reason": interrupted})
            break
        frames.append(res.data.assign(rate_per_s=rate) if rate is not None else res.data)
        metas.append({"rate_per_s": rate, **res.meta})
        if res.meta["interrupted"]:  # the rows so far, this run's and the finished ones'
            interrupted = res.meta["interrupted_reason"]
            break
    data = pd.concat(frames, ignore_index=True)
    meta = {
        "command": "strut",
        "law": test.law,
        "parameters": test.parameters.to_dict(),
        "runs": metas,
        "interrupted": bool(interrupted),
        "interrupted_reason": interrupted,
    }
    with staged(out) as d:
        data.to_csv(d / "results.csv", index=False)  # every float as its round-trip text (io.results)
        write_json(d / "meta.json", meta)
        (d / "spec.toml").write_text(spec_text(test))
        if figure:
            _figure(test, runs, frames, metas, d / "curves.png")
        written = sorted(p.name for p in d.iterdir())
    return data, meta, written, interrupted


def _figure(test, runs, frames, metas, path):
    """The strut runs' curves in one figure, one line per rate."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig = None
    for built, frame, m in zip(runs, frames, metas, strict=False):  # an interrupted job has fewer frames
        r = Result(frame, m)
        drawn = len(fig.axes[-1].lines) if fig is not None else 0
        if fig is None:
            fig = r.plot()
        else:
            r.plot(fig.axes)
        # a run interrupted before its stress left zero draws no line (the panel says so)
        if built.rate is not None and len(fig.axes[-1].lines) > drawn:
            fig.axes[-1].lines[-1].set_label(f"{test.law} {built.rate:g}/s")
    if fig.axes[-1].lines:
        fig.axes[-1].legend()
    fig.savefig(path, dpi=120)
    plt.close(fig)
