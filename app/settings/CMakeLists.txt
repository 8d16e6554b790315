# Settings: defaults, the TOML file, what each key means.
spheremap_module(settings settings.cpp)
target_link_libraries(spheremap_settings PUBLIC spheremap_render spheremap_show
  PRIVATE spheremap_image tomlplusplus::tomlplusplus)
