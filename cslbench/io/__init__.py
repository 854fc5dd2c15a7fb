"""Writers and readers: run results (CSV + JSON), VTK files, single-strut failure reproducers."""

from .reproducer import read_reproducer as read_reproducer
from .results import Result as Result
from .vtk import write_vtk as write_vtk
