"""FaceLinked: face-linked raycasting of polyhedral unstructured grids.

The VTK classes (vtkFaceLinkedGrid, vtkFaceLinkedRayTracer,
vtkFaceLinkedReferenceRenderer, vtkFaceLinkedVolumeMapper,
vtkFaceLinkedEGLRenderWindow and the XML readers) come from the wrapped C++
module. facelinked.read_mesh(path) reads users' meshes (.vtu in any
encoding, .pvtu, legacy .vtk, OpenFOAM cases); the helpers in
facelinked.scene and the command line (python3 -m facelinked) are plain
Python on top of them.
"""

# The wrapped module links against these VTK modules; importing them first
# registers their Python types so that arguments convert.
import vtkmodules.vtkCommonCore  # noqa: F401
import vtkmodules.vtkCommonDataModel  # noqa: F401
import vtkmodules.vtkCommonExecutionModel  # noqa: F401
import vtkmodules.vtkRenderingCore  # noqa: F401
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
import vtkmodules.vtkRenderingVolume  # noqa: F401

from .FaceLinkedVTK import (  # noqa: F401
    vtkFaceLinkedEGLRenderWindow,
    vtkFaceLinkedGrid,
    vtkFaceLinkedRayTracer,
    vtkFaceLinkedReferenceRenderer,
    vtkFaceLinkedVolumeMapper,
    vtkFaceLinkedXMLUnstructuredGridReader,
)
from .reading import MeshError, read_mesh  # noqa: F401  (the reading function for users' files)

import os as _os

#: The embedded default dataset: Debian's OpenFOAM flange tutorial turned into
#: polyhedra by polyDualMesh, with the laplacianFoam temperature T (see
#: Testing/Data/generate/make_flange.sh).
DEFAULT_DATASET = _os.path.join(_os.path.dirname(__file__), "data", "flange.vtu")

__version__ = "0.1.0"
