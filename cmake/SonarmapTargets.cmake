# Helpers every component's CMakeLists uses: warnings as errors on our own targets only.
get_filename_component(SONARMAP_ROOT_DIR "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)
function(sonarmap_warnings target)
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow=local
                                             -Wnon-virtual-dtor -Werror)
endfunction()

# sonarmap_component(NAME SOURCES ... DEPS ...): library sonarmap_NAME, alias sonarmap::NAME.
function(sonarmap_component name)
    cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
    add_library(sonarmap_${name} ${ARG_SOURCES})
    add_library(sonarmap::${name} ALIAS sonarmap_${name})
    target_include_directories(sonarmap_${name} PUBLIC
        $<BUILD_INTERFACE:${SONARMAP_ROOT_DIR}> $<INSTALL_INTERFACE:include>)
    target_compile_features(sonarmap_${name} PUBLIC cxx_std_17)
    target_link_libraries(sonarmap_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
    set_target_properties(sonarmap_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    sonarmap_warnings(sonarmap_${name})
endfunction()

# sonarmap_test(NAME SOURCES ... DEPS ... [ONE_PROCESS_SUITES suite ...]): one GoogleTest
# executable, tests discovered, each test a ctest process of its own. A suite named in
# ONE_PROCESS_SUITES is one ctest test instead (NAME.suite, all its cases in one process): for
# suites whose SetUpTestSuite simulates a dataset and maps it, which one process per case
# would repeat for every case.
function(sonarmap_test name)
    cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;ONE_PROCESS_SUITES" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE
        SONARMAP_SOURCE_DIR="${SONARMAP_ROOT_DIR}"
        SONARMAP_SHARED_DIR="${SONARMAP_ROOT_DIR}/../shared")
    sonarmap_warnings(${name})
    set(filter "*")
    if(ARG_ONE_PROCESS_SUITES)
        set(excluded "")
        foreach(suite ${ARG_ONE_PROCESS_SUITES})
            list(APPEND excluded "${suite}.*")
            add_test(NAME ${name}.${suite} COMMAND ${name} --gtest_filter=${suite}.*)
            set_tests_properties(${name}.${suite} PROPERTIES TIMEOUT 900)
        endforeach()
        list(JOIN excluded ":" excluded)
        set(filter "-${excluded}")
    endif()
    gtest_discover_tests(${name} TEST_PREFIX "${name}." TEST_FILTER "${filter}"
                         DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()
