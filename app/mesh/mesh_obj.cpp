// OBJ through tinyobjloader's streaming reader (callbacks: no per-face allocations). The
// library reads any word it cannot parse (nan, inf, junk) as 0 and lets a face index wrap
// around int, so a cheap scan of the text comes first: it checks those, and counts
// vertices and triangles against the budget before decoding.
#include <algorithm>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <optional>
#include <streambuf>
#include <system_error>
#include <thread>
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
    std::size_t vertices = 0, triangles = 0, lines = 0;
};

// What a scan found wrong, by its line in the text scanned.
struct ScanProblem {
    std::size_t line;
    std::string what;
};

class ObjScan {
public:
    explicit ObjScan(std::string_view text) : text_(text) {}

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
        counts_.lines = lineNumber_;
        return counts_;
    }

private:
    [[noreturn]] void lineFail(const std::string& what) const { throw ScanProblem{lineNumber_, what}; }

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
            if (plainDecimal(word)) continue;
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

    // The common word, [-]digits[.digits] with at most 38 digits before the point: finite
    // and within a float, no need to convert it (the checks below say the same of it).
    static bool plainDecimal(std::string_view word)
    {
        std::size_t at = word.front() == '-' ? 1 : 0;
        const std::size_t integerStart = at;
        while (at < word.size() && word[at] >= '0' && word[at] <= '9') ++at;
        const std::size_t integerDigits = at - integerStart;
        if (integerDigits == 0 || integerDigits > 38) return false;
        if (at == word.size()) return true;
        if (word[at] != '.' || ++at == word.size()) return false;
        while (at < word.size() && word[at] >= '0' && word[at] <= '9') ++at;
        return at == word.size();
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
                if (part.size() <= 9) {  // below INT32_MAX whatever it holds
                    start = slash + 1;
                    continue;
                }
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
    std::size_t lineNumber_ = 0;
    ObjCounts counts_;
};

// The scan of a large file in two halves at once, split at a line end, the second on a
// thread of its own (about a tenth of the decoding time). The first problem in
// the file is the one reported, with its line in the file, as a scan of the whole would.
ObjCounts scanObj(std::string_view text, const fs::path& path)
{
    constexpr std::size_t kSplitAbove = std::size_t(1) << 20;
    const std::size_t newline = text.size() > kSplitAbove ? text.find('\n', text.size() / 2) : std::string_view::npos;
    const std::size_t split = newline == std::string_view::npos ? text.size() : newline + 1;
    ObjCounts second;
    std::optional<ScanProblem> secondProblem;
    std::exception_ptr secondError;
    auto scanSecond = [&] {
        try {
            second = ObjScan(text.substr(split)).run();
        } catch (ScanProblem& problem) {
            secondProblem = std::move(problem);
        } catch (...) {
            secondError = std::current_exception();
        }
    };
    bool secondHere = split == text.size();
    std::jthread other;
    if (!secondHere) {
        try {
            other = std::jthread(scanSecond);
        } catch (const std::system_error&) {  // no thread to be had: one after the other
            secondHere = true;
        }
    }
    ObjCounts first;
    try {
        first = ObjScan(text.substr(0, split)).run();
    } catch (const ScanProblem& problem) {
        fail(path, "line " + std::to_string(problem.line) + ": " + problem.what, kFix);
    }
    if (secondHere) scanSecond();
    if (other.joinable()) other.join();
    if (secondError) std::rethrow_exception(secondError);
    if (secondProblem)
        fail(path, "line " + std::to_string(first.lines + secondProblem->line) + ": " + secondProblem->what, kFix);
    return {first.vertices + second.vertices, first.triangles + second.triangles, first.lines + second.lines};
}

// The library reads from a stream: this one reads the text in place, without a copy.
struct TextBuffer : std::streambuf {
    explicit TextBuffer(std::string_view text)
    {
        char* start = const_cast<char*>(text.data());  // only ever read
        setg(start, start, start + text.size());
    }
};

struct Corner {
    int vertex, normal, uv;  // 0-based; -1 for none
    bool operator==(const Corner&) const = default;
};

struct CornerHash {
    std::size_t operator()(const Corner& c) const
    {
        return std::size_t(std::uint32_t(c.vertex)) * 0x9E3779B185EBCA87ull ^
               std::size_t(std::uint32_t(c.normal)) * 0xC2B2AE3D27D4EB4Full ^ std::size_t(std::uint32_t(c.uv));
    }
};

// Collects what the library's streaming reader hands over: no per-face allocations, no
// second copy of the file. Faces become triangle fans; their indices are resolved as OBJ
// says (1-based, or negative counting back from the last vertex so far) and checked
// against the whole file once it is read, so forward references work as elsewhere.
// While no corner names a normal or UV (the common case) corners are kept as bare vertex
// indices, renumbered in place into the mesh's index array at the end: a third of the
// memory of full corners, and no copy.
struct ObjBuilder {
    ObjBuilder(const fs::path& file, std::size_t triangles) : path(file), expectedTriangles(triangles) {}

    const fs::path& path;
    std::vector<float> positions, normals, uvs;  // 3, 3 and 2 per entry
    std::vector<std::uint32_t> vertexCorners;    // three per triangle, while every corner is bare
    std::vector<Corner> corners;                 // three per triangle, once one is not
    std::vector<std::uint32_t> faceOfTriangle;   // for messages, once some face is not a triangle
    bool facesAreTriangles = true;               // until then, triangle t is face t + 1
    std::size_t faces = 0;
    std::size_t expectedTriangles = 0;           // from the scan: what to reserve
    bool sharedCorners = true;                   // no corner names a normal or UV

    std::size_t triangles() const { return (sharedCorners ? vertexCorners.size() : corners.size()) / 3; }
    std::size_t faceOf(std::size_t triangle) const
    {
        return facesAreTriangles ? triangle + 1 : faceOfTriangle[triangle];
    }

    int resolve(int written, std::size_t sofar, const char* what, const char* plural) const
    {
        if (written > 0) return written - 1;
        const long long index = written == 0 ? -1 : static_cast<long long>(sofar) + written;
        if (index < 0)
            fail(path,
                 "face " + std::to_string(faces) + " uses " + what + " index " + std::to_string(written) + " but " +
                     std::to_string(sofar) + " " + plural + " come before it",
                 kFix);
        return int(index);
    }

    void addTriangle(const Corner& a, const Corner& b, const Corner& c)
    {
        auto bare = [](const Corner& k) { return k.normal < 0 && k.uv < 0; };
        if (sharedCorners && !(bare(a) && bare(b) && bare(c))) {  // from here on, full corners
            corners.reserve(3 * std::max(expectedTriangles, triangles() + 1));
            for (const std::uint32_t v : vertexCorners) corners.push_back(Corner{int(v), -1, -1});
            std::vector<std::uint32_t>().swap(vertexCorners);
            sharedCorners = false;
        }
        if (sharedCorners) vertexCorners.insert(vertexCorners.end(), {std::uint32_t(a.vertex), std::uint32_t(b.vertex), std::uint32_t(c.vertex)});
        else corners.insert(corners.end(), {a, b, c});
        if (!facesAreTriangles) faceOfTriangle.push_back(std::uint32_t(faces));
    }

    static ObjBuilder& of(void* user) { return *static_cast<ObjBuilder*>(user); }
    static void vertex(void* user, float x, float y, float z, float)
    {
        ObjBuilder& b = of(user);
        if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))  // the scan saw the words
            fail(b.path, "vertex " + std::to_string(b.positions.size() / 3 + 1) + " is not finite", kFix);
        b.positions.insert(b.positions.end(), {x, y, z});
    }
    static void normal(void* user, float x, float y, float z) { of(user).normals.insert(of(user).normals.end(), {x, y, z}); }
    static void uv(void* user, float u, float v, float) { of(user).uvs.insert(of(user).uvs.end(), {u, v}); }
    static void face(void* user, tinyobj::index_t* indices, int count)
    {
        ObjBuilder& b = of(user);
        if (count != 3 && b.facesAreTriangles) {  // triangle t is no longer face t + 1
            b.faceOfTriangle.reserve(b.expectedTriangles);
            for (std::size_t t = 0; t < b.triangles(); ++t) b.faceOfTriangle.push_back(std::uint32_t(t + 1));
            b.facesAreTriangles = false;
        }
        ++b.faces;
        if (count < 3) return;  // a point or a line draws nothing
        auto corner = [&](const tinyobj::index_t& i) {
            // 0 for a UV or normal means none was written; for a vertex, resolve() refuses it.
            if (i.vertex_index == 0)
                fail(b.path, "face " + std::to_string(b.faces) + " uses vertex index 0 (OBJ counts from 1)", kFix);
            return Corner{b.resolve(i.vertex_index, b.positions.size() / 3, "vertex", "vertices"),
                          i.normal_index == 0 ? -1 : b.resolve(i.normal_index, b.normals.size() / 3, "normal", "normals"),
                          i.texcoord_index == 0 ? -1
                                                : b.resolve(i.texcoord_index, b.uvs.size() / 2, "texture coordinate",
                                                            "texture coordinates")};
        };
        const Corner first = corner(indices[0]);
        Corner previous = corner(indices[1]);
        for (int k = 2; k < count; ++k) {
            const Corner next = corner(indices[k]);
            b.addTriangle(first, previous, next);
            previous = next;
        }
    }

    void checkRange(std::size_t triangle, int index, std::size_t count, const char* what, const char* plural) const
    {
        if (index < 0 || std::size_t(index) < count) return;
        fail(path,
             "face " + std::to_string(faceOf(triangle)) + " uses " + what + " index " + std::to_string(index + 1LL) +
                 " but the file has " + std::to_string(count) + " " + plural,
             kFix);
    }

    // One vertex per distinct (position, normal, UV) corner, numbered in order of first use.
    Mesh build()
    {
        const std::size_t vertexCount = positions.size() / 3, normalCount = normals.size() / 3, uvCount = uvs.size() / 2;
        Mesh mesh;
        auto add = [&](const Corner& c) {
            if (mesh.vertices.size() == kMaxVertices)  // distinct corners, past the vertices written
                checkBudget(path, kMaxVertices + 1, triangles());
            Vertex& v = mesh.vertices.emplace_back(
                Vertex{glm::make_vec3(&positions[3 * std::size_t(c.vertex)]), glm::vec3(0.0f),
                       glm::vec2(std::numeric_limits<float>::quiet_NaN())});
            if (c.normal >= 0) v.normal = unitOrZero(glm::make_vec3(&normals[3 * std::size_t(c.normal)]));
            if (c.uv >= 0) v.uv = glm::make_vec2(&uvs[2 * std::size_t(c.uv)]);
            return std::uint32_t(mesh.vertices.size() - 1);
        };
        if (sharedCorners) {  // the common case: a table by position, no hashing, renumbered in place
            for (std::size_t k = 0; k < vertexCorners.size(); ++k)
                checkRange(k / 3, int(vertexCorners[k]), vertexCount, "vertex", "vertices");
            std::vector<std::uint32_t> vertexOf(vertexCount, UINT32_MAX);
            mesh.vertices.reserve(vertexCount);
            for (std::uint32_t& corner : vertexCorners) {
                std::uint32_t& v = vertexOf[corner];
                if (v == UINT32_MAX) v = add(Corner{int(corner), -1, -1});
                corner = v;
            }
            mesh.indices = std::move(vertexCorners);
            return mesh;
        }
        for (std::size_t k = 0; k < corners.size(); ++k) {
            checkRange(k / 3, corners[k].vertex, vertexCount, "vertex", "vertices");
            checkRange(k / 3, corners[k].normal, normalCount, "normal", "normals");
            checkRange(k / 3, corners[k].uv, uvCount, "texture coordinate", "texture coordinates");
        }
        mesh.indices.reserve(corners.size());
        std::unordered_map<Corner, std::uint32_t, CornerHash> vertexOf;
        vertexOf.reserve(std::min(corners.size(), vertexCount + uvCount + normalCount));
        for (const Corner& c : corners) {
            const auto [it, added] = vertexOf.try_emplace(c, 0);
            if (added) it->second = add(c);
            mesh.indices.push_back(it->second);
        }
        return mesh;
    }

    static glm::vec3 unitOrZero(glm::vec3 n)
    {
        const float length = glm::length(n);
        return length > 0.0f && std::isfinite(length) ? n / length : glm::vec3(0.0f);
    }
};

}  // namespace

Mesh readObj(std::string_view text, const fs::path& path)
{
    const ObjCounts counts = scanObj(text, path);
    checkBudget(path, counts.vertices, counts.triangles);
    ObjBuilder builder(path, counts.triangles);
    builder.positions.reserve(3 * counts.vertices);
    builder.vertexCorners.reserve(3 * counts.triangles);
    tinyobj::callback_t callback;
    callback.vertex_cb = ObjBuilder::vertex;
    callback.normal_cb = ObjBuilder::normal;
    callback.texcoord_cb = ObjBuilder::uv;
    callback.index_cb = ObjBuilder::face;
    TextBuffer buffer(text);
    std::istream stream(&buffer);
    std::string warning, error;
    // No material reader: materials never matter here, and a missing .mtl is then no error.
    if (!tinyobj::LoadObjWithCallback(stream, callback, &builder, nullptr, &warning, &error))
        fail(path, oneLine(error), kFix);
    return builder.build();
}

}  // namespace spheremap::mesh_formats
