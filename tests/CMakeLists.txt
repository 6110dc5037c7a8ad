find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(icedem_tests
  unit/test_bond_law.cpp
  unit/test_sheet_builder.cpp
  unit/test_structure.cpp
  unit/test_load_stats.cpp
  unit/test_iso19906.cpp
  unit/test_calibration.cpp
  unit/test_search_grid.cpp
  unit/test_floe_sizes.cpp
  unit/test_floe_field.cpp
  unit/test_ridge.cpp
  unit/test_vtk_io.cpp
  backend/test_backends.cpp
  backend/test_water_structure.cpp
  backend/test_checkpoint.cpp
  backend/test_fields.cpp
  unit/test_physics_laws.cpp
  unit/test_bond_mechanics.cpp
  backend/test_drift_direction.cpp
  backend/test_particle_lanes.cpp
  backend/test_fused_kick.cpp)
target_link_libraries(icedem_tests PRIVATE icedem_sim icedem_calibration nlohmann_json::nlohmann_json GTest::gtest
                                           GTest::gtest_main)
target_compile_definitions(icedem_tests PRIVATE ICEDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# CUDA instances of the backend suites are named */cuda and carry the label gpu; they skip
# (and ctest reports them skipped) where no CUDA device is present.
gtest_discover_tests(icedem_tests TEST_FILTER "-*/cuda:*Cuda*:*Slow*" PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
# Validation runs of minutes (label slow): on demand, ctest -L slow.
gtest_discover_tests(icedem_tests TEST_FILTER "*Slow*" PROPERTIES LABELS slow DISCOVERY_TIMEOUT 60)
gtest_discover_tests(icedem_tests TEST_FILTER "*/cuda:*Cuda*" PROPERTIES LABELS gpu DISCOVERY_TIMEOUT 60)

# Command-line claims (label cli): scenes, bad input, run outputs, restart, sweeps.
set(ICEDEM_BIN $<TARGET_FILE:icedem>)
file(GLOB ICEDEM_SCENES ${PROJECT_SOURCE_DIR}/scenes/*.toml)
foreach(scene ${ICEDEM_SCENES})
  get_filename_component(name ${scene} NAME_WE)
  add_test(NAME cli.validate.${name} COMMAND ${ICEDEM_BIN} validate ${scene})
  set_tests_properties(cli.validate.${name} PROPERTIES LABELS cli)
endforeach()
# validate takes several files and names each.
add_test(NAME cli.validate_several COMMAND ${ICEDEM_BIN} validate ${PROJECT_SOURCE_DIR}/scenes/quickstart.toml
         ${PROJECT_SOURCE_DIR}/scenes/cone-small.toml)
set_tests_properties(cli.validate_several PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "quickstart.toml: valid \\(3420 particles[^\n]*1 leg\\)\n[^\n]*cone-small.toml: valid")
add_test(NAME cli.info_jackup_truss_particles COMMAND ${ICEDEM_BIN} info ${PROJECT_SOURCE_DIR}/scenes/jackup-truss.toml)
# 3.32e5 within 2%: 325,360 .. 338,640 particles.
set_tests_properties(cli.info_jackup_truss_particles PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "particles +(32[5-9][0-9][0-9][0-9]|33[0-8][0-9][0-9][0-9]) ")
add_test(NAME cli.bad_scenes COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_scenes.sh ${ICEDEM_BIN}
         ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_scenes ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny.toml)
add_test(NAME cli.keel_log_summary COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/keel_log_summary.sh
         ${PROJECT_SOURCE_DIR}/scripts/keel-log-summary.py)
set_tests_properties(cli.keel_log_summary PROPERTIES LABELS cli)
add_test(NAME cli.data_safety COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/data_safety.sh ${ICEDEM_BIN}
         ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny.toml)
add_test(NAME cli.vtk_output COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/vtk_output.sh ${ICEDEM_BIN}
         ${PROJECT_SOURCE_DIR}/scenes/quickstart.toml)
add_test(NAME cli.kill_recording COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/kill_recording.sh ${ICEDEM_BIN}
         ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny.toml)
add_test(NAME cli.run_outputs COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_outputs.sh ${ICEDEM_BIN}
         ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny.toml)
add_test(NAME cli.restart COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/restart.sh ${ICEDEM_BIN}
         ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny.toml)
add_test(NAME cli.sweep_2x2 COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/sweep.sh ${ICEDEM_BIN}
         ${PROJECT_SOURCE_DIR}/scenes/quickstart.toml)
add_test(NAME cli.rate_plot COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/rate_plot.sh ${ICEDEM_BIN}
         ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny.toml ${PROJECT_SOURCE_DIR}/scripts/rate-plot.sh)
add_test(NAME cli.ensemble COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/ensemble.sh ${ICEDEM_BIN}
         ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny.toml)
add_test(NAME cli.study COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/study.sh ${ICEDEM_BIN}
         ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny.toml)
add_test(NAME cli.ridge COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/ridge.sh ${ICEDEM_BIN}
         ${PROJECT_SOURCE_DIR}/scenes/ridge-small.toml)
add_test(NAME cli.pack_ice COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/pack_ice.sh ${ICEDEM_BIN}
         ${PROJECT_SOURCE_DIR}/scenes/pack-small.toml)
add_test(NAME cli.jam_shielding COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/jam_shielding.sh ${ICEDEM_BIN}
         ${CMAKE_CURRENT_SOURCE_DIR}/data/two_legs.toml)
add_test(NAME cli.behaviour_unchanged COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/behaviour_unchanged.sh ${ICEDEM_BIN}
         ${PROJECT_SOURCE_DIR}/scenes/quickstart.toml ${CMAKE_CURRENT_SOURCE_DIR}/golden/quickstart_1s_loads.csv)
add_test(NAME format.clang_format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format.sh)
set_tests_properties(format.clang_format PROPERTIES LABELS format)
add_test(NAME cli.rerender_matches_live COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/rerender_matches_live.sh ${ICEDEM_BIN}
         ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny.toml)
set_tests_properties(cli.rerender_matches_live PROPERTIES LABELS "cli;gl")
set_tests_properties(cli.behaviour_unchanged cli.bad_scenes cli.data_safety cli.kill_recording cli.vtk_output cli.run_outputs cli.restart cli.sweep_2x2
                     cli.jam_shielding cli.ensemble cli.rate_plot cli.pack_ice cli.study cli.ridge PROPERTIES LABELS cli)

# Renderer (label gl): needs an EGL context; llvmpipe is enough.
add_executable(icedem_render_tests render/test_render.cpp)
target_link_libraries(icedem_render_tests PRIVATE icedem_render GTest::gtest GTest::gtest_main)
target_compile_definitions(icedem_render_tests PRIVATE ICEDEM_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
gtest_discover_tests(icedem_render_tests PROPERTIES LABELS gl DISCOVERY_TIMEOUT 60)
add_executable(icedem_recorder_tests render/test_recorder.cpp)
target_link_libraries(icedem_recorder_tests PRIVATE icedem_app GTest::gtest GTest::gtest_main)
target_compile_definitions(icedem_recorder_tests PRIVATE ICEDEM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(icedem_recorder_tests PROPERTIES LABELS gl DISCOVERY_TIMEOUT 60)
add_executable(icedem_gpu_render_tests render/test_interop.cpp)
target_link_libraries(icedem_gpu_render_tests PRIVATE icedem_app GTest::gtest GTest::gtest_main)
target_compile_definitions(icedem_gpu_render_tests PRIVATE ICEDEM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(icedem_gpu_render_tests PROPERTIES LABELS "gpu;gl" DISCOVERY_TIMEOUT 60)

# Fuzzing the scene loader (label fuzz): the loader's sources built again with AddressSanitizer
# and UBSan, fed mutants of the scenes; CI runs 20,000 inputs (docs/scenes.md has a longer run).
set(ICEDEM_FUZZ_SOURCES
  ${PROJECT_SOURCE_DIR}/sim/scene/scene_toml.cpp ${PROJECT_SOURCE_DIR}/sim/scene/setup.cpp
  ${PROJECT_SOURCE_DIR}/sim/core/material.cpp ${PROJECT_SOURCE_DIR}/sim/core/sheet_builder.cpp
  ${PROJECT_SOURCE_DIR}/sim/core/floe_field.cpp ${PROJECT_SOURCE_DIR}/sim/core/ridge.cpp
  ${PROJECT_SOURCE_DIR}/sim/core/host_state.cpp ${PROJECT_SOURCE_DIR}/sim/core/structure.cpp
  ${PROJECT_SOURCE_DIR}/sim/io/run_folder.cpp)
add_executable(icedem_scene_fuzz fuzz/scene_fuzz.cpp ${ICEDEM_FUZZ_SOURCES})
target_include_directories(icedem_scene_fuzz PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(icedem_scene_fuzz PRIVATE ICEDEM_VERSION="${PROJECT_VERSION}")
target_compile_options(icedem_scene_fuzz PRIVATE -fsanitize=address,undefined -fno-sanitize-recover=all -O1 -g)
target_link_options(icedem_scene_fuzz PRIVATE -fsanitize=address,undefined)
target_link_libraries(icedem_scene_fuzz PRIVATE tomlplusplus::tomlplusplus Eigen3::Eigen OpenMP::OpenMP_CXX)
add_test(NAME fuzz.scene_loader COMMAND icedem_scene_fuzz ${PROJECT_SOURCE_DIR}/scenes
         ${CMAKE_CURRENT_SOURCE_DIR}/data ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_scenes --inputs 20000 --seed 1)
set_tests_properties(fuzz.scene_loader PROPERTIES LABELS fuzz TIMEOUT 300
                     ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1;UBSAN_OPTIONS=print_stacktrace=1")
