# End-to-end tests of the `sonarmap` command line on a small simulated dive (6 s): `map` with
# its pictures, `render` with good and bad arguments, and a third-party reader (Open3D) on the
# meshes sonarmap writes.
find_package(Python3 COMPONENTS Interpreter)
set(dive ${CMAKE_CURRENT_BINARY_DIR}/dive)

add_test(NAME dive.dataset
         COMMAND sonarmap simulate --scene cave_loop --duration-s 6 --out ${dive}/dataset --quiet)
set_tests_properties(dive.dataset PROPERTIES FIXTURES_SETUP dive_dataset)

# `map` renders its pictures at the end (with the dataset's truth: three of them).
add_test(NAME dive.map_renders_pictures
         COMMAND sonarmap map ${dive}/dataset --out ${dive}/map --voxel-m 0.25)
set_tests_properties(dive.map_renders_pictures PROPERTIES
    FIXTURES_REQUIRED dive_dataset FIXTURES_SETUP dive_map
    PASS_REGULAR_EXPRESSION "pictures: [^\n]*render_top.png [^\n]*render_perspective.png [^\n]*render_error.png")

# `map --no-render` draws nothing.
add_test(NAME dive.map_no_render
         COMMAND ${CMAKE_COMMAND} -DSONARMAP=$<TARGET_FILE:sonarmap> -DDATASET=${dive}/dataset
                 -DOUT=${dive}/map_no_render -P ${CMAKE_CURRENT_SOURCE_DIR}/map_no_render.cmake)
set_tests_properties(dive.map_no_render PROPERTIES FIXTURES_REQUIRED dive_dataset)

add_executable(write_meshes write_meshes.cpp)
target_link_libraries(write_meshes PRIVATE sonarmap::io)
sonarmap_warnings(write_meshes)
add_test(NAME dive.write_meshes COMMAND write_meshes ${dive}/map/mesh.ply ${dive}/map)
set_tests_properties(dive.write_meshes PROPERTIES
    FIXTURES_REQUIRED dive_map FIXTURES_SETUP dive_meshes)

if(Python3_Interpreter_FOUND)
    add_test(NAME dive.render_arguments
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/render_cli_check.py
                     $<TARGET_FILE:sonarmap> ${dive}/map ${dive}/dataset)
    # After write_meshes: both read the map folder, this one rewrites its pictures.
    set_tests_properties(dive.render_arguments PROPERTIES
        FIXTURES_REQUIRED "dive_map;dive_meshes")

    # Open3D comes from Debian's python3-open3d, which only the system interpreter imports
    # when another python3 (pyenv, a venv) is first on PATH: use the first that has it.
    set(open3d_python ${Python3_EXECUTABLE})
    foreach(candidate ${Python3_EXECUTABLE} /usr/bin/python3)
        if(EXISTS ${candidate})
            execute_process(COMMAND ${candidate} -c "import open3d" RESULT_VARIABLE no_open3d
                            OUTPUT_QUIET ERROR_QUIET TIMEOUT 60)
            if(no_open3d EQUAL 0)
                set(open3d_python ${candidate})
                break()
            endif()
        endif()
    endforeach()
    add_test(NAME dive.open3d_reads_sonarmap_meshes
             COMMAND ${open3d_python} ${CMAKE_CURRENT_SOURCE_DIR}/open3d_read_meshes.py
                     ${dive}/map/report.json ${dive}/map/mesh.ply ${dive}/map)
    set_tests_properties(dive.open3d_reads_sonarmap_meshes PROPERTIES
        FIXTURES_REQUIRED dive_meshes SKIP_RETURN_CODE 77)
endif()
