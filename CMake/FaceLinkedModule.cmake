# The VTK module's build (run by vtk_module_build through the root
# CMakeLists.txt). Classes live in Filters/ and Rendering/; the core from
# Module/ is compiled in as the FaceLinkedCore object library.
set(classes
  Filters/vtkFaceLinkedGrid
  Rendering/vtkFaceLinkedEGLRenderWindow
  Rendering/vtkFaceLinkedRayTracer
  Rendering/vtkFaceLinkedReferenceRenderer)

vtk_module_add_module(FaceLinked::FaceLinked
  CLASSES ${classes}
  SOURCES Filters/vtkFaceLinkedStructureArrays.cxx $<TARGET_OBJECTS:FaceLinkedCore>
  PRIVATE_HEADERS Filters/vtkFaceLinkedStructureArrays.h)
vtk_module_include(FaceLinked::FaceLinked
  PUBLIC
    "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/Filters>"
    "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/Rendering>")
get_target_property(facelinked_core_includes FaceLinkedCore INTERFACE_INCLUDE_DIRECTORIES)
vtk_module_include(FaceLinked::FaceLinked PRIVATE "$<BUILD_INTERFACE:${facelinked_core_includes}>")
if (TARGET glm::glm)
  vtk_module_link(FaceLinked::FaceLinked PRIVATE $<BUILD_INTERFACE:glm::glm>)
endif ()
# Headless rendering: EGL, found by the driver (find_package(OpenGL COMPONENTS EGL)).
vtk_module_link(FaceLinked::FaceLinked PRIVATE OpenGL::EGL)
