// OBJ through tinyobjloader. The library reads any word it cannot parse (nan, inf, junk) as
// 0 and lets a face index wrap around int, so a cheap scan of the text comes first: it
// checks those, and counts vertices and triangles against the budget before decoding.
#include <algorithm>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <streambuf>
#include <unordered_map>

#include <glm/gtc/type_ptr.hpp>
#include <tiny_obj_loader.h>

#include "mesh_formats.hpp"

namespace spheremap::mesh_formats {

namespace {

namespace fs = std::filesystem;

bool isBlank(char c) { return c == ' ' || c == '\t'; }

// The next blank-separated word of `line` from `at`; empty at the end or at a comment.
std::string_view nextWord(std::string_view line, std::size_t& at)
{
    while (at < line.size() && isBlank(line[at])) ++at;
    if (at >= line.size() || line[at] == '#') return {};
    const std::size_t start = at;
    while (at < line.size() && !isBlank(line[at])) ++at;
    return line.substr(start, at - start);
}

struct ObjCounts {
    std::size_t vertices = 0, triangles = 0;
};

class ObjScan {
public:
    ObjScan(std::string_view text, const fs::path& path) : text_(text), path_(path) {}

    ObjCounts run()
    {
        std::size_t at = 0;
        while (at < text_.size()) {
            // Lines end at \n, \r\n or a lone \r, as tinyobjloader reads them.
            std::size_t end = at;
            while (end < text_.size() && text_[end] != '\n' && text_[end] != '\r') ++end;
            ++lineNumber_;
            line(text_.substr(at, end - at));
            at = end + (end + 1 < text_.size() && text_[end] == '\r' && text_[end + 1] == '\n' ? 2 : 1);
        }
        return counts_;
    }

private:
    [[noreturn]] void lineFail(const std::string& what) const
    {
        fail(path_, "line " + std::to_string(lineNumber_) + ": " + what, kFix);
    }

    void line(std::string_view text)
    {
        std::size_t at = 0;
        const std::string_view keyword = nextWord(text, at);
        if (keyword == "v") numbers(text, at, 3, 3, "a vertex needs x y z");
        else if (keyword == "vn") numbers(text, at, 3, 3, "a normal needs x y z");
        else if (keyword == "vt") numbers(text, at, 1, 2, "a texture coordinate needs u");
        else if (keyword == "f") face(text, at);
        if (keyword == "v") ++counts_.vertices;
    }

    // The first `needed` to `most` words are what the library reads as geometry: each must
    // be a finite number a float can hold.
    void numbers(std::string_view text, std::size_t at, int needed, int most, const char* missing)
    {
        for (int k = 0; k < most; ++k) {
            std::string_view word = nextWord(text, at);
            if (word.empty() && k < needed) lineFail(missing);
            if (word.empty()) return;
            const std::string written(word);
            if (word.front() == '+') word.remove_prefix(1);  // from_chars takes no plus sign
            double value = 0.0;
            const auto [end, error] = std::from_chars(word.data(), word.data() + word.size(), value);
            const bool tiny = error == std::errc::result_out_of_range &&
                              (written.find("e-") != std::string::npos || written.find("E-") != std::string::npos);
            if ((error != std::errc() && !tiny) || end != word.data() + word.size()) {
                if (error == std::errc::result_out_of_range) lineFail(written + " is too large for a float");
                lineFail("'" + written + "' is not a number");
            }
            if (std::isnan(value) || std::isinf(value)) lineFail("'" + written + "' is not a finite number");
            if (std::abs(value) > double(FLT_MAX)) lineFail(written + " is too large for a float");
        }
    }

    // Corner indices are "v", "v/vt", "v//vn" or "v/vt/vn"; each must fit an int, or the
    // library wraps it around to some other vertex.
    void face(std::string_view text, std::size_t at)
    {
        std::size_t corners = 0;
        for (std::string_view word = nextWord(text, at); !word.empty(); word = nextWord(text, at)) {
            ++corners;
            for (std::size_t start = 0; start <= word.size();) {
                const std::size_t slash = std::min(word.find('/', start), word.size());
                std::string_view part = word.substr(start, slash - start);
                if (!part.empty() && part.front() == '-') part.remove_prefix(1);
                long long value = 0;
                const auto [end, error] = std::from_chars(part.data(), part.data() + part.size(), value);
                if (error == std::errc::result_out_of_range || (error == std::errc() && value > INT32_MAX))
                    lineFail("face corner '" + std::string(word) + "': index " +
                             std::string(word.substr(start, slash - start)) + " is out of range");
                start = slash + 1;
            }
        }
        if (corners >= 3) counts_.triangles += corners - 2;
    }

    std::string_view text_;
    const fs::path& path_;
    std::size_t lineNumber_ = 0;
    ObjCounts counts_;
};

// The library reads from a stream: this one reads the text in place, without a copy.
struct TextBuffer : std::streambuf {
    explicit TextBuffer(std::string_view text)
    {
        char* start = const_cast<char*>(text.data());  // only ever read
        setg(start, start, start + text.size());
    }
};

struct ObjData {
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
};

ObjData parseObj(std::string_view text, bool triangulate, const fs::path& path)
{
    TextBuffer buffer(text);
    std::istream stream(&buffer);
    ObjData data;
    std::vector<tinyobj::material_t> materials;
    std::string warning, error;
    // No material reader: materials never matter here, and a missing .mtl is then no error.
    if (!tinyobj::LoadObj(&data.attrib, &data.shapes, &materials, &warning, &error, &stream, nullptr, triangulate,
                          false))
        fail(path, oneLine(error), kFix);
    return data;
}

// tinyobjloader keeps out-of-range indices (a warning at most) and resolves negative ones
// that reach before the start to negative numbers, so each is checked against its array.
void checkIndex(const fs::path& path, std::size_t face, int index, std::size_t count, const char* what,
                const char* plural)
{
    if (index >= 0 && std::size_t(index) < count) return;
    // Back to the number in the file: 1-based, or negative counting back from the end.
    const long long written = index >= 0 ? index + 1LL : index - static_cast<long long>(count);
    fail(path,
         "face " + std::to_string(face) + " uses " + what + " index " + std::to_string(written) +
             " but the file has " + std::to_string(count) + " " + plural,
         kFix);
}

// Checks the faces as written, so errors can name the face. True when some have more than
// three corners.
bool checkObjFaces(const ObjData& data, const fs::path& path)
{
    const tinyobj::attrib_t& attrib = data.attrib;
    std::size_t face = 0;
    bool polygons = false;
    for (const tinyobj::shape_t& shape : data.shapes) {
        const auto& indices = shape.mesh.indices;
        std::size_t at = 0;
        for (unsigned char corners : shape.mesh.num_face_vertices) {
            ++face;
            // The library counts corners in a byte: a bigger face makes the counts not add up.
            if (corners == 0 || at + corners > indices.size()) break;
            polygons = polygons || corners > 3;
            for (std::size_t k = at; k < at + corners; ++k) {
                const tinyobj::index_t& i = indices[k];
                checkIndex(path, face, i.vertex_index, attrib.vertices.size() / 3, "vertex", "vertices");
                if (i.texcoord_index != -1)  // -1: none given
                    checkIndex(path, face, i.texcoord_index, attrib.texcoords.size() / 2, "texture coordinate",
                               "texture coordinates");
                if (i.normal_index != -1)
                    checkIndex(path, face, i.normal_index, attrib.normals.size() / 3, "normal", "normals");
            }
            at += corners;
        }
        if (at != indices.size())
            fail(path, "face " + std::to_string(face) + " has more than 255 corners", "split it or export triangles");
    }
    return polygons;
}

struct Corner {
    int vertex, normal, uv;
    bool operator==(const Corner&) const = default;
};

struct CornerHash {
    std::size_t operator()(const Corner& c) const
    {
        return std::size_t(std::uint32_t(c.vertex)) * 0x9E3779B185EBCA87ull ^
               std::size_t(std::uint32_t(c.normal)) * 0xC2B2AE3D27D4EB4Full ^ std::size_t(std::uint32_t(c.uv));
    }
};

glm::vec3 unitOrZero(glm::vec3 n)
{
    const float length = glm::length(n);
    return length > 0.0f && std::isfinite(length) ? n / length : glm::vec3(0.0f);
}

}  // namespace

Mesh loadObjText(std::string_view text, const fs::path& path)
{
    const ObjCounts counts = ObjScan(text, path).run();
    checkBudget(path, counts.vertices, counts.triangles);
    ObjData data = parseObj(text, false, path);
    // Parsed untriangulated first: with bad indices the library silently drops quads.
    if (checkObjFaces(data, path)) data = parseObj(text, true, path);

    const tinyobj::attrib_t& attrib = data.attrib;
    std::size_t cornerCount = 0;
    for (const tinyobj::shape_t& shape : data.shapes) cornerCount += shape.mesh.indices.size();
    Mesh mesh;
    mesh.indices.reserve(cornerCount);
    mesh.vertices.reserve(std::min(cornerCount, attrib.vertices.size() / 3 + attrib.texcoords.size() / 2 + 1));
    std::unordered_map<Corner, std::uint32_t, CornerHash> corners;  // one vertex per distinct corner
    corners.reserve(mesh.vertices.capacity());
    for (const tinyobj::shape_t& shape : data.shapes) {
        for (const tinyobj::index_t& i : shape.mesh.indices) {
            const auto [it, added] = corners.try_emplace(Corner{i.vertex_index, i.normal_index, i.texcoord_index},
                                                         std::uint32_t(mesh.vertices.size()));
            mesh.indices.push_back(it->second);
            if (!added) continue;
            if (mesh.vertices.size() == kMaxVertices)  // distinct corners, past the vertices written
                checkBudget(path, corners.size(), counts.triangles);
            Vertex& v = mesh.vertices.emplace_back(
                Vertex{glm::vec3(0.0f), glm::vec3(0.0f), glm::vec2(std::numeric_limits<float>::quiet_NaN())});
            v.position = glm::make_vec3(&attrib.vertices[3 * std::size_t(i.vertex_index)]);
            for (int k = 0; k < 3; ++k)  // the scan saw the words; this catches what it read otherwise
                if (!std::isfinite(v.position[k]))
                    fail(path, "vertex " + std::to_string(i.vertex_index + 1) + " is not finite", kFix);
            if (i.normal_index >= 0)
                v.normal = unitOrZero(glm::make_vec3(&attrib.normals[3 * std::size_t(i.normal_index)]));
            if (i.texcoord_index >= 0) v.uv = glm::make_vec2(&attrib.texcoords[2 * std::size_t(i.texcoord_index)]);
        }
    }
    return finish(std::move(mesh), path);
}

}  // namespace spheremap::mesh_formats
