# Core tests: plain C++ against the VTK-free core (no VTK at all).
foreach (t TestFaceLinkedCore TestFaceLinkedTraversal TestFaceLinkedOptics)
  add_executable(${t} ${t}.cxx $<TARGET_OBJECTS:FaceLinkedCore>)
  target_link_libraries(${t} PRIVATE FaceLinkedCore)
  add_test(NAME core.${t} COMMAND ${t})
endforeach ()

# VTK-level tests of the filter and tracer (C++).
add_executable(TestFaceLinkedGridFilter TestFaceLinkedGridFilter.cxx)
target_link_libraries(TestFaceLinkedGridFilter PRIVATE
  FaceLinked::FaceLinkedVTK VTK::IOXML VTK::IOLegacy VTK::FiltersCore VTK::FiltersGeometry
  VTK::CommonDataModel VTK::CommonCore VTK::FiltersGeneral VTK::RenderingCore)
add_test(NAME vtk.TestFaceLinkedGridFilter
  COMMAND TestFaceLinkedGridFilter "${CMAKE_SOURCE_DIR}/../shared/data/public"
  WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")

# Headless rendering (EGL): skipped with code 125 where no EGL context exists.
add_executable(TestFaceLinkedEGLRenderWindow TestFaceLinkedEGLRenderWindow.cxx)
target_link_libraries(TestFaceLinkedEGLRenderWindow PRIVATE
  FaceLinked::FaceLinkedVTK VTK::RenderingOpenGL2 VTK::FiltersSources VTK::RenderingCore)
vtk_module_autoinit(TARGETS TestFaceLinkedEGLRenderWindow MODULES VTK::RenderingOpenGL2)
add_test(NAME gl.TestFaceLinkedEGLRenderWindow COMMAND TestFaceLinkedEGLRenderWindow)
set_tests_properties(gl.TestFaceLinkedEGLRenderWindow PROPERTIES ENVIRONMENT "DISPLAY=")
if (NOT FACELINKED_REQUIRE_EGL)
  set_tests_properties(gl.TestFaceLinkedEGLRenderWindow PROPERTIES SKIP_RETURN_CODE 125)
endif ()

# The chord oracle of the Python tests and the stability report (loaded with
# ctypes by fltest.py): brute force over the triangulated boundary, sharing
# no code with the walk it judges.
find_package(Threads REQUIRED)
add_library(FaceLinkedTestOracle SHARED FaceLinkedTestOracle.cxx)
target_link_libraries(FaceLinkedTestOracle PRIVATE Threads::Threads)
target_compile_options(FaceLinkedTestOracle PRIVATE -O3)

# The CPU reference renderer and the GPU mapper in C++, for the sanitizer
# build (which has no Python): closed forms in every mode.
add_executable(TestFaceLinkedRenderers TestFaceLinkedRenderers.cxx)
target_link_libraries(TestFaceLinkedRenderers PRIVATE
  FaceLinked::FaceLinkedVTK VTK::RenderingOpenGL2 VTK::RenderingCore VTK::CommonDataModel VTK::CommonCore)
vtk_module_autoinit(TARGETS TestFaceLinkedRenderers MODULES VTK::RenderingOpenGL2)
add_test(NAME gl.TestFaceLinkedRenderers COMMAND TestFaceLinkedRenderers)
set_tests_properties(gl.TestFaceLinkedRenderers PROPERTIES ENVIRONMENT "DISPLAY=")
if (NOT FACELINKED_REQUIRE_EGL)
  set_tests_properties(gl.TestFaceLinkedRenderers PROPERTIES SKIP_RETURN_CODE 125)
endif ()
