# Python tests run with Debian's /usr/bin/python3 (it has vtkmodules) and
# pytest, against the package in the build tree.
find_program(FACELINKED_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME python.pytest
  COMMAND "${FACELINKED_SYSTEM_PYTHON}" -m pytest -q -p no:cacheprovider "${CMAKE_CURRENT_SOURCE_DIR}"
  WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}")
set_tests_properties(python.pytest PROPERTIES
  ENVIRONMENT "PYTHONPATH=${FACELINKED_PYTHONPATH};FACELINKED_SHARED_DATA=${CMAKE_SOURCE_DIR}/../shared/data/public"
  TIMEOUT 1800)
