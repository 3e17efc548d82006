# ParaView plugin checks: pvbatch on 1, 2 and 4 MPI ranks (the grid
# partitioned by RedistributeDataSet), each image against the same baseline:
# the distributed images must match the 1-rank one.
find_program(FACELINKED_PVBATCH pvbatch)
find_program(FACELINKED_MPIEXEC mpiexec)
if (NOT FACELINKED_PVBATCH)
  facelinked_missing_test_tool(pvbatch "paraview.plugin_np*, paraview.pvserver_np* and paraview.inputs_np* are")
endif ()
if (NOT FACELINKED_MPIEXEC)
  facelinked_missing_test_tool(mpiexec "the paraview.*_np2 and _np4 tests are")
endif ()
if (FACELINKED_PVBATCH AND DEFINED FACELINKED_PLUGIN_FILE)
  foreach (np 1 2 4)
    if (np GREATER 1 AND NOT FACELINKED_MPIEXEC)
      continue ()
    endif ()
    add_test(NAME paraview.plugin_np${np}
      COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/run_pv_check.sh" ${np} "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}"
        "${CMAKE_SOURCE_DIR}/Python/facelinked/data/flange.vtu"
        "${CMAKE_SOURCE_DIR}/Testing/Data/Baseline/pv_flange.png"
        "${CMAKE_CURRENT_BINARY_DIR}")
    set_tests_properties(paraview.plugin_np${np} PROPERTIES TIMEOUT 600 RUN_SERIAL ON)
    # Client and server (facelinked-pvserver on np ranks, pvpython client).
    if (np LESS 4)
      add_test(NAME paraview.pvserver_np${np}
        COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/run_pvserver_check.sh" ${np}
          "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}"
          "${CMAKE_SOURCE_DIR}/Python/facelinked/data/flange.vtu"
          "${CMAKE_SOURCE_DIR}/Testing/Data/Baseline/pv_flange.png"
          "${CMAKE_CURRENT_BINARY_DIR}")
      set_tests_properties(paraview.pvserver_np${np} PROPERTIES TIMEOUT 600 RUN_SERIAL ON)
    endif ()
    # Inputs beyond one .vtu: OpenFOAM with patches, a non-manifold face.
    if (np LESS 4)
      add_test(NAME paraview.inputs_np${np}
        COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/run_pv_input_check.sh" ${np}
          "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}" "${FACELINKED_PYTHONPATH}"
          "${CMAKE_CURRENT_BINARY_DIR}")
      set_tests_properties(paraview.inputs_np${np} PROPERTIES TIMEOUT 600 RUN_SERIAL ON)
    endif ()
  endforeach ()
endif ()

# The scale benchmark in small (benchmarks/scale.py): a 16^3 perturbed block
# in one process, then through facelinked-pvbatch on 1 and 2 ranks (ParaView
# redistributing it); it fails unless every case fits, no ray is incomplete
# and the 2-rank image matches the 1-rank one (RMSE 0.01).
if (FACELINKED_PVBATCH AND FACELINKED_MPIEXEC AND DEFINED FACELINKED_PLUGIN_FILE)
  add_test(NAME bench.scale_quick
    COMMAND "${FACELINKED_SYSTEM_PYTHON}" "${CMAKE_SOURCE_DIR}/benchmarks/scale.py"
      --scale-cases hex4k --mpi 1 2 --size 96 --frames 1
      --out "${CMAKE_CURRENT_BINARY_DIR}/scale-quick" --cache "${CMAKE_CURRENT_BINARY_DIR}/scale-cache"
    WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
  set_tests_properties(bench.scale_quick PROPERTIES TIMEOUT 600 RUN_SERIAL ON
    ENVIRONMENT "PYTHONPATH=${FACELINKED_PYTHONPATH};FACELINKED_PVBATCH=${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}/facelinked-pvbatch")
endif ()

# The GUI loads the plugin and offers the representation.
find_program(FACELINKED_PARAVIEW_GUI paraview)
if (NOT FACELINKED_PARAVIEW_GUI)
  facelinked_missing_test_tool(paraview-gui "paraview.gui_load is")
endif ()
if (FACELINKED_PARAVIEW_GUI AND DEFINED FACELINKED_PLUGIN_FILE)
  add_test(NAME paraview.gui_load
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/run_gui_check.sh" "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}"
      "${CMAKE_SOURCE_DIR}/Python/facelinked/data/flange.vtu" "${CMAKE_CURRENT_BINARY_DIR}")
  set_tests_properties(paraview.gui_load PROPERTIES TIMEOUT 600 RUN_SERIAL ON)
endif ()
