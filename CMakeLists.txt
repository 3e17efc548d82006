# FaceLinked: face-linked raycasting of polyhedral unstructured grids.
#
# This file has two roles:
#  - run as the top-level project (`cmake -S .`), it is the driver: it finds
#    VTK (ParaView 5.11's, or a standalone VTK >= 9.1), scans the root
#    vtk.module, builds the module, its Python wrapping and the tests;
#  - processed again by vtk_module_build(), it is the module's own build file
#    (the branch under FACELINKED_MODULE_PASS).
# vtk_module_build() add_subdirectory()s the folder holding vtk.module. That
# folder is this one, whose binary directory the driver already uses, so the
# driver scans vtk.module through a link to this folder placed in the build
# tree: the module pass then gets a binary directory of its own.
cmake_minimum_required(VERSION 3.16)

if (FACELINKED_MODULE_PASS)
  include("${CMAKE_CURRENT_SOURCE_DIR}/CMake/FaceLinkedModule.cmake")
  return()
endif ()

project(FaceLinked VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if (NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif ()

option(FACELINKED_BUILD_TESTING "Build the tests" ON)
option(FACELINKED_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FACELINKED_WRAP_PYTHON "Build the Python package 'facelinked'" ON)
# The EGL and GPU tests skip (ctest code 125) where no EGL context can be
# made. scripts/test.sh turns this on: there Mesa's EGL is installed, so a
# missing context is a failure, not a reason to skip.
option(FACELINKED_REQUIRE_EGL "Fail, rather than skip, the GPU tests when no EGL context exists" OFF)
# Tests that need xvfb-run, pvbatch, mpiexec, the ParaView GUI or ParaView
# itself are registered only where CMake finds the tool. Elsewhere CMake
# warns, naming the tests left out; with this option (scripts/test.sh, which
# installs every tool, turns it on) each missing tool is a failing test
# instead, so that no test vanishes from the count.
option(FACELINKED_REQUIRE_TEST_TOOLS "Register a failing test for each test tool CMake does not find" OFF)

include(GNUInstallDirs)

# ParaView's VTK links MPI (C) and Python; finding them first with named
# components avoids pulling in Qt and fixes "link interface of VTK::mpi".
find_package(MPI COMPONENTS C)
# vtkmodules (and mpi4py) belong to Debian's /usr/bin/python3, not to any
# other python3 on PATH.
if (NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif ()
find_package(Python3 3.9 COMPONENTS Interpreter Development.Module)
# VTK::RenderingOpenGL2's config needs GLEW::GLEW to exist; the headless
# window needs EGL.
find_package(GLEW REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS EGL)
# The XML readers switch reparse deferral off in the libexpat VTK uses.
find_package(EXPAT REQUIRED)
find_package(glm CONFIG QUIET)
if (NOT glm_FOUND)
  find_path(GLM_INCLUDE_DIR glm/glm.hpp REQUIRED)
endif ()

set(facelinked_vtk_components
  CommonCore CommonDataModel CommonExecutionModel CommonMath CommonSystem IOXML IOXMLParser
  RenderingCore RenderingOpenGL2 RenderingVolume)
set(facelinked_vtk_test_components
  IOLegacy FiltersCore FiltersGeneral FiltersGeometry FiltersModeling FiltersSources
  TestingCore)
if (FACELINKED_WRAP_PYTHON)
  list(APPEND facelinked_vtk_components Python WrappingPythonCore)
endif ()
# Prefer ParaView's VTK (one build then serves VTK programs, Python and the
# ParaView plugin); fall back to a standalone VTK. Naming ParaView components
# keeps its config from requiring every optional dependency (HDF5, Qt, ...).
option(FACELINKED_USE_PARAVIEW "Build against ParaView's VTK when ParaView is found" ON)
if (FACELINKED_USE_PARAVIEW)
  find_package(ParaView QUIET COMPONENTS RemotingViews)
endif ()
if (ParaView_FOUND)
  message(STATUS "FaceLinked: building against ParaView ${ParaView_VERSION}'s VTK")
endif ()
find_package(VTK 9.1 REQUIRED COMPONENTS
  ${facelinked_vtk_components} ${facelinked_vtk_test_components})

if (FACELINKED_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif ()

# The VTK-free core, built once as an object library: linked into the VTK
# module and into the core's own tests.
add_subdirectory(Module)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
# Installed libraries find each other and VTK without LD_LIBRARY_PATH.
set(CMAKE_INSTALL_RPATH "$ORIGIN")
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)

set(facelinked_module_link "${CMAKE_BINARY_DIR}/FaceLinkedModuleSource")
file(CREATE_LINK "${CMAKE_CURRENT_SOURCE_DIR}" "${facelinked_module_link}" SYMBOLIC)
vtk_module_scan(
  MODULE_FILES "${facelinked_module_link}/vtk.module"
  REQUEST_MODULES FaceLinked::FaceLinkedVTK
  PROVIDES_MODULES facelinked_modules
  ENABLE_TESTS OFF)
set(FACELINKED_MODULE_PASS ON)
set(FACELINKED_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
set(BUILD_SHARED_LIBS ON)
vtk_module_build(
  MODULES ${facelinked_modules}
  INSTALL_EXPORT FaceLinked
  INSTALL_HEADERS OFF
  CMAKE_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/facelinked")
unset(FACELINKED_MODULE_PASS)

# libexpat's reparse deferral (CVE-2023-52425 fix) breaks VTK 9.2's reading
# of appended XML data in every process that reads it. FaceLinked's readers
# fix it in-process; for ParaView, which FaceLinked cannot change from
# inside, this LD_PRELOAD library fixes every parser of a process, and the
# launchers below preload it (IO/FaceLinkedExpatFix.c says more).
add_library(FaceLinkedExpatFix SHARED IO/FaceLinkedExpatFix.c)
target_link_libraries(FaceLinkedExpatFix PRIVATE ${CMAKE_DL_LIBS})
install(TARGETS FaceLinkedExpatFix LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}")

# The ParaView plugin: the representation module (Plugin/Representation,
# the only code that includes ParaView headers) and paraview_add_plugin,
# which client-server wraps the already built FaceLinked module and the
# representation and processes the server-manager XML.
option(FACELINKED_BUILD_PARAVIEW_PLUGIN "Build the ParaView plugin when ParaView is found" ON)
if (ParaView_FOUND AND FACELINKED_BUILD_PARAVIEW_PLUGIN)
  vtk_module_scan(
    MODULE_FILES "${facelinked_module_link}/Plugin/Representation/vtk.module"
    REQUEST_MODULES FaceLinked::ParaViewRepresentation
    PROVIDES_MODULES facelinked_pv_modules
    ENABLE_TESTS OFF)
  vtk_module_build(
    MODULES ${facelinked_pv_modules}
    PACKAGE FaceLinkedParaView
    INSTALL_EXPORT FaceLinkedParaView
    INSTALL_HEADERS OFF
    CMAKE_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/facelinked")
  paraview_plugin_scan(
    PLUGIN_FILES "${CMAKE_CURRENT_SOURCE_DIR}/Plugin/paraview.plugin"
    PROVIDES_PLUGINS facelinked_plugins
    ENABLE_BY_DEFAULT ON)
  set(FACELINKED_PLUGIN_SUBDIRECTORY "paraview-${ParaView_VERSION_MAJOR}.${ParaView_VERSION_MINOR}/plugins")
  # The installed plugin (<libdir>/<subdir>/FaceLinked/) finds the module
  # libraries in <libdir>.
  list(APPEND CMAKE_INSTALL_RPATH "$ORIGIN/../../..")
  paraview_plugin_build(
    PLUGINS ${facelinked_plugins}
    RUNTIME_DESTINATION "${CMAKE_INSTALL_BINDIR}"
    LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
    LIBRARY_SUBDIRECTORY "${FACELINKED_PLUGIN_SUBDIRECTORY}"
    TARGET FaceLinked::paraview_plugins)
  set(FACELINKED_PLUGIN_FILE
    "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/${FACELINKED_PLUGIN_SUBDIRECTORY}/FaceLinked/FaceLinked.so")
  # Launchers: ParaView's programs with the parser fix preloaded and the
  # plugin on PV_PLUGIN_PATH (ParaView loads it at start-up). One set for the
  # build tree (the tests), one for the installed tree.
  set(FACELINKED_LAUNCHERS)
  foreach (tool IN ITEMS paraview pvbatch pvpython pvserver)
    set(FACELINKED_TOOL "${tool}")
    set(FACELINKED_PRELOAD "$<TARGET_FILE:FaceLinkedExpatFix>")
    set(FACELINKED_PLUGIN_DIR
      "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/${FACELINKED_PLUGIN_SUBDIRECTORY}/FaceLinked")
    configure_file(Plugin/facelinked-launcher.in "${CMAKE_BINARY_DIR}/launcher-${tool}.in" @ONLY)
    file(GENERATE OUTPUT "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}/facelinked-${tool}"
      INPUT "${CMAKE_BINARY_DIR}/launcher-${tool}.in"
      FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
        WORLD_READ WORLD_EXECUTE)
    set(FACELINKED_PRELOAD
      "${CMAKE_INSTALL_FULL_LIBDIR}/$<TARGET_FILE_NAME:FaceLinkedExpatFix>")
    set(FACELINKED_PLUGIN_DIR "${CMAKE_INSTALL_FULL_LIBDIR}/${FACELINKED_PLUGIN_SUBDIRECTORY}/FaceLinked")
    configure_file(Plugin/facelinked-launcher.in "${CMAKE_BINARY_DIR}/install-launcher-${tool}.in" @ONLY)
    file(GENERATE OUTPUT "${CMAKE_BINARY_DIR}/install-launchers/facelinked-${tool}"
      INPUT "${CMAKE_BINARY_DIR}/install-launcher-${tool}.in")
    install(PROGRAMS "${CMAKE_BINARY_DIR}/install-launchers/facelinked-${tool}"
      DESTINATION "${CMAKE_INSTALL_BINDIR}")
    list(APPEND FACELINKED_LAUNCHERS "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}/facelinked-${tool}")
  endforeach ()
endif ()

# Python: the wrapped classes plus the pure-Python package (CLI, helpers,
# the embedded default dataset). Installed where Debian's /usr/bin/python3
# looks (/usr/local/lib/python3.X/dist-packages for the default prefix).
if (FACELINKED_WRAP_PYTHON)
  set(FACELINKED_PYTHON_DESTINATION
    "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where the facelinked Python package goes, relative to the prefix")
  if (CMAKE_INSTALL_PREFIX STREQUAL "/usr/local")
    set(FACELINKED_PYTHON_DESTINATION
      "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
      CACHE STRING "" FORCE)
  endif ()
  vtk_module_wrap_python(
    MODULES ${facelinked_modules}
    PYTHON_PACKAGE facelinked
    MODULE_DESTINATION "${FACELINKED_PYTHON_DESTINATION}"
    LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
    INSTALL_HEADERS OFF
    BUILD_STATIC OFF
    TARGET FaceLinked::PythonModules)
  # The extension module sits in <prefix>/<python dest>/facelinked; find
  # libFaceLinked in <prefix>/<libdir>.
  file(RELATIVE_PATH facelinked_py_to_lib
    "/prefix/${FACELINKED_PYTHON_DESTINATION}/facelinked" "/prefix/${CMAKE_INSTALL_LIBDIR}")
  set_target_properties(FaceLinkedVTKPython PROPERTIES
    INSTALL_RPATH "$ORIGIN/${facelinked_py_to_lib}"
    BUILD_RPATH "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
  set(facelinked_python_build_dir "${CMAKE_BINARY_DIR}/${FACELINKED_PYTHON_DESTINATION}/facelinked")
  file(GLOB facelinked_python_files RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}/Python/facelinked"
    CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/Python/facelinked/*.py"
    "${CMAKE_CURRENT_SOURCE_DIR}/Python/facelinked/data/*")
  set(facelinked_python_outputs)
  foreach (f IN LISTS facelinked_python_files)
    add_custom_command(
      OUTPUT "${facelinked_python_build_dir}/${f}"
      COMMAND "${CMAKE_COMMAND}" -E copy_if_different
        "${CMAKE_CURRENT_SOURCE_DIR}/Python/facelinked/${f}" "${facelinked_python_build_dir}/${f}"
      DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/Python/facelinked/${f}")
    list(APPEND facelinked_python_outputs "${facelinked_python_build_dir}/${f}")
    get_filename_component(d "${f}" DIRECTORY)
    install(FILES "${CMAKE_CURRENT_SOURCE_DIR}/Python/facelinked/${f}"
      DESTINATION "${FACELINKED_PYTHON_DESTINATION}/facelinked/${d}")
  endforeach ()
  # Where the source tree is: `python3 -m facelinked bench` runs
  # benchmarks/bench.py from it (its dataset generators live in Testing/).
  file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/facelinked_paths.py.in"
    "# Written by CMake: the source tree this package was built from.\n"
    "SOURCE_DIR = \"@CMAKE_CURRENT_SOURCE_DIR@\"\n")
  configure_file("${CMAKE_CURRENT_BINARY_DIR}/facelinked_paths.py.in"
    "${facelinked_python_build_dir}/_paths.py" @ONLY)
  install(FILES "${facelinked_python_build_dir}/_paths.py"
    DESTINATION "${FACELINKED_PYTHON_DESTINATION}/facelinked")
  add_custom_target(facelinked_python_sources ALL DEPENDS ${facelinked_python_outputs})
  set(FACELINKED_PYTHONPATH "${CMAKE_BINARY_DIR}/${FACELINKED_PYTHON_DESTINATION}")
endif ()

if (FACELINKED_BUILD_TESTING)
  enable_testing()
  add_subdirectory(Testing)
endif ()
