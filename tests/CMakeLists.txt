add_executable(engine_tests
  engine_hard_cases_test.cpp)
target_link_libraries(engine_tests PRIVATE wetsweep_app GTest::gtest GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(engine_tests DISCOVERY_TIMEOUT 60)
