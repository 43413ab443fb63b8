sonarmap_test(backend_test SOURCES pose_graph_test.cpp DEPS sonarmap::backend)
