# Python tests: one ctest test per pytest file (they run in parallel), each
# under Debian's /usr/bin/python3 (it has vtkmodules) against the package in
# the build tree. JUnit reports let scripts/test.sh count individual tests.
file(GLOB facelinked_pytest_files CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.py")
foreach (file IN LISTS facelinked_pytest_files)
  get_filename_component(name "${file}" NAME_WE)
  add_test(NAME python.${name}
    COMMAND "${FACELINKED_SYSTEM_PYTHON}" -m pytest -q -p no:cacheprovider
      "--junitxml=${CMAKE_CURRENT_BINARY_DIR}/junit-${name}.xml" "${file}"
    WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}")
  set_tests_properties(python.${name} PROPERTIES
    ENVIRONMENT "PYTHONPATH=${FACELINKED_PYTHONPATH};FACELINKED_SHARED_DATA=${CMAKE_SOURCE_DIR}/../shared/data/public;FACELINKED_TEST_ORACLE=$<TARGET_FILE:FaceLinkedTestOracle>;FACELINKED_TEST_CACHE=${CMAKE_CURRENT_BINARY_DIR}/mesh-cache"
    TIMEOUT 1800)
  if (NOT FACELINKED_REQUIRE_EGL)
    set_tests_properties(python.${name} PROPERTIES SKIP_RETURN_CODE 125)
  endif ()
endforeach ()

# The mapper in an ordinary X window too (GLX on Xvfb), not only on EGL.
find_program(FACELINKED_XVFB_RUN xvfb-run)
if (FACELINKED_XVFB_RUN)
  add_test(NAME gl.xvfb_mapper
    COMMAND "${FACELINKED_XVFB_RUN}" -a -n 150 -s "-noreset -screen 0 1024x768x24"
      "${FACELINKED_SYSTEM_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/xvfb_mapper_check.py"
    WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}")
  set_tests_properties(gl.xvfb_mapper PROPERTIES
    ENVIRONMENT "PYTHONPATH=${FACELINKED_PYTHONPATH};FACELINKED_SHARED_DATA=${CMAKE_SOURCE_DIR}/../shared/data/public"
    TIMEOUT 600)
else ()
  facelinked_missing_test_tool(xvfb-run "gl.xvfb_mapper is")
endif ()

# Reduced versions of the benchmark and of the stability report (the full
# ones: python3 -m facelinked bench [--stability]): they assert their bounds
# and exit non-zero when one fails.
add_test(NAME bench.quick
  COMMAND "${FACELINKED_SYSTEM_PYTHON}" "${CMAKE_SOURCE_DIR}/benchmarks/bench.py" --quick
    --out "${CMAKE_CURRENT_BINARY_DIR}/bench-quick" --cache "${CMAKE_CURRENT_BINARY_DIR}/bench-cache"
  WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
add_test(NAME bench.stability_quick
  COMMAND "${FACELINKED_SYSTEM_PYTHON}" "${CMAKE_SOURCE_DIR}/benchmarks/bench.py" --stability --quick
    --out "${CMAKE_CURRENT_BINARY_DIR}/bench-quick"
  WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
set_tests_properties(bench.quick bench.stability_quick PROPERTIES
  ENVIRONMENT "PYTHONPATH=${FACELINKED_PYTHONPATH};FACELINKED_TEST_ORACLE=$<TARGET_FILE:FaceLinkedTestOracle>;FACELINKED_TEST_CACHE=${CMAKE_CURRENT_BINARY_DIR}/mesh-cache"
  TIMEOUT 900)
