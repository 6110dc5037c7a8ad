find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(icedem_tests
  unit/test_bond_law.cpp
  unit/test_sheet_builder.cpp
  unit/test_structure.cpp
  unit/test_load_stats.cpp
  backend/test_backends.cpp
  backend/test_water_structure.cpp
  backend/test_checkpoint.cpp)
target_link_libraries(icedem_tests PRIVATE icedem_sim GTest::gtest GTest::gtest_main)
# CUDA instances of the backend suites are named */cuda and carry the label gpu; they skip
# (and ctest reports them skipped) where no CUDA device is present.
gtest_discover_tests(icedem_tests TEST_FILTER "-*/cuda:*Cuda*" PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
gtest_discover_tests(icedem_tests TEST_FILTER "*/cuda:*Cuda*" PROPERTIES LABELS gpu DISCOVERY_TIMEOUT 60)
