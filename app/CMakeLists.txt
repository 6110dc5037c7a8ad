add_executable(icedem main.cpp bench.cpp)
target_link_libraries(icedem PRIVATE icedem_sim CLI11::CLI11)
