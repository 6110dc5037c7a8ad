add_library(icedem_sim STATIC
  core/host_state.cpp
  core/floe_field.cpp
  core/material.cpp
  core/ridge.cpp
  core/sheet_builder.cpp
  core/bench_sheet.cpp
  core/structure.cpp
  core/iso19906.cpp
  io/load_stats.cpp
  scene/scene_toml.cpp
  scene/setup.cpp
  scene/keel_settle.cpp
  io/run_output.cpp
  io/jam_output.cpp
  io/floe_sizes.cpp
  io/checkpoint.cpp
  io/run_folder.cpp
  io/vtk_writer.cpp
  io/vtk_reader.cpp
  backend/stepper_factory.cpp
  backend/device_memory.cpp
  backend/migration.cpp
  backend/cpu/cpu_stepper.cpp)
target_include_directories(icedem_sim PUBLIC ${PROJECT_SOURCE_DIR})
find_package(tinyxml2 REQUIRED)
target_link_libraries(icedem_sim PUBLIC OpenMP::OpenMP_CXX Eigen3::Eigen tomlplusplus::tomlplusplus ZLIB::ZLIB tinyxml2::tinyxml2)
target_compile_definitions(icedem_sim PUBLIC ICEDEM_VERSION="${PROJECT_VERSION}")

if(ICEDEM_HAVE_CUDA)
  target_sources(icedem_sim PRIVATE backend/cuda/cuda_stepper.cu)
  target_compile_definitions(icedem_sim PUBLIC ICEDEM_HAVE_CUDA=1)
  target_link_libraries(icedem_sim PUBLIC CUDA::cudart_static)
  set_target_properties(icedem_sim PROPERTIES CUDA_SEPARABLE_COMPILATION OFF)
  target_compile_options(icedem_sim PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--expt-relaxed-constexpr -Xcompiler=-fopenmp>)
endif()

# Virtual laboratory tests and the calibration of bond strengths: above the backend (they drive
# steppers), below the app.
add_library(icedem_calibration STATIC calibration/calibration.cpp)
target_link_libraries(icedem_calibration PUBLIC icedem_sim PRIVATE nlohmann_json::nlohmann_json)
