sonarmap_test(backend_test SOURCES pose_graph_test.cpp loop_closure_test.cpp
              DEPS sonarmap::backend sonarmap::sim)
