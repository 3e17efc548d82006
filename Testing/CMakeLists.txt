# A test tool CMake did not find: the tests that need it are not
# registered. Warn, or with FACELINKED_REQUIRE_TEST_TOOLS register a test
# missing.<tool> that fails and says which tests are left out.
function(facelinked_missing_test_tool tool tests)
  set(text "${tool} was not found when CMake configured: ${tests} not registered")
  if (FACELINKED_REQUIRE_TEST_TOOLS)
    add_test(NAME missing.${tool} COMMAND sh -c "echo '${text}'; exit 1")
  else ()
    message(WARNING "${text}")
  endif ()
endfunction()

# Debian's /usr/bin/python3: it has vtkmodules (the Python tests, the
# benchmarks' reduced runs).
find_program(FACELINKED_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)

add_subdirectory(Cxx)
if (FACELINKED_WRAP_PYTHON)
  add_subdirectory(Python)
endif ()
if (ParaView_FOUND AND FACELINKED_BUILD_PARAVIEW_PLUGIN)
  add_subdirectory(ParaView)
elseif (NOT ParaView_FOUND)
  facelinked_missing_test_tool(ParaView "the paraview.* tests are")
endif ()
