# Reading files at arm's length: the confined decoder child and its server, loadImage,
# and worlds read from files and converted.
spheremap_module(decode decoder.cpp decoder_child.cpp decoder_server.cpp world_files.cpp)
target_link_libraries(spheremap_decode PUBLIC spheremap_cache spheremap_image spheremap_mesh spheremap_world
  PRIVATE spheremap_core PkgConfig::SECCOMP)
