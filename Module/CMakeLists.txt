# The VTK-free core: data structure, builder, validator, CPU traversal and the
# reference optical model. C++17 and GLM only.
add_library(FaceLinkedCore OBJECT
  FaceLinkedStructure.cxx
  FaceLinkedTraversal.cxx
  FaceLinkedGPULayout.cxx
  FaceLinkedFloatTracer.cxx
  FaceLinkedConstants.cxx
  EmissionAbsorption.cxx
  PreIntegration.cxx)
target_include_directories(FaceLinkedCore PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
if (TARGET glm::glm)
  target_link_libraries(FaceLinkedCore PUBLIC glm::glm)
else ()
  target_include_directories(FaceLinkedCore SYSTEM PUBLIC "${GLM_INCLUDE_DIR}")
endif ()
set_target_properties(FaceLinkedCore PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(FaceLinkedCore PRIVATE -Wall -Wextra)
