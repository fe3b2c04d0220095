ace_add_tests(policy SOURCES model_based_striker_test.cpp
              DEPS ace_policy ace_test_fixtures)
target_include_directories(ace_policy_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/sim)
