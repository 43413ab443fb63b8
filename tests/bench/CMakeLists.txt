# The quick benchmark suite end to end (tests/bench/quick_suite.sh): about two minutes.
if(TARGET sonarmap_bench)
    add_test(NAME bench.quick_suite
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/quick_suite.sh $<TARGET_FILE:sonarmap>
                     ${CMAKE_CURRENT_BINARY_DIR}/quick)
    set_tests_properties(bench.quick_suite PROPERTIES TIMEOUT 420 PROCESSORS 2)
endif()

# The report's tables from a hand-made results.json (fast, no runs).
if(TARGET sonarmap_bench)
    sonarmap_test(bench_report_test
        SOURCES report_test.cpp ${PROJECT_SOURCE_DIR}/bench/harness/report.cpp
                ${PROJECT_SOURCE_DIR}/bench/harness/suite.cpp
        DEPS sonarmap::render sonarmap::core nlohmann_json::nlohmann_json)
    target_include_directories(bench_report_test PRIVATE ${PROJECT_SOURCE_DIR})
endif()

# bench/loop_probe: its range-bias table on a short simulated pier, and its bad-input errors.
if(TARGET loop_probe)
    add_test(NAME bench.loop_probe
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/loop_probe.sh $<TARGET_FILE:sonarmap>
                     $<TARGET_FILE:loop_probe> ${CMAKE_CURRENT_BINARY_DIR}/loop_probe)
    set_tests_properties(bench.loop_probe PROPERTIES TIMEOUT 120)
endif()

# bench/odometry_probe: both modes on a short simulated cavern, and its bad-input errors.
if(TARGET odometry_probe)
    add_test(NAME bench.odometry_probe
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/odometry_probe.sh $<TARGET_FILE:sonarmap>
                     $<TARGET_FILE:odometry_probe> ${CMAKE_CURRENT_BINARY_DIR}/odometry_probe)
    set_tests_properties(bench.odometry_probe PROPERTIES TIMEOUT 120)
endif()
