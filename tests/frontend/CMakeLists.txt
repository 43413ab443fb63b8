sonarmap_test(frontend_test
    SOURCES registration_test.cpp motion_prior_test.cpp odometry_test.cpp depth_leveling_test.cpp
    DEPS sonarmap::frontend sonarmap::engine sonarmap::sim sonarmap::io
    ONE_PROCESS_SUITES OdometryRunTest)
