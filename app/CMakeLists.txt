add_executable(icedem main.cpp bench.cpp run.cpp sweep.cpp video.cpp)
target_link_libraries(icedem PRIVATE icedem_sim icedem_render CLI11::CLI11 nlohmann_json::nlohmann_json)
