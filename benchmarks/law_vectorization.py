"""Why the rate-dependent CSL law compiles to scalar code on XLA's CPU backend, and what
vectorizing it is worth.

    python benchmarks/law_vectorization.py [--struts 186137] [--repeats 30] [--dump DIR] [--json FILE]

Times one jit-compiled ``RateCSL.update`` of a random batch two ways, alternately, in one run:

- ``as is``: the library's law on (n, 3) strain rows;
- ``vectorizable``: the same law with its three transcendental functions swapped for the
  branch-free polynomial forms below (``exp_poly``, ``log_ge1`` for x >= 1, all that asinh
  needs, and ``atan_poly``, each within 2 ulp of NumPy; tested) and the strains handed over as
  three contiguous (n,) arrays.

XLA's own ``exp`` is emitted as scalar code, ``log`` and ``atan`` become libm calls, and the
strided reads of one column of (n, 3) rows are not vectorized by LLVM; with all three removed,
the law's fusions use 4-wide vector instructions.  ``--dump DIR`` compiles both with
``XLA_FLAGS=--xla_dump_to`` (in a subprocess, the flag must precede JAX's start) and counts,
with ``objdump -d``, the packed (``…pd`` on ymm/zmm) and scalar (``…sd``) double-precision
instructions of each fusion.  The two variants must give the same stresses (checked, printed).

This is a measurement, not a library path: the swap is done by replacing the law's module
functions for the duration of the trace (``swapped_math``), and the lattice step did not get
faster with it (README, Performance).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import materials
import materials.csl as csl
import materials.effective as effective
import materials.strength as strength
from materials.base import StrutGeometry

_LN2_HI, _LN2_LO = 6.93147180369123816490e-01, 1.90821492927058770002e-10  # ln 2 split (fdlibm)


def exp_poly(x):
    """e^x without branches: x = k ln2 + r, |r| <= ln2/2, e^r by its Taylor series to r^13
    (truncation < 1e-17 relative), 2^k by building the exponent bits.  0 below -708 (where
    2^k would leave the normal range), x clipped at 709."""
    xc = jnp.clip(x, -708.0, 709.0)
    k = jnp.round(xc * (1.0 / math.log(2.0)))
    r = (xc - k * _LN2_HI) - k * _LN2_LO
    p = jnp.full_like(r, 1.0 / math.factorial(13))
    for j in range(12, -1, -1):
        p = p * r + 1.0 / math.factorial(j)
    two_k = jax.lax.bitcast_convert_type((k.astype(jnp.int64) + 1023) << 52, jnp.float64)
    return jnp.where(x < -708.0, 0.0, p * two_k)


def log_ge1(x):
    """ln x for finite x >= 1 without branches: x = 2^e m with m in [1/√2, √2),
    ln m = 2 atanh(f), f = (m - 1)/(m + 1), |f| <= 0.172, by its series to f^23."""
    bits = jax.lax.bitcast_convert_type(x, jnp.int64)
    e = (bits >> 52) - 1023
    m = jax.lax.bitcast_convert_type((bits & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000, jnp.float64)
    big = m > math.sqrt(2.0)
    m = jnp.where(big, 0.5 * m, m)
    e = jnp.where(big, e + 1, e)
    f = (m - 1.0) / (m + 1.0)
    f2 = f * f
    p = jnp.full_like(f, 1.0 / 23.0)
    for k in range(10, -1, -1):
        p = p * f2 + 1.0 / (2 * k + 1)
    return 2.0 * f * p + e.astype(jnp.float64) * math.log(2.0)


def atan_poly(x):
    """atan x without branches: |x| > 1 -> π/2 - atan(1/|x|); |x| > tan(π/8) ->
    π/4 + atan((|x| - 1)/(|x| + 1)); the reduced argument (|y| <= 0.415) by its series to y^47."""
    a = jnp.abs(x)
    inv = a > 1.0
    a = jnp.where(inv, 1.0 / jnp.where(inv, a, 1.0), a)
    mid = a > math.tan(math.pi / 8)
    y = jnp.where(mid, (a - 1.0) / (a + 1.0), a)
    y2 = y * y
    p = jnp.full_like(y, -1.0 / 47.0)
    for k in range(22, -1, -1):
        p = p * y2 + (-1.0) ** k / (2 * k + 1)
    r = y * p + jnp.where(mid, math.pi / 4, 0.0)
    return jnp.sign(x) * jnp.where(inv, math.pi / 2 - r, r)


@contextlib.contextmanager
def swapped_math():
    """The CSL law traced with ``exp_poly``, ``log_ge1`` and ``atan_poly`` in place of
    jnp.exp (in the boundary), the log of asinh and the atan of ω; restored on exit."""
    saved = effective.coupling_angle, strength.asinh_nonneg, csl.boundary

    def coupling_angle(e_n, sa_et):
        shear = sa_et > 0.0
        return jnp.where(shear, atan_poly(e_n / jnp.where(shear, sa_et, 1.0)), jnp.sign(e_n) * (0.5 * jnp.pi))

    def asinh_nonneg(z):
        z = jnp.minimum(z, strength.ASINH_CLIP)
        return log_ge1(z + jnp.sqrt(z * z + 1.0))

    def boundary(eps, F, sigma0, K, E0):
        return F * sigma0 * exp_poly(K * jnp.maximum(eps - F * sigma0 / E0, 0.0) / sigma0)

    effective.coupling_angle, strength.asinh_nonneg, csl.boundary = coupling_angle, asinh_nonneg, boundary
    try:
        yield
    finally:
        effective.coupling_angle, strength.asinh_nonneg, csl.boundary = saved


def batch(n, seed=0):
    """Random struts (5-15 mm) with strains ~1e-4 in every direction and stresses part-way up."""
    rng = np.random.default_rng(seed)
    l = rng.uniform(5.0, 15.0, n)
    struts = StrutGeometry(l=jnp.asarray(l), l1=jnp.asarray(l / 2), l2=jnp.asarray(l / 2), l_a=jnp.asarray(0.3 * l),
                           l_c=jnp.asarray(0.7 * l), area=jnp.ones(n))
    old = rng.normal(size=(n, 3)) * 1e-4
    new = old + rng.normal(size=(n, 3)) * 3e-5
    return struts, old, new, rng.uniform(0.0, 3.0, n)


def compiled_variants(n, seed=0, dt=1e-6):
    """(as_is, vectorizable, args): two jitted functions of the same arguments returning stresses (n, 3)."""
    law = materials.RateCSL(materials.load_parameters().csl)
    struts, old, new, sigma = batch(n, seed)
    law.init_state(struts)

    def as_is(old, sigma, new):
        return law.update(csl.CSLState(strain=old, sigma=sigma), new, 0.0, dt, struts)[0]

    def columns(old3, sigma, new3):
        # three contiguous (n,) columns stacked inside the trace: the law reads them unstrided
        stress = law.update(csl.CSLState(strain=jnp.stack(list(old3), axis=1), sigma=sigma),
                            jnp.stack(list(new3), axis=1), 0.0, dt, struts)[0]
        return stress.T

    f_as_is = jax.jit(as_is)
    args = tuple(jnp.asarray(a) for a in (old, sigma, new))
    jax.block_until_ready(f_as_is(*args))
    with swapped_math():
        f_vec = jax.jit(columns)
        args_vec = (jnp.asarray(old.T.copy()), args[1], jnp.asarray(new.T.copy()))
        jax.block_until_ready(f_vec(*args_vec))  # traced (and compiled) with the swap in place
    return f_as_is, args, f_vec, args_vec


def instruction_counts(dump_dir: Path) -> dict:
    """fusion object file -> (packed, scalar) double-precision vector/scalar instruction counts."""
    out = {}
    for o in sorted(dump_dir.glob("*jit_*.o")):
        if not re.search(r"jit_(as_is|columns)", o.name):
            continue
        asm = subprocess.run(["objdump", "-d", str(o)], capture_output=True, text=True, check=True).stdout
        packed = len(re.findall(r"\sv\w+pd\s+%[yz]mm", asm))
        scalar = len(re.findall(r"\sv\w+sd\s", asm))
        if packed + scalar:
            out[o.name.split("obj-file.")[-1].removesuffix("_kernel_module.o")
                + (" [as is]" if "as_is" in o.name else " [vectorizable]")] = (packed, scalar)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--struts", type=int, default=186_137, help="batch size (default: the 2e4-particle cube's)")
    ap.add_argument("--repeats", type=int, default=30, help="alternating timings, fastest kept (default: 30)")
    ap.add_argument("--dump", default=None, help="also count vector/scalar instructions per fusion, dumping to DIR")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    for name in ("struts", "repeats"):
        if getattr(args, name) < 1:
            ap.error(f"--{name} = {getattr(args, name)} must be >= 1")
    if args.dump:
        if shutil.which("objdump") is None:
            ap.error("--dump needs objdump (binutils) on PATH")
        dump = Path(args.dump)
        env = {**os.environ, "XLA_FLAGS": f"--xla_dump_to={dump}"}
        subprocess.run([sys.executable, __file__, "--struts", str(args.struts), "--repeats", "1"], env=env, check=True,
                       stdout=subprocess.DEVNULL)
        counts = instruction_counts(dump)
        print(f"{'fusion':<58}{'packed':>8}{'scalar':>8}")
        for k, (p, s) in counts.items():
            print(f"{k:<58}{p:>8}{s:>8}")
    f_as_is, a1, f_vec, a2 = compiled_variants(args.struts)
    s1, s2 = np.asarray(f_as_is(*a1)), np.asarray(f_vec(*a2)).T
    diff = float(np.max(np.abs(s1 - s2)) / np.max(np.abs(s1)))
    times = {"as_is": [], "vectorizable": []}
    for _ in range(args.repeats):
        for key, f, a in (("as_is", f_as_is, a1), ("vectorizable", f_vec, a2)):
            t = time.perf_counter()
            jax.block_until_ready(f(*a))
            times[key].append(time.perf_counter() - t)
    rec = {"struts": args.struts, "device": f"{jax.devices()[0].platform}: {jax.devices()[0].device_kind}",
           "as_is_s": min(times["as_is"]), "vectorizable_s": min(times["vectorizable"]),
           "speedup": min(times["as_is"]) / min(times["vectorizable"]), "max_relative_stress_difference": diff}
    if args.dump:
        rec["instructions"] = {k: {"packed": p, "scalar": s} for k, (p, s) in counts.items()}
    print(f"{args.struts} struts: as is {rec['as_is_s'] * 1e3:.2f} ms, vectorizable {rec['vectorizable_s'] * 1e3:.2f} ms "
          f"({rec['speedup']:.2f}x), stresses equal to {diff:.1e} (relative to the largest)")
    if args.json:
        Path(args.json).write_text(json.dumps(rec, indent=2) + "\n")
    return rec


if __name__ == "__main__":
    main()
