# The control protocol: its words, the socket, and `spheremap ctl`.
spheremap_module(control control.cpp control_socket.cpp ctl.cpp)
target_link_libraries(spheremap_control PUBLIC spheremap_core PRIVATE nlohmann_json::nlohmann_json)
