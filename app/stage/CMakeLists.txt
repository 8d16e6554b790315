# The stage: what is on the GPU (environments, model, mask) and what is loading.
spheremap_module(stage environment_set.cpp loading.cpp stage.cpp)
target_link_libraries(spheremap_stage PUBLIC spheremap_cache spheremap_core spheremap_image spheremap_mesh
  spheremap_render spheremap_settings spheremap_show PRIVATE spheremap_decode spheremap_world)
