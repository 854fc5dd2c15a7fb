"""The elastic solve that every ``stepped`` iteration makes, at the paper's prism size.

    python benchmarks/stepped_solve.py [--seed 0] [--solves 10] [--json FILE]

``SteppedRelaxation`` applies the factorised elastic stiffness K of the free DOFs once per
iteration (v <- momentum v - K^-1 r).  This builds the paper's 60 x 60 x 240 mm prism (Dilger
mix, compression supports), factorises its K with SuperLU under the fill-reducing orderings
scipy offers (the integrator uses the default, COLAMD) and a geometric nested dissection of
the particles (recursive median bisection, separators last), and reports for each: factor
time, nonzeros of L + U, time per solve (fastest of ``--solves``) and the solve's relative
residual.  The solve streams L and U once, so its time follows their nonzeros.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import materials
from cslbench.lattice import LatticeSpecimen
from cslbench.lattice.loading import uniaxial
from cslbench.lattice.specimens import prism


def nested_dissection(graph, xyz, leaf: int = 16) -> np.ndarray:
    """Order of the nodes of ``graph`` (sparse, symmetric pattern) with coordinates ``xyz``:
    split at the median of the longest extent, the left nodes touching the right half form
    the separator; both halves recursively, then the separator."""
    graph = sp.csr_matrix(graph, dtype=float)
    n = graph.shape[0]
    order = []

    def split(idx):
        if idx.size <= leaf:
            order.append(idx)
            return
        pts = xyz[idx]
        axis = int(np.argmax(np.ptp(pts, axis=0)))
        left = pts[:, axis] < np.median(pts[:, axis])
        lo, hi = idx[left], idx[~left]
        in_hi = np.zeros(n)
        in_hi[hi] = 1.0
        touches = (graph[lo] @ in_hi) > 0
        split(lo[~touches])
        split(hi)
        order.append(lo[touches])

    split(np.arange(n))
    return np.concatenate(order)


def compare(seed=0, solves=10):
    law = materials.RateCSL(materials.load_parameters().csl)
    data = prism(seed)
    spec = LatticeSpecimen.from_data(data)
    K = spec.stiffness_matrix(np.asarray(law.elastic_stiffness(spec.struts))).tocsc()
    load = uniaxial(data, -1e-6, 1.0)
    presc = np.asarray(load.prescribed)
    pdof = 6 * presc[:, 0] + presc[:, 1]
    free = np.setdiff1d(np.arange(K.shape[0]), pdof)
    Kf = K[free][:, free].tocsc()
    b = np.random.default_rng(0).normal(size=free.size)
    # nested dissection on the particle graph, each particle's 6 DOFs kept together
    node = free // 6
    nodes, where = np.unique(node, return_inverse=True)
    P = sp.csr_matrix((np.ones(free.size), (where, np.arange(free.size))), shape=(nodes.size, free.size))
    rank = np.empty(nodes.size, int)
    rank[nested_dissection(P @ (Kf != 0).astype(float) @ P.T, np.asarray(data.positions)[nodes])] = np.arange(nodes.size)
    nd = np.lexsort((np.arange(free.size), rank[where]))
    symmetric = dict(diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
    cases = [("COLAMD (the integrator's)", None, {}),
             ("MMD_AT_PLUS_A, symmetric mode", None, dict(permc_spec="MMD_AT_PLUS_A", **symmetric)),
             ("nested dissection, symmetric mode", nd, dict(permc_spec="NATURAL", **symmetric))]
    rows = []
    for name, perm, kw in cases:
        A = Kf if perm is None else Kf[perm][:, perm].tocsc()
        rhs = b if perm is None else b[perm]
        t = time.perf_counter()
        lu = spla.splu(A, **kw)
        t_factor = time.perf_counter() - t
        best = np.inf
        for _ in range(solves):
            t = time.perf_counter()
            x = lu.solve(rhs)
            best = min(best, time.perf_counter() - t)
        rows.append({"ordering": name, "factor_s": t_factor, "nnz_LU": int(lu.L.nnz + lu.U.nnz), "solve_s": best,
                     "relative_residual": float(np.abs(A @ x - rhs).max() / np.abs(rhs).max())})
    return {"particles": int(data.n_aggregate), "nodes": int(data.n_particles), "free_dofs": int(free.size),
            "nnz_K": int(Kf.nnz), "rows": rows}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--solves", type=int, default=10)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    rec = compare(args.seed, args.solves)
    print(f"paper prism, seed {args.seed}: {rec['particles']} particles, {rec['nodes']} nodes, {rec['free_dofs']} free "
          f"DOFs, nnz(K) {rec['nnz_K']}")
    print(f"{'ordering':<36}{'factor s':>9}{'nnz(L+U)':>11}{'solve ms':>10}{'residual':>10}")
    for r in rec["rows"]:
        print(f"{r['ordering']:<36}{r['factor_s']:>9.2f}{r['nnz_LU']:>11.3e}{r['solve_s'] * 1e3:>10.1f}"
              f"{r['relative_residual']:>10.1e}")
    if args.json:
        Path(args.json).write_text(json.dumps(rec, indent=2) + "\n")
    return rec


if __name__ == "__main__":
    sys.exit(main() and 0)
