# The show's rules, with no GL: environments and roughness, buttons, attract mode, the
# schedule, scripts, and the InputSource interface platform/ implements.
spheremap_module(show buttons.cpp schedule.cpp script.cpp show.cpp touch.cpp)
target_link_libraries(spheremap_show PUBLIC spheremap_core PRIVATE spheremap_image)
