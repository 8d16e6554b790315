# Worlds: the sphere-map formula, converting panoramas, baking the built-in maps.
spheremap_module(world bake.cpp convert_map.cpp convert_source.cpp worlds.cpp)
target_link_libraries(spheremap_world PUBLIC spheremap_image PRIVATE spheremap_core)
