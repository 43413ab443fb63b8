sonarmap_test(core_test
    SOURCES sensor_model_test.cpp trajectory_test.cpp triangle_mesh_test.cpp raycaster_test.cpp
        isolated_test.cpp
    DEPS sonarmap::core)
