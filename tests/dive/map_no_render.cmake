# dive.map_no_render: `sonarmap map --no-render` writes the map and no render_*.png.
file(REMOVE_RECURSE ${OUT})
execute_process(COMMAND ${SONARMAP} map ${DATASET} --out ${OUT} --voxel-m 0.3 --no-loops --quiet
                         --no-render
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
    message(FATAL_ERROR "sonarmap map --no-render exited ${rc}")
endif()
if(NOT EXISTS ${OUT}/mesh.ply)
    message(FATAL_ERROR "no mesh.ply in ${OUT}")
endif()
file(GLOB pictures ${OUT}/render_*.png)
if(pictures)
    message(FATAL_ERROR "--no-render still wrote ${pictures}")
endif()
