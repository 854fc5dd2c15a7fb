"""3D particle lattices: mix design -> particles -> Delaunay struts -> tessellated areas."""

from .elastic import stiffness_matrix, uniaxial_elastic
from .geometry import PlacementError, Shape, place_particles, surface_nodes
from .lattice import LatticeData, LatticeSpecimen, StrutBlock, build_lattice
from .mix import MixDesign
from .specimens import (face_nodes, gauge_strain, load_displacement, nominal_stresses, notched, prism,
                        supports)
from .vtk import write_vtk

__all__ = ["LatticeData", "LatticeSpecimen", "MixDesign", "PlacementError", "Shape", "StrutBlock", "build_lattice",
           "face_nodes", "gauge_strain", "load_displacement", "nominal_stresses", "supports", "notched", "place_particles", "prism", "stiffness_matrix", "surface_nodes",
           "uniaxial_elastic", "write_vtk"]
