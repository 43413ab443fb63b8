sonarmap_test(engine_test SOURCES loop_graph_test.cpp pipeline_test.cpp DEPS sonarmap::engine sonarmap::sim
              nlohmann_json::nlohmann_json ONE_PROCESS_SUITES PipelineTest)
# Metrics with known answers, georeferencing and the graph worker: small and fast, no simulation.
sonarmap_test(engine_eval_test
    SOURCES trajectory_metrics_test.cpp eval_run_test.cpp georef_test.cpp loop_metrics_test.cpp
            outputs_test.cpp graph_worker_test.cpp sensor_aiding_test.cpp
    DEPS sonarmap::engine nlohmann_json::nlohmann_json)

# sonarmap odometry: the settings of a run, kept and re-run byte for byte.
add_test(NAME cli.odometry_config
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_odometry.sh $<TARGET_FILE:sonarmap>)
set_tests_properties(cli.odometry_config PROPERTIES TIMEOUT 300)

# sonarmap simulate --subrays: the footprint's sampling, recorded; bad values refused.
add_test(NAME cli.simulate_subrays
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_simulate.sh $<TARGET_FILE:sonarmap>)
set_tests_properties(cli.simulate_subrays PROPERTIES TIMEOUT 300)

# The command line of eval and --origin: exit codes, one-line errors, sidecar and eval.json.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
    add_test(NAME cli.eval_georef
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_eval_georef.sh $<TARGET_FILE:sonarmap>)
    set_tests_properties(cli.eval_georef PROPERTIES TIMEOUT 120)
    # sonarmap mesh: a saved map meshed again (formats, gates, sidecar); damaged maps refused.
    add_test(NAME cli.mesh COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_mesh.sh $<TARGET_FILE:sonarmap>)
    set_tests_properties(cli.mesh PROPERTIES TIMEOUT 120)
    # .sonar: convert, map FILE.sonar, damaged input, listen + replay over 127.0.0.1.
    add_test(NAME cli.sonar
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_sonar.sh $<TARGET_FILE:sonarmap>
                     ${SONARMAP_ROOT_DIR}/tests/data/ship_short.sonar)
    set_tests_properties(cli.sonar PROPERTIES TIMEOUT 600)
    # scripts/fuzz_inputs.py, a few fixed trials of four targets: the tool keeps working, and
    # the readers survive what it does to their files (the long runs: docs/dataset.md).
    foreach(target map sonar config vdb)
        add_test(NAME cli.fuzz_inputs_${target}
                 COMMAND ${Python3_EXECUTABLE} ${SONARMAP_ROOT_DIR}/scripts/fuzz_inputs.py
                         --binary $<TARGET_FILE:sonarmap> --target ${target} --trials 8 --seed 1
                         --work ${CMAKE_CURRENT_BINARY_DIR}/fuzz_${target}
                         --recording ${SONARMAP_ROOT_DIR}/tests/data/ship_short.sonar)
        set_tests_properties(cli.fuzz_inputs_${target} PROPERTIES TIMEOUT 300)
    endforeach()
    # Maps damaged and signed again: trial 10 of seed 1 crashes OpenVDB's reader (it did, before
    # ReadVdb read in a child process), so 12 trials.
    add_test(NAME cli.fuzz_inputs_vdb_resigned
             COMMAND ${Python3_EXECUTABLE} ${SONARMAP_ROOT_DIR}/scripts/fuzz_inputs.py
                     --binary $<TARGET_FILE:sonarmap> --target vdb_resigned --trials 12 --seed 1
                     --timeout 120 --work ${CMAKE_CURRENT_BINARY_DIR}/fuzz_vdb_resigned)
    set_tests_properties(cli.fuzz_inputs_vdb_resigned PROPERTIES TIMEOUT 300)
endif()
