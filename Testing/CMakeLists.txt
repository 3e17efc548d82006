add_subdirectory(Cxx)
if (FACELINKED_WRAP_PYTHON)
  add_subdirectory(Python)
endif ()
