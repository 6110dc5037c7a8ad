# The command-line tool; video.cpp is the one place where sim and render meet.
add_library(icedem_app STATIC video.cpp)
target_link_libraries(icedem_app PUBLIC icedem_sim icedem_render)
find_package(tinyxml2 REQUIRED)
add_executable(icedem main.cpp bench.cpp run.cpp run_session.cpp summary.cpp sweep.cpp study.cpp ensemble.cpp rerender.cpp calibrate.cpp shielding.cpp)
target_link_libraries(icedem PRIVATE icedem_app icedem_calibration CLI11::CLI11 nlohmann_json::nlohmann_json tinyxml2::tinyxml2)
target_include_directories(icedem PRIVATE ${ICEDEM_GENERATED})
add_dependencies(icedem icedem_commit_stamp)
