# The C API from C (STYLE.md): misuse and a short stream, compiled as C11.
add_executable(c_api_test c_api_test.c)
set_target_properties(c_api_test PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(c_api_test PRIVATE -Wall -Wextra -pedantic -Werror)
target_link_libraries(c_api_test PRIVATE sonarmap::sonarmap_c m)
set(c_api_scratch ${CMAKE_CURRENT_BINARY_DIR}/scratch)
file(MAKE_DIRECTORY ${c_api_scratch})
add_test(NAME bindings_c.misuse_and_stream COMMAND c_api_test ${c_api_scratch})
set_tests_properties(bindings_c.misuse_and_stream PROPERTIES TIMEOUT 300)

# The public header alone compiles as C99 with every warning an error.
add_test(NAME bindings_c.header_c99
         COMMAND ${CMAKE_C_COMPILER} -std=c99 -Wall -Wextra -pedantic -Werror -fsyntax-only
                 -x c ${PROJECT_SOURCE_DIR}/bindings-c/include/sonarmap/sonarmap.h)

# The C and Python (ctypes) examples stream a small simulated dive and give the trajectory of
# `sonarmap map` on the same dataset (to 1e-6 m).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
    set(example_dir ${CMAKE_CURRENT_BINARY_DIR}/example)
    add_test(NAME bindings_c.example_dataset
             COMMAND sonarmap simulate --scene cave_loop --duration-s 8 --out ${example_dir}/dataset
                     --quiet)
    add_test(NAME bindings_c.example_map
             COMMAND sonarmap map ${example_dir}/dataset --out ${example_dir}/map --voxel-m 0.2
                     --quiet)
    add_test(NAME bindings_c.example_python
             COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/stream_dataset.py
                     $<TARGET_FILE:sonarmap_c> ${example_dir}/dataset ${example_dir}/python
                     --voxel-m 0.2)
    add_test(NAME bindings_c.example_python_matches_map
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/compare_trajectories.py
                     ${example_dir}/map/trajectory.tum ${example_dir}/python/trajectory.tum 1e-6)
    add_test(NAME bindings_c.example_c
             COMMAND sonarmap_example_c ${example_dir}/dataset ${example_dir}/c 0.2)
    add_test(NAME bindings_c.example_c_matches_map
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/compare_trajectories.py
                     ${example_dir}/map/trajectory.tum ${example_dir}/c/trajectory.tum 1e-6)
    set_tests_properties(bindings_c.example_c PROPERTIES
        FIXTURES_REQUIRED c_example_dataset FIXTURES_SETUP c_example_c)
    set_tests_properties(bindings_c.example_c_matches_map PROPERTIES
        FIXTURES_REQUIRED "c_example_map;c_example_c")
    set_tests_properties(bindings_c.example_dataset PROPERTIES FIXTURES_SETUP c_example_dataset)
    # The C example against the installed tree: install rules, CMake package, pkg-config.
    find_program(PKG_CONFIG_EXECUTABLE pkg-config)
    if(PKG_CONFIG_EXECUTABLE)
        add_test(NAME bindings_c.installed_example
                 COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/installed_example.sh ${PROJECT_BINARY_DIR}
                         ${CMAKE_CURRENT_BINARY_DIR}/installed
                         ${PROJECT_SOURCE_DIR}/examples/c/stream_dataset.c
                         ${example_dir}/dataset)
        set_tests_properties(bindings_c.installed_example PROPERTIES
            FIXTURES_REQUIRED c_example_dataset TIMEOUT 300)
    endif()
    set_tests_properties(bindings_c.example_map PROPERTIES
        FIXTURES_REQUIRED c_example_dataset FIXTURES_SETUP c_example_map)
    set_tests_properties(bindings_c.example_python PROPERTIES
        FIXTURES_REQUIRED c_example_dataset FIXTURES_SETUP c_example_python)
    set_tests_properties(bindings_c.example_python_matches_map PROPERTIES
        FIXTURES_REQUIRED "c_example_map;c_example_python")
endif()
