# Models: the built-in shapes and the OBJ, glTF and assimp readers.
spheremap_module(mesh mesh.cpp mesh_assimp.cpp mesh_gltf.cpp mesh_gltf_meshopt.cpp mesh_io.cpp mesh_obj.cpp)
# libtinygltf before assimp, always: assimp's libdraco exports a tinygltf of its own, of
# another layout, and the first library loaded wins (tests/test_mesh_formats.cpp checks).
target_link_libraries(spheremap_mesh PUBLIC glm::glm PRIVATE spheremap_core
  TinyGLTF::TinyGLTF tinyobjloader::tinyobjloader assimp::assimp meshoptimizer::meshoptimizer
  nlohmann_json::nlohmann_json)
