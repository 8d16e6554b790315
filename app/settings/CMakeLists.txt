# Settings: defaults, the TOML file, the schema of every key (what it takes and means).
spheremap_module(settings settings.cpp settings_keys.cpp settings_reference.cpp settings_schema.cpp)
target_link_libraries(spheremap_settings PUBLIC spheremap_render spheremap_show
  PRIVATE spheremap_image tomlplusplus::tomlplusplus)
