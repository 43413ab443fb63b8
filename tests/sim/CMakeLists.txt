sonarmap_test(sim_test
    SOURCES scene_test.cpp sonar_simulator_test.cpp navigation_sim_test.cpp simulate_test.cpp
    DEPS sonarmap::sim)
