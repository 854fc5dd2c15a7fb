"""The lattice commands: ``lattice build | elastic | export | import | run``."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ..spec.options import LATTICE, MODES
from .options import (
    _finish,
    _geometry_option,
    _out_option,
    _parameter_set,
    _params_options,
    _refine_option,
    add_test_options,
    integer,
)


def _lattice_commands(sub, names) -> None:
    """lattice build, elastic, export and import."""
    lat = sub.add_parser(
        "lattice", help="3D particle lattices: build, inspect, elastic check, Workbench files in and out"
    )
    lsub = lat.add_subparsers(dest="lattice_command", required=True)
    b = lsub.add_parser(
        "build",
        help="generate a specimen's lattice; print statistics, write VTK + JSON",
        description="Mix design -> particles (seeded try-and-reject placement) -> surface nodes -> Delaunay "
        "struts -> tessellated areas and masses. Writes DIR/lattice.vtu (particles and struts, for ParaView) "
        "and DIR/lattice.json (counts per size, surface nodes, struts, volumes, mass, timings).",
    )
    e = lsub.add_parser(
        "elastic",
        help="quasi-static elastic uniaxial test: macroscopic E and Poisson's ratio",
        description="Builds the lattice, assembles the elastic stiffness of the Elastic law (E0 of Eq 2 per strut, "
        "shear alpha E0) and solves a uniaxial test with laterally free ends. Writes DIR/elastic.json with E_MPa, "
        "nu, E0_MPa (mean strut modulus) and alpha.",
    )
    x = lsub.add_parser(
        "export",
        help="write a specimen's lattice as Chrono Workbench geometry files (Chrono, JAX-LDPM, FERIS, ParaView)",
        description="Writes DIR/NAME-data-nodes.dat, -data-particles.dat (diameter 0: a surface node), "
        "-data-tets.dat, -data-facets.dat (LDPM layout, 12 facets per tetrahedron), -data-facetsVertices.dat "
        "and -para-mesh.000.vtk (docs/lattices.md, Geometry in and out). Reading them back with "
        "'lattice import' gives the same lattice to round-off.",
    )
    x.add_argument("--format", default="workbench", choices=["workbench"], help="file layout (default: workbench)")
    x.add_argument("--name", default=None, help="file prefix inside DIR (default: the specimen's name)")
    x.add_argument(
        "--particles-scale",
        type=float,
        default=1.0,
        metavar="X",
        help="scale the specimen dimensions by X^(1/3): about X times the particles (default: 1)",
    )
    for q in (b, e, x):
        q.add_argument(
            "--specimen",
            default="prism",
            choices=names.specimens,
            help="prism: 60 x 60 x 240 mm (Dilger); notched: 100 x 40 x 100 mm with two 12.5 mm side "
            "notches (default: prism)",
        )
        q.add_argument("--mix", default=None, metavar="FILE", help="mix-design TOML (default: the Dilger mix)")
        q.add_argument("--seed", type=integer, default=0, help="placement seed (default: 0)")
        _out_option(q)
    im = lsub.add_parser(
        "import",
        help="read a Chrono Workbench geometry (LDPM or CSL facets): statistics, VTK + JSON",
        description="Reads PREFIX-data-nodes.dat, -data-particles.dat, -data-tets.dat, -data-facets.dat (19 "
        "columns LDPM or 24 CSL, with -data-edges.dat) and -data-facetsVertices.dat into a lattice: a strut per "
        "particle pair that shares facets, its area the facets' projected areas. Writes DIR/lattice.vtu and "
        "DIR/lattice.json as 'lattice build' does; 'lattice elastic --geometry PREFIX' and 'lattice run "
        "--geometry PREFIX' load it.",
    )
    im.add_argument(
        "prefix", metavar="PREFIX", help="the files' common prefix, e.g. DIR/NAME of DIR/NAME-data-nodes.dat"
    )
    im.add_argument("--format", default="workbench", choices=["workbench"], help="file layout (default: workbench)")
    im.add_argument("--mix", default=None, metavar="FILE", help="mix-design TOML for the density (default: Dilger)")
    _out_option(im)
    for q in (e,):
        _geometry_option(q)
    e.add_argument("--alpha", type=float, default=None, help="override alpha (-) of the parameter set")
    _params_options(e)
    _lattice_run_command(lsub, names)


def _lattice_run_command(lsub, names) -> None:
    """lattice run, a subcommand of ``lsub``."""
    rn = lsub.add_parser(
        "run",
        help="uniaxial lattice run with any law, with inertia (explicit) or without (quasistatic)",
        description="Held face z = 0, driven face z = L at a nominal strain rate. Writes DIR/results.csv "
        "(time_s, nominal_strain, gauge_strain, sigma_A_MPa, sigma_R_MPa, external_work_Nmm, elastic_energy_Nmm, "
        "kinetic_energy_Nmm, dissipated_energy_Nmm, damping_energy_Nmm, the equilibrium and platen columns "
        "docs/cli.md lists; notched: displacement_mm, load_N), "
        "DIR/meta.json, DIR/stress_strain.png and DIR/vtk/cracks_NNN.vtu (crack openings, ParaView). A strut "
        "that turns non-finite stops the run with its single-strut reproducer in DIR/failure/.",
    )
    rn.add_argument(
        "--mode",
        default=None,
        choices=list(MODES),
        help="loading mode; with it --rate is a magnitude (default: the sign of --rate)",
    )
    add_test_options(rn, LATTICE, names)
    _refine_option(rn)
    _params_options(rn)
    _out_option(rn)


def _lattice(args) -> int:
    from .. import registry
    from ..io import write_vtk
    from ..io.results import write_json
    from ..lattice import MixDesign

    if args.lattice_command == "run":
        print("cslbench: loading JAX and the lattice tools", file=sys.stderr, flush=True)
        from ..jobs.lattice import lattice_run

        # the test's declared fields are the command's options of the same names
        options = {name: getattr(args, name) for name in LATTICE}
        res = lattice_run(**options, mode=args.mode, params=_parameter_set(args), refine=args.refine, out=args.out)
        return _lattice_finish(args, res)
    from ..io.output import staged
    from ..io.workbench import read_workbench, write_workbench

    mix = MixDesign.from_toml(args.mix)
    if args.lattice_command == "export":
        from ..spec.build import placed_geometry

        data = placed_geometry(args.specimen, args.seed, args.particles_scale, mix=mix)[0]
        with staged(args.out) as out:
            names = [p.name for p in write_workbench(data, out / (args.name or args.specimen))]
        print(
            f"{data.n_aggregate} particles, {data.n_particles - data.n_aggregate} surface nodes, {len(data.ends)} "
            f"struts, {len(data.tets)} tetrahedra"
        )
        return _finish(args, names, None)
    if args.lattice_command == "import" or getattr(args, "geometry", None):
        data = read_workbench(args.prefix if args.lattice_command == "import" else args.geometry, mix=mix)
    else:
        data = registry.shape(args.specimen, "--specimen").build(args.seed, mix=mix)
    stats = data.statistics()
    if args.lattice_command in ("build", "import"):
        with staged(args.out) as out:
            write_vtk(data, out / "lattice.vtu")
            write_json(out / "lattice.json", stats)
        for key in (
            "particles",
            "particles_per_size",
            "surface_nodes",
            "struts",
            "struts_by_kind",
            "volume_mm3",
            "strut_volume_mm3",
            "aggregate_volume_fraction",
            "mass_t",
            "strut_length_mm",
        ):
            print(f"{key:>26}: {stats[key]}")
        return _finish(args, ["lattice.vtu", "lattice.json"], None)
    import materials

    from ..analysis import uniaxial_elastic
    from ..specimens import LatticeSpecimen

    ps = _parameter_set(args, **({} if args.alpha is None else {"csl.alpha": args.alpha}))
    spec = LatticeSpecimen.from_data(data)
    k = np.asarray(materials.Elastic(ps.csl).elastic_stiffness(spec.struts))
    res = uniaxial_elastic(data, k)
    res.update(
        {
            "alpha": ps.csl.alpha,
            "E0_MPa": float(k[:, 0].mean()),
            "seed": args.seed if args.geometry is None else None,
            "specimen": args.specimen if args.geometry is None else data.source,
            "lattice": {key: stats[key] for key in ("particles", "struts")},
        }
    )
    with staged(args.out) as out:
        write_json(out / "elastic.json", res)
    print(
        f"E = {res['E_MPa']:.0f} MPa, nu = {res['nu']:.4f} (alpha = {ps.csl.alpha:g}, mean E0 = {res['E0_MPa']:.0f} MPa)"
    )
    return _finish(args, ["elastic.json"], None)


def _lattice_finish(args, res) -> int:
    """The peak line and the success line of a lattice run written into ``args.out``."""
    d = res.data
    k = int(np.argmax(np.abs(d["sigma_A_MPa"])))
    print(
        f"peak |sigma_A| = {abs(d['sigma_A_MPa'].iloc[k]):.3f} MPa at gauge strain "
        f"{d['gauge_strain'].iloc[k]:.4g}" + (" (interrupted: the rows so far)" if res.meta["interrupted"] else "")
    )
    written = [str(p.relative_to(Path(args.out))) for p in res.written]
    return _finish(args, written, res.meta["interrupted_reason"], f"{len(d)} rows")
