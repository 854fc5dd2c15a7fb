"""3D particle lattices, geometry only: mix design -> particles -> Delaunay struts ->
tessellated areas and masses, and the paper's specimen shapes.

What moves (the specimen), what loads it (protocols) and what is measured (analysis)
live in ``cslbench.specimens``, ``cslbench.protocols`` and ``cslbench.analysis``.
"""

from .build import LatticeData as LatticeData
from .build import build_lattice as build_lattice
from .build import face_nodes as face_nodes
from .geometry import PlacementError as PlacementError
from .geometry import Shape as Shape
from .geometry import place_particles as place_particles
from .geometry import strut_frames as strut_frames
from .geometry import surface_nodes as surface_nodes
from .mix import MixDesign as MixDesign
from .shapes import GAUGE_LENGTH_MM as GAUGE_LENGTH_MM
from .shapes import NOTCHED_SIZE_MM as NOTCHED_SIZE_MM
from .shapes import PRISM_SIZE_MM as PRISM_SIZE_MM
from .shapes import notched as notched
from .shapes import prism as prism
