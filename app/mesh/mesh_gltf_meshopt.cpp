// EXT_meshopt_compression (gltfpack writes it): buffer views whose bytes are meshoptimizer
// streams in another buffer. tinygltf does not know the extension and refuses its fallback
// buffers (a byte length, no data), so those get an empty placeholder before the parse and
// every compressed view is decoded into a buffer of its own after it, with each size and
// range checked before libmeshoptimizer sees it.
#include <cmath>
#include <cstring>

#include <meshoptimizer.h>
#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "errors.hpp"
#include "mesh_gltf_extensions.hpp"

namespace spheremap::mesh_formats {

namespace {

constexpr const char* kMeshopt = "EXT_meshopt_compression";

bool isFallback(const nlohmann::json& buffer)
{
    if (!buffer.is_object() || buffer.contains("uri")) return false;
    const auto ext = buffer.find("extensions");
    if (ext == buffer.end() || !ext->is_object()) return false;
    const auto meshopt = ext->find(kMeshopt);
    return meshopt != ext->end() && meshopt->is_object() && meshopt->value("fallback", false) == true;
}

void appendWord(std::string& out, std::uint32_t word) { out.append(reinterpret_cast<const char*>(&word), 4); }

// A non-negative whole number no larger than `limit`, or fail.
std::size_t count(const tinygltf::Value& ext, const char* key, std::size_t limit, bool required,
                  const std::filesystem::path& path, const std::string& what)
{
    if (!ext.Has(key)) {
        if (required) fail(path, what + " has no " + key, kFix);
        return 0;
    }
    const tinygltf::Value& v = ext.Get(key);
    const double d = v.IsNumber() ? v.GetNumberAsDouble() : -1.0;
    if (!(d >= 0.0 && d <= double(limit) && d == std::floor(d)))
        fail(path, what + " has an invalid " + key, kFix);
    return std::size_t(d);
}

}  // namespace

bool mentions(std::string_view json, std::string_view extension)
{
    return json.find(extension) != std::string_view::npos;
}

std::string withMeshoptPlaceholders(const std::string& bytes, std::string_view json, bool binary)
{
    nlohmann::json document = nlohmann::json::parse(json, nullptr, false);
    if (!document.is_object() || !document.contains("buffers") || !document["buffers"].is_array()) return bytes;
    bool changed = false;
    for (auto& buffer : document["buffers"]) {
        if (!isFallback(buffer)) continue;
        buffer["uri"] = "data:application/octet-stream;base64,AAAAAA==";  // 4 zero bytes: it refuses none
        buffer["byteLength"] = 4;
        changed = true;
    }
    if (!changed) return bytes;
    std::string text = document.dump();
    if (!binary) return text;
    // GLB: header, the new JSON chunk (padded with spaces), then the other chunks as they were.
    text.resize((text.size() + 3) / 4 * 4, ' ');
    const std::size_t rest = 20 + json.size();
    const std::size_t restSize = bytes.size() > rest ? bytes.size() - rest : 0;
    std::string out;
    appendWord(out, 0x46546C67);
    appendWord(out, 2);
    appendWord(out, std::uint32_t(12 + 8 + text.size() + restSize));
    appendWord(out, std::uint32_t(text.size()));
    appendWord(out, 0x4E4F534A);
    out += text;
    if (restSize) out.append(bytes, rest, restSize);
    return out;
}

void decodeMeshopt(tinygltf::Model& model, const std::filesystem::path& path)
{
    std::size_t decodedBytes = 0;  // all views together stay within what a file may hold
    for (std::size_t id = 0; id < model.bufferViews.size(); ++id) {
        tinygltf::BufferView& view = model.bufferViews[id];
        const auto found = view.extensions.find(kMeshopt);
        if (found == view.extensions.end()) continue;
        const tinygltf::Value& ext = found->second;
        const std::string what = "buffer view " + std::to_string(id) + "'s " + kMeshopt;
        if (!ext.IsObject() || model.buffers.empty()) fail(path, what + " is not an object naming a buffer", kFix);
        const std::size_t buffer = count(ext, "buffer", model.buffers.size() - 1, true, path, what);
        const std::vector<unsigned char>& source = model.buffers[buffer].data;
        const std::size_t offset = count(ext, "byteOffset", source.size(), false, path, what);
        const std::size_t length = count(ext, "byteLength", source.size() - offset, true, path, what);
        const std::size_t stride = count(ext, "byteStride", 256, true, path, what);
        const std::size_t elements = count(ext, "count", kMaxFileBytes, true, path, what);
        const std::string mode = ext.Has("mode") && ext.Get("mode").IsString() ? ext.Get("mode").Get<std::string>() : "";
        const std::string filter =
            ext.Has("filter") && ext.Get("filter").IsString() ? ext.Get("filter").Get<std::string>() : "NONE";
        // The library asserts these; a file that breaks them is refused here.
        const bool indexSize = stride == 2 || stride == 4;
        if (mode == "ATTRIBUTES" ? stride == 0 || stride % 4 != 0
                                 : mode == "TRIANGLES" ? !indexSize || elements % 3 != 0
                                                       : mode != "INDICES" || !indexSize)
            fail(path, what + " has mode '" + mode + "' with byteStride " + std::to_string(stride), kFix);
        if (elements * stride > kMaxFileBytes - decodedBytes)
            fail(path, what + " decodes to more than " + std::to_string(kMaxFileBytes >> 20) + " MB",
                 "reduce the model, e.g. with Blender's Decimate modifier");
        decodedBytes += elements * stride;

        std::vector<unsigned char> out(elements * stride);
        const unsigned char* data = source.data() + offset;
        const int status = mode == "ATTRIBUTES" ? meshopt_decodeVertexBuffer(out.data(), elements, stride, data, length)
                           : mode == "TRIANGLES" ? meshopt_decodeIndexBuffer(out.data(), elements, stride, data, length)
                                                 : meshopt_decodeIndexSequence(out.data(), elements, stride, data, length);
        if (status != 0) fail(path, what + " cannot be decoded (damaged data)", kFix);
        if (filter == "OCTAHEDRAL" && mode == "ATTRIBUTES" && (stride == 4 || stride == 8))
            meshopt_decodeFilterOct(out.data(), elements, stride);
        else if (filter == "QUATERNION" && mode == "ATTRIBUTES" && stride == 8)
            meshopt_decodeFilterQuat(out.data(), elements, stride);
        else if (filter == "EXPONENTIAL" && mode == "ATTRIBUTES")
            meshopt_decodeFilterExp(out.data(), elements, stride);
        else if (filter != "NONE")
            fail(path, what + " has filter '" + filter + "' with byteStride " + std::to_string(stride), kFix);

        tinygltf::Buffer decoded;
        decoded.data = std::move(out);
        view.buffer = int(model.buffers.size());
        view.byteOffset = 0;
        view.byteLength = decoded.data.size();
        model.buffers.push_back(std::move(decoded));
    }
}

}  // namespace spheremap::mesh_formats
