// For fuzzing only: tinyobjloader and tinygltf (with its JSON parser) compiled here with
// the fuzzer's coverage and sanitizers, instead of Debian's uninstrumented shared
// libraries. The executable's definitions take precedence over the libraries' at link time.
#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>

#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#include <tiny_gltf.h>
