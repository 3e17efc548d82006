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

# Headless rendering (EGL), tests gl.NAME: with no X display; skipped with
# code 125 where no EGL context exists (unless FACELINKED_REQUIRE_EGL).
function (facelinked_gl_test name)
  add_executable(${name} ${name}.cxx)
  target_link_libraries(${name} PRIVATE FaceLinked::FaceLinkedVTK VTK::RenderingOpenGL2 ${ARGN})
  vtk_module_autoinit(TARGETS ${name} MODULES VTK::RenderingOpenGL2)
  add_test(NAME gl.${name} COMMAND ${name})
  set_tests_properties(gl.${name} PROPERTIES ENVIRONMENT "DISPLAY=")
  if (NOT FACELINKED_REQUIRE_EGL)
    set_tests_properties(gl.${name} PROPERTIES SKIP_RETURN_CODE 125)
  endif ()
endfunction ()
facelinked_gl_test(TestFaceLinkedEGLRenderWindow VTK::FiltersSources VTK::RenderingCore)
# The CPU reference renderer and the GPU mapper in C++, for the sanitizer
# build (which has no Python): closed forms in every mode.
facelinked_gl_test(TestFaceLinkedRenderers VTK::RenderingCore VTK::CommonDataModel VTK::CommonCore)

# The chord oracle of the Python tests and the stability report (loaded with
# ctypes by fltest.py): brute force over the triangulated boundary, sharing
# no code with the walk it judges.
find_package(Threads REQUIRED)
add_library(FaceLinkedTestOracle SHARED FaceLinkedTestOracle.cxx)
target_link_libraries(FaceLinkedTestOracle PRIVATE Threads::Threads)
target_compile_options(FaceLinkedTestOracle PRIVATE -O3)
