# io tests: one file per module; test_util holds the temporary-folder helper.
sonarmap_test(io_test
    SOURCES test_util.cpp atomic_file_test.cpp csv_test.cpp png_test.cpp ply_test.cpp tum_test.cpp
            dataset_test.cpp mesh_writers_test.cpp
    DEPS sonarmap::io)
