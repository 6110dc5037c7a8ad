add_executable(icedem main.cpp bench.cpp run.cpp sweep.cpp)
target_link_libraries(icedem PRIVATE icedem_sim CLI11::CLI11 nlohmann_json::nlohmann_json)
