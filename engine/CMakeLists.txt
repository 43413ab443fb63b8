# The `sonarmap` command line. (The engine library arrives with the pipeline.)
add_executable(sonarmap
    cli/main.cpp cli/progress.cpp cli/simulate_command.cpp)
target_include_directories(sonarmap PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(sonarmap PRIVATE SONARMAP_VERSION="${PROJECT_VERSION}")
target_link_libraries(sonarmap PRIVATE sonarmap::sim sonarmap::io CLI11::CLI11
                                       nlohmann_json::nlohmann_json)
sonarmap_warnings(sonarmap)
install(TARGETS sonarmap RUNTIME DESTINATION bin)
