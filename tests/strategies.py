"""Hypothesis strategies shared by the tests: random but valid CSL parameter sets."""

from hypothesis import strategies as st

import materials


@st.composite
def csl_parameters(draw, c1=None):
    """CSLParameters around the paper's magnitudes (each drawn independently)."""
    sigma_t = draw(st.floats(2.0, 10.0))
    mu = draw(st.floats(0.2, 1.0))
    sigma_s = sigma_t * draw(st.floats(max(mu, 0.5), 6.0))
    sigma_c = sigma_t * draw(st.floats(6.0, 20.0))
    beta_min = (sigma_s / sigma_c) ** 2
    return materials.CSLParameters(
        alpha=draw(st.floats(0.1, 1.0)),
        E_a=draw(st.floats(3e4, 3e5)),
        E_c=draw(st.floats(1e4, 6e4)),
        sigma_t=sigma_t,
        G_t=draw(st.floats(0.02, 0.2)),
        sigma_s=sigma_s,
        G_s=draw(st.floats(0.1, 1.0)),
        sigma_c=sigma_c,
        mu=mu,
        beta=beta_min * draw(st.floats(1.0, 30.0)),
        kc_over_ec=draw(st.floats(0.0, 0.05)),
        c0=draw(st.floats(1e-6, 1e-3)),
        c1=draw(st.floats(0.0, 0.2)) if c1 is None else c1,
    )
