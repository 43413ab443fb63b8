# The engine library: the pipelines behind the CLI and their metrics.
sonarmap_component(engine
    SOURCES odometry_run.cpp trajectory_metrics.cpp loop_graph.cpp integrate_run.cpp
            outputs.cpp mesh_metrics.cpp sensor_aiding.cpp pipeline_config.cpp pipeline.cpp
            pipeline_save.cpp scan_checks.cpp graph_worker.cpp dataset_run.cpp eval_run.cpp loop_metrics.cpp georef.cpp
            convert_clouds.cpp
    PUBLIC_DEPS sonarmap::core sonarmap::io sonarmap::frontend sonarmap::backend sonarmap::volume
    PRIVATE_DEPS TBB::tbb nlohmann_json::nlohmann_json yaml-cpp)
# eval.json and the georeference sidecars record the version that wrote them.
target_compile_definitions(sonarmap_engine PRIVATE SONARMAP_VERSION="${PROJECT_VERSION}")

# The `sonarmap` command line.
add_executable(sonarmap
    cli/main.cpp cli/progress.cpp cli/simulate_command.cpp cli/odometry_command.cpp
    cli/integrate_command.cpp cli/map_command.cpp cli/eval_command.cpp cli/render_command.cpp
    cli/mesh_command.cpp
    cli/bench_command.cpp cli/convert_command.cpp cli/sonar_input.cpp cli/convert_clouds.cpp
    cli/listen_command.cpp cli/replay_command.cpp)
target_include_directories(sonarmap PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(sonarmap PRIVATE SONARMAP_VERSION="${PROJECT_VERSION}")
target_link_libraries(sonarmap PRIVATE sonarmap::engine sonarmap::sim sonarmap::io sonarmap::render CLI11::CLI11
                                       nlohmann_json::nlohmann_json)
sonarmap_warnings(sonarmap)
install(TARGETS sonarmap RUNTIME DESTINATION bin)
