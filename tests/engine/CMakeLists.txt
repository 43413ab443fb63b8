sonarmap_test(engine_test SOURCES loop_graph_test.cpp pipeline_test.cpp DEPS sonarmap::engine sonarmap::sim)
