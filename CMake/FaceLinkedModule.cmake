# The VTK module's build (run by vtk_module_build through the root
# CMakeLists.txt). Classes live in Filters/, IO/ and Rendering/; the core from
# Module/ is compiled in as the FaceLinkedCore object library.
set(classes
  Filters/vtkFaceLinkedGrid
  IO/vtkFaceLinkedXMLUnstructuredGridReader
  Rendering/vtkFaceLinkedEGLRenderWindow
  Rendering/vtkFaceLinkedRayTracer
  Rendering/vtkFaceLinkedReferenceRenderer
  Rendering/vtkFaceLinkedVolumeMapper)

# GLSL sources, embedded as C strings (named after their class).
# The fragment shader and its pieces (vtkFaceLinkedVolumeMapperFS.glsl lists
# them; the mapper substitutes them for its //VTK::FaceLinked:: tags).
set(shader_files
  Rendering/shaders/vtkFaceLinkedVolumeMapperFS.glsl
  Rendering/shaders/vtkFaceLinkedStructureFS.glsl
  Rendering/shaders/vtkFaceLinkedPolygonFS.glsl
  Rendering/shaders/vtkFaceLinkedEntriesFS.glsl
  Rendering/shaders/vtkFaceLinkedOpticsFS.glsl
  Rendering/shaders/vtkFaceLinkedMeanValueFS.glsl
  Rendering/shaders/vtkFaceLinkedWalkFS.glsl)
set(shader_sources)
set(shader_headers)
foreach (shader_file IN LISTS shader_files)
  vtk_encode_string(
    INPUT         "${shader_file}"
    EXPORT_HEADER "FaceLinkedVTKModule.h"
    EXPORT_SYMBOL "FACELINKEDVTK_NO_EXPORT"
    HEADER_OUTPUT header
    SOURCE_OUTPUT source)
  list(APPEND shader_sources "${source}")
  list(APPEND shader_headers "${header}")
endforeach ()

vtk_module_add_module(FaceLinked::FaceLinkedVTK
  CLASSES ${classes}
  SOURCES Filters/vtkFaceLinkedStructureArrays.cxx Rendering/vtkFaceLinkedRenderChecks.cxx Rendering/vtkFaceLinkedTransferFunction.cxx ${shader_sources} $<TARGET_OBJECTS:FaceLinkedCore>
  PRIVATE_HEADERS Filters/vtkFaceLinkedStructureArrays.h Rendering/vtkFaceLinkedRenderChecks.h Rendering/vtkFaceLinkedTransferFunction.h ${shader_headers})
vtk_module_include(FaceLinked::FaceLinkedVTK
  PUBLIC
    "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/Filters>"
    "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/IO>"
    "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/Rendering>")
get_target_property(facelinked_core_includes FaceLinkedCore INTERFACE_INCLUDE_DIRECTORIES)
vtk_module_include(FaceLinked::FaceLinkedVTK PRIVATE "$<BUILD_INTERFACE:${facelinked_core_includes}>")
if (TARGET glm::glm)
  vtk_module_link(FaceLinked::FaceLinkedVTK PRIVATE $<BUILD_INTERFACE:glm::glm>)
endif ()
# Headless rendering: EGL, found by the driver (find_package(OpenGL COMPONENTS EGL)).
vtk_module_link(FaceLinked::FaceLinkedVTK PRIVATE OpenGL::EGL)
# The XML readers switch libexpat's reparse deferral off through a weak
# reference (IO/vtkFaceLinkedXMLUnstructuredGridReader.cxx): link the libexpat
# that VTK's XML parser uses.
vtk_module_link(FaceLinked::FaceLinkedVTK PRIVATE EXPAT::EXPAT)
