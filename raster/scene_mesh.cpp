// OBJ (tinyobjloader), glTF 2.0 (tinygltf) and PNG/JPEG (stb_image) for the scene file.
#include "raster/scene_mesh.hpp"

#include <stb_image.h>
#include <tiny_gltf.h>
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <system_error>

#include "raster/host_math.hpp"

namespace hab::scene_detail {

namespace fs = std::filesystem;

std::string excerpt(std::string_view text, size_t max_bytes) {
    std::string out;
    for (size_t i = 0; i < text.size() && i < max_bytes; ++i) {
        const unsigned char c = static_cast<unsigned char>(text[i]);
        if (c < 0x20 || c == 0x7f) {
            static const char* hex = "0123456789abcdef";
            out += "\\x";
            out += hex[c >> 4];
            out += hex[c & 15];
        } else {
            out += static_cast<char>(c);
        }
    }
    if (text.size() > max_bytes) out += "…";
    return out;
}

namespace {

std::string first_line(const std::string& text) {
    std::string s = text;
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
    const size_t newline = s.find('\n');
    return excerpt(newline == std::string::npos ? s : s.substr(0, newline), 200);
}

bool finite_point(const Vec3f& p) {
    for (double v : p) {
        if (!std::isfinite(v) || std::abs(v) > kMaxCoordinate) return false;
    }
    return true;
}

}  // namespace

bool triangle_normal(const std::array<Vec3f, 3>& p, Vec3f& normal) {
    const Vec3f c = cross(sub(p[1], p[0]), sub(p[2], p[0]));
    const double l = length(c);
    if (!(l > 0.0) || !std::isfinite(l)) return false;
    normal = {c[0] / l, c[1] / l, c[2] / l};
    return std::isfinite(normal[0]) && std::isfinite(normal[1]) && std::isfinite(normal[2]);
}

std::vector<unsigned char> read_file_bytes(const fs::path& file, std::uintmax_t limit, const std::string& prefix) {
    std::error_code error;
    const fs::file_status status = fs::status(file, error);
    if (error || !fs::exists(status)) {
        throw SceneFileError(prefix + "cannot read '" + file.string() + "': no such file");
    }
    if (!fs::is_regular_file(status)) throw SceneFileError(prefix + "cannot read '" + file.string() + "': not a file");
    const std::uintmax_t size = fs::file_size(file, error);
    if (error) throw SceneFileError(prefix + "cannot read '" + file.string() + "': " + error.message());
    if (size > limit) {
        throw SceneFileError(prefix + "'" + file.string() + "' is " + std::to_string(size) + " bytes, more than the " +
                             std::to_string(limit) + " allowed");
    }
    std::ifstream in(file, std::ios::binary);
    if (!in) throw SceneFileError(prefix + "cannot read '" + file.string() + "': " + std::strerror(errno));
    std::vector<unsigned char> bytes(static_cast<size_t>(size));
    if (size > 0) in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
    if (!in && size > 0) throw SceneFileError(prefix + "cannot read '" + file.string() + "'");
    return bytes;
}

Texture decode_texture(const unsigned char* bytes, size_t size, const std::string& source, bool srgb,
                       const std::string& prefix) {
    if (size > static_cast<size_t>(std::numeric_limits<int>::max())) throw SceneFileError(prefix + "image too large");
    const int length = static_cast<int>(size);
    int width = 0, height = 0, components = 0;
    if (stbi_info_from_memory(bytes, length, &width, &height, &components) == 0) {
        throw SceneFileError(prefix + "not a PNG or JPEG image (" + stbi_failure_reason() + ")");
    }
    if (width < 1 || height < 1 || width > kMaxTextureSide || height > kMaxTextureSide ||
        static_cast<long long>(width) * height > kMaxTextureTexels) {
        throw SceneFileError(prefix + "image of " + std::to_string(width) + "x" + std::to_string(height) +
                             " texels; at most " + std::to_string(kMaxTextureSide) + " a side and " +
                             std::to_string(kMaxTextureTexels) + " texels");
    }
    int w = 0, h = 0, c = 0;
    stbi_uc* pixels = stbi_load_from_memory(bytes, length, &w, &h, &c, 3);
    if (pixels == nullptr) throw SceneFileError(prefix + "cannot decode the image (" + stbi_failure_reason() + ")");
    if (w != width || h != height) {
        stbi_image_free(pixels);
        throw SceneFileError(prefix + "cannot decode the image (inconsistent size)");
    }
    // The 256 values of a byte, decoded once.
    float table[256];
    for (int i = 0; i < 256; ++i) {
        const double e = i / 255.0;
        table[i] = static_cast<float>(!srgb ? e : e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4));
    }
    Texture texture;
    texture.source = source;
    texture.width = width;
    texture.height = height;
    const size_t count = static_cast<size_t>(width) * static_cast<size_t>(height) * 3;
    texture.rgb.resize(count);
    for (size_t i = 0; i < count; ++i) texture.rgb[i] = table[pixels[i]];
    stbi_image_free(pixels);
    return texture;
}

// --- OBJ -----------------------------------------------------------------------------------

LoadedMesh load_obj(const fs::path& file, const std::string& scene_name, const std::string& display,
                    size_t triangle_budget) {
    const std::vector<unsigned char> bytes = read_file_bytes(file, kMaxMeshFileBytes, scene_name + ": " + display + ": ");
    const std::string text(bytes.begin(), bytes.end());
    const auto fail_at = [&](size_t line, const std::string& problem) -> SceneFileError {
        return SceneFileError(scene_name + ": " + display + (line > 0 ? ":" + std::to_string(line) : std::string()) +
                              ": " + problem);
    };

    // The lines of `v` and `f` statements, for messages, and the vertices' own check: tinyobjloader
    // reads "nan" as 0, so non-finite coordinates are caught here.
    std::vector<size_t> face_lines;
    {
        size_t line = 0, begin = 0;
        while (begin < text.size()) {
            size_t end = text.find('\n', begin);
            if (end == std::string::npos) end = text.size();
            ++line;
            size_t i = begin;
            while (i < end && (text[i] == ' ' || text[i] == '\t')) ++i;
            const bool statement_v = i + 1 < end && text[i] == 'v' && (text[i + 1] == ' ' || text[i + 1] == '\t');
            const bool statement_f = i + 1 < end && text[i] == 'f' && (text[i + 1] == ' ' || text[i + 1] == '\t');
            if (statement_f) face_lines.push_back(line);
            if (statement_v) {
                std::string fields = text.substr(i + 1, end - i - 1);
                const char* cursor = fields.c_str();
                for (int k = 0; k < 3; ++k) {
                    char* after = nullptr;
                    const double value = std::strtod(cursor, &after);
                    if (after == cursor) throw fail_at(line, "a vertex needs three numbers");
                    if (!std::isfinite(value) || std::abs(value) > kMaxCoordinate) {
                        throw fail_at(line, "vertex coordinate is not a finite number of magnitude at most 1e6");
                    }
                    cursor = after;
                }
            }
            begin = end + 1;
        }
    }

    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    std::string warn, err;
    std::istringstream in(text);
    // No material reader: usemtl/mtllib are ignored (the scene file names the material).
    const bool ok = tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &in, nullptr, /*triangulate=*/false,
                                     /*default_vcols_fallback=*/false);
    if (!ok) throw fail_at(0, "not a valid OBJ file: " + first_line(err.empty() ? warn : err));

    const size_t vertex_count = attrib.vertices.size() / 3;
    const size_t texcoord_count = attrib.texcoords.size() / 2;
    size_t faces = 0;
    for (const tinyobj::shape_t& shape : shapes) faces += shape.mesh.num_face_vertices.size();
    const bool lines_known = faces == face_lines.size();

    LoadedMesh mesh;
    size_t face = 0;
    for (const tinyobj::shape_t& shape : shapes) {
        size_t first = 0;
        for (size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f, ++face) {
            const size_t line = lines_known ? face_lines[face] : 0;
            const size_t n = shape.mesh.num_face_vertices[f];
            if (n < 3) throw fail_at(line, "a face needs at least three vertices");
            if (first + n > shape.mesh.indices.size()) throw fail_at(line, "face indices out of range");
            Vec3f points[2];
            Vec2d uvs[2];
            const auto corner = [&](size_t k, Vec3f& p, Vec2d& uv) {
                const tinyobj::index_t& index = shape.mesh.indices[first + k];
                if (index.vertex_index < 0 || static_cast<size_t>(index.vertex_index) >= vertex_count) {
                    throw fail_at(line, "vertex index out of range (the file has " + std::to_string(vertex_count) +
                                            " vertices)");
                }
                const size_t v = static_cast<size_t>(index.vertex_index) * 3;
                p = {static_cast<double>(attrib.vertices[v]), static_cast<double>(attrib.vertices[v + 1]),
                     static_cast<double>(attrib.vertices[v + 2])};
                if (!finite_point(p)) throw fail_at(line, "vertex is not finite");
                uv = {0.0, 0.0};
                if (index.texcoord_index >= 0) {
                    if (static_cast<size_t>(index.texcoord_index) >= texcoord_count) {
                        throw fail_at(line, "texture coordinate index out of range");
                    }
                    const size_t t = static_cast<size_t>(index.texcoord_index) * 2;
                    uv = {static_cast<double>(attrib.texcoords[t]), static_cast<double>(attrib.texcoords[t + 1])};
                    if (!std::isfinite(uv[0]) || !std::isfinite(uv[1])) throw fail_at(line, "texture coordinate is not finite");
                }
            };
            corner(0, points[0], uvs[0]);
            corner(1, points[1], uvs[1]);
            for (size_t k = 2; k < n; ++k) {  // a fan around the first corner
                MeshTriangle triangle;
                triangle.p[0] = points[0];
                triangle.uv[0] = uvs[0];
                triangle.p[1] = points[1];
                triangle.uv[1] = uvs[1];
                corner(k, triangle.p[2], triangle.uv[2]);
                points[1] = triangle.p[2];
                uvs[1] = triangle.uv[2];
                Vec3f normal;
                if (!triangle_normal(triangle.p, normal)) {
                    ++mesh.degenerate_dropped;
                    continue;
                }
                if (mesh.triangles.size() >= triangle_budget) {
                    throw fail_at(line, "more than " + std::to_string(kMaxTriangles) + " triangles in the scene");
                }
                mesh.triangles.push_back(triangle);
            }
            first += n;
        }
    }
    if (mesh.triangles.empty()) {
        throw fail_at(0, faces == 0 ? "no faces" : "no faces of non-zero area");
    }
    return mesh;
}

// --- glTF ----------------------------------------------------------------------------------

namespace {


constexpr Affine kIdentity = kIdentityAffine;


// Keeps the encoded bytes: decode_texture decodes them (the scene decides sRGB and the limits).
bool keep_encoded_image(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                        const unsigned char* bytes, int size, void*) {
    if (bytes == nullptr || size <= 0) return false;
    image->image.assign(bytes, bytes + size);
    image->as_is = true;
    return true;
}

class GltfReader {
public:
    GltfReader(const tinygltf::Model& model, std::string scene_name, std::string display, size_t budget)
        : model_(model), scene_name_(std::move(scene_name)), display_(std::move(display)), budget_(budget) {}

    SceneFileError fail(const std::string& pointer, const std::string& problem) const {
        return SceneFileError(scene_name_ + ": " + display_ + "#" + pointer + ": " + problem);
    }

    LoadedMesh read() {
        int scene = model_.defaultScene;
        if (scene < 0 && !model_.scenes.empty()) scene = 0;
        if (scene >= static_cast<int>(model_.scenes.size())) throw fail("/scene", "no such scene");
        if (scene < 0) {  // no scene: every mesh as it is
            for (size_t m = 0; m < model_.meshes.size(); ++m) add_mesh(static_cast<int>(m), kIdentity);
        } else {
            for (int node : model_.scenes[static_cast<size_t>(scene)].nodes) visit(node, kIdentity, 0);
        }
        if (mesh_.triangles.empty()) throw fail("", "no triangles of non-zero area");
        return std::move(mesh_);
    }

private:
    void visit(int node_index, const Affine& parent, int depth) {
        const std::string pointer = "/nodes/" + std::to_string(node_index);
        if (node_index < 0 || node_index >= static_cast<int>(model_.nodes.size())) throw fail(pointer, "no such node");
        if (depth > 32) throw fail(pointer, "node hierarchy deeper than 32 (a cycle?)");
        if (++visits_ > 100000) throw fail(pointer, "more than 100000 node instances");
        const tinygltf::Node& node = model_.nodes[static_cast<size_t>(node_index)];
        const Affine world = compose(parent, local_matrix(node, pointer));
        if (node.mesh >= 0) add_mesh(node.mesh, world);
        for (int child : node.children) visit(child, world, depth + 1);
    }

    Affine local_matrix(const tinygltf::Node& node, const std::string& pointer) const {
        Affine m = kIdentity;
        const auto check = [&](const std::vector<double>& values, const char* what) {
            for (double v : values) {
                if (!std::isfinite(v) || std::abs(v) > kMaxCoordinate) throw fail(pointer + "/" + what, "not finite");
            }
        };
        if (node.matrix.size() == 16) {
            check(node.matrix, "matrix");
            for (int r = 0; r < 3; ++r) {
                for (int c = 0; c < 4; ++c) m[r][c] = node.matrix[static_cast<size_t>(c * 4 + r)];  // column-major
            }
            return m;
        }
        check(node.translation, "translation");
        check(node.rotation, "rotation");
        check(node.scale, "scale");
        double x = 0, y = 0, z = 0, w = 1;
        if (node.rotation.size() == 4) {
            x = node.rotation[0], y = node.rotation[1], z = node.rotation[2], w = node.rotation[3];
            const double n = std::sqrt(x * x + y * y + z * z + w * w);
            if (!(n > 0.0)) throw fail(pointer + "/rotation", "not a unit quaternion");
            x /= n, y /= n, z /= n, w /= n;
        }
        const double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
                                {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
                                {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}};
        const double s[3] = {node.scale.size() == 3 ? node.scale[0] : 1.0, node.scale.size() == 3 ? node.scale[1] : 1.0,
                             node.scale.size() == 3 ? node.scale[2] : 1.0};
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) m[i][j] = r[i][j] * s[j];
            m[i][3] = node.translation.size() == 3 ? node.translation[static_cast<size_t>(i)] : 0.0;
        }
        return m;
    }

    // The bytes of accessor `index`: element k at data + k * stride, `element` bytes each.
    struct View {
        const unsigned char* data = nullptr;
        size_t count = 0;
        size_t stride = 0;
    };
    View accessor_view(int index, const std::string& pointer, int type, std::initializer_list<int> component_types) const {
        if (index < 0 || index >= static_cast<int>(model_.accessors.size())) throw fail(pointer, "no such accessor");
        const std::string where = "/accessors/" + std::to_string(index);
        const tinygltf::Accessor& a = model_.accessors[static_cast<size_t>(index)];
        if (a.sparse.isSparse) throw fail(where, "sparse accessors are not supported");
        if (a.type != type) throw fail(where + "/type", "unexpected accessor type");
        if (std::find(component_types.begin(), component_types.end(), a.componentType) == component_types.end()) {
            throw fail(where + "/componentType", "unsupported component type " + std::to_string(a.componentType));
        }
        if (a.bufferView < 0 || a.bufferView >= static_cast<int>(model_.bufferViews.size())) {
            throw fail(where + "/bufferView", "no such buffer view");
        }
        const tinygltf::BufferView& v = model_.bufferViews[static_cast<size_t>(a.bufferView)];
        if (v.buffer < 0 || v.buffer >= static_cast<int>(model_.buffers.size())) {
            throw fail("/bufferViews/" + std::to_string(a.bufferView) + "/buffer", "no such buffer");
        }
        const std::vector<unsigned char>& buffer = model_.buffers[static_cast<size_t>(v.buffer)].data;
        const size_t element = static_cast<size_t>(tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType))) *
                               static_cast<size_t>(tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type)));
        const size_t stride = v.byteStride == 0 ? element : v.byteStride;
        if (stride < element) throw fail(where, "byte stride smaller than an element");
        // Every element lies inside the view, and the view inside the buffer (no overflow).
        if (v.byteOffset > buffer.size() || v.byteLength > buffer.size() - v.byteOffset) {
            throw fail("/bufferViews/" + std::to_string(a.bufferView), "buffer view outside its buffer");
        }
        if (a.count == 0) throw fail(where + "/count", "no elements");
        if (a.byteOffset > v.byteLength || element > v.byteLength - a.byteOffset ||
            (a.count - 1) > (v.byteLength - a.byteOffset - element) / stride) {
            throw fail(where, "accessor outside its buffer view");
        }
        return View{buffer.data() + v.byteOffset + a.byteOffset, a.count, stride};
    }

    static float read_float(const unsigned char* p) {
        float f;
        std::memcpy(&f, p, sizeof f);
        return f;
    }

    int material_slot(int material) {
        const std::string pointer = "/materials/" + std::to_string(material);
        if (material < 0 || material >= static_cast<int>(model_.materials.size())) throw fail(pointer, "no such material");
        if (auto it = material_slots_.find(material); it != material_slots_.end()) return it->second;
        const tinygltf::PbrMetallicRoughness& pbr = model_.materials[static_cast<size_t>(material)].pbrMetallicRoughness;
        MeshMaterial out;
        if (pbr.baseColorFactor.size() >= 3) {
            for (int c = 0; c < 3; ++c) {
                const double v = pbr.baseColorFactor[static_cast<size_t>(c)];
                if (!(v >= 0.0 && v <= 1.0)) {
                    throw fail(pointer + "/pbrMetallicRoughness/baseColorFactor", "must be in [0, 1]");
                }
                out.reflectance[static_cast<size_t>(c)] = v;
            }
        }
        if (pbr.baseColorTexture.index >= 0) {
            const std::string where = pointer + "/pbrMetallicRoughness/baseColorTexture";
            if (pbr.baseColorTexture.texCoord != 0) throw fail(where + "/texCoord", "only TEXCOORD_0 is supported");
            const int t = pbr.baseColorTexture.index;
            if (t >= static_cast<int>(model_.textures.size())) throw fail(where + "/index", "no such texture");
            const int source = model_.textures[static_cast<size_t>(t)].source;
            if (source < 0 || source >= static_cast<int>(model_.images.size())) {
                throw fail("/textures/" + std::to_string(t) + "/source", "no such image");
            }
            if (auto it = image_slots_.find(source); it != image_slots_.end()) {
                out.image = it->second;
            } else {
                const tinygltf::Image& image = model_.images[static_cast<size_t>(source)];
                if (image.image.empty()) throw fail("/images/" + std::to_string(source), "the image could not be read");
                out.image = static_cast<int>(mesh_.images.size());
                mesh_.images.push_back(MeshImage{display_ + "#/images/" + std::to_string(source), image.image});
                image_slots_[source] = out.image;
            }
        }
        const int slot = static_cast<int>(mesh_.materials.size());
        mesh_.materials.push_back(out);
        material_slots_[material] = slot;
        return slot;
    }

    void add_mesh(int mesh_index, const Affine& world) {
        const std::string mesh_pointer = "/meshes/" + std::to_string(mesh_index);
        if (mesh_index < 0 || mesh_index >= static_cast<int>(model_.meshes.size())) throw fail(mesh_pointer, "no such mesh");
        const bool mirrored = determinant(world) < 0.0;
        const std::vector<tinygltf::Primitive>& primitives = model_.meshes[static_cast<size_t>(mesh_index)].primitives;
        for (size_t pi = 0; pi < primitives.size(); ++pi) {
            const tinygltf::Primitive& prim = primitives[pi];
            const std::string pointer = mesh_pointer + "/primitives/" + std::to_string(pi);
            if (prim.mode != -1 && prim.mode != TINYGLTF_MODE_TRIANGLES) {
                throw fail(pointer + "/mode", "only triangles (mode 4) are supported, got mode " + std::to_string(prim.mode));
            }
            const auto position = prim.attributes.find("POSITION");
            if (position == prim.attributes.end()) throw fail(pointer + "/attributes", "no POSITION");
            const View positions = accessor_view(position->second, pointer + "/attributes/POSITION", TINYGLTF_TYPE_VEC3,
                                                 {TINYGLTF_COMPONENT_TYPE_FLOAT});
            View texcoords;
            if (const auto t = prim.attributes.find("TEXCOORD_0"); t != prim.attributes.end()) {
                texcoords = accessor_view(t->second, pointer + "/attributes/TEXCOORD_0", TINYGLTF_TYPE_VEC2,
                                          {TINYGLTF_COMPONENT_TYPE_FLOAT});
                if (texcoords.count != positions.count) {
                    throw fail(pointer + "/attributes/TEXCOORD_0", "not as many texture coordinates as positions");
                }
            }
            View indices;
            int index_type = 0;
            if (prim.indices >= 0) {
                indices = accessor_view(prim.indices, pointer + "/indices", TINYGLTF_TYPE_SCALAR,
                                        {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                                         TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT});
                index_type = model_.accessors[static_cast<size_t>(prim.indices)].componentType;
            }
            const size_t corners = prim.indices >= 0 ? indices.count : positions.count;
            if (corners % 3 != 0) throw fail(pointer, "the vertex count is not a multiple of 3");
            const int material = prim.material >= 0 ? material_slot(prim.material) : -1;
            const auto index_at = [&](size_t k) -> size_t {
                if (prim.indices < 0) return k;
                const unsigned char* p = indices.data + k * indices.stride;
                size_t value = 0;
                if (index_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) {
                    value = *p;
                } else if (index_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
                    uint16_t v;
                    std::memcpy(&v, p, sizeof v);
                    value = v;
                } else {
                    uint32_t v;
                    std::memcpy(&v, p, sizeof v);
                    value = v;
                }
                if (value >= positions.count) throw fail(pointer + "/indices", "index " + std::to_string(value) + " out of range");
                return value;
            };
            for (size_t k = 0; k < corners; k += 3) {
                MeshTriangle triangle;
                triangle.material = material;
                for (size_t c = 0; c < 3; ++c) {
                    const size_t v = index_at(k + c);
                    const unsigned char* p = positions.data + v * positions.stride;
                    const double x = read_float(p), y = read_float(p + 4), z = read_float(p + 8);
                    if (!finite_point({x, y, z})) {
                        throw fail(pointer + "/attributes/POSITION", "vertex " + std::to_string(v) + " is not finite");
                    }
                    for (int r = 0; r < 3; ++r) {
                        triangle.p[c][static_cast<size_t>(r)] = world[r][0] * x + world[r][1] * y + world[r][2] * z + world[r][3];
                    }
                    if (texcoords.data != nullptr) {
                        const unsigned char* q = texcoords.data + v * texcoords.stride;
                        const double u = read_float(q), t = read_float(q + 4);
                        if (!std::isfinite(u) || !std::isfinite(t)) {
                            throw fail(pointer + "/attributes/TEXCOORD_0", "texture coordinate is not finite");
                        }
                        triangle.uv[c] = {u, 1.0 - t};  // glTF's v runs down the image, OBJ's up
                    }
                }
                if (mirrored) {
                    std::swap(triangle.p[1], triangle.p[2]);
                    std::swap(triangle.uv[1], triangle.uv[2]);
                }
                if (!finite_point(triangle.p[0]) || !finite_point(triangle.p[1]) || !finite_point(triangle.p[2])) {
                    throw fail(pointer, "a transformed vertex is not finite or beyond 1e6");
                }
                Vec3f normal;
                if (!triangle_normal(triangle.p, normal)) {
                    ++mesh_.degenerate_dropped;
                    continue;
                }
                if (mesh_.triangles.size() >= budget_) {
                    throw fail(pointer, "more than " + std::to_string(kMaxTriangles) + " triangles in the scene");
                }
                mesh_.triangles.push_back(triangle);
            }
        }
    }

    const tinygltf::Model& model_;
    std::string scene_name_;
    std::string display_;
    size_t budget_;
    size_t visits_ = 0;
    LoadedMesh mesh_;
    std::map<int, int> material_slots_;
    std::map<int, int> image_slots_;
};

}  // namespace

LoadedMesh load_gltf(const fs::path& file, const std::string& scene_name, const std::string& display,
                     size_t triangle_budget) {
    const std::vector<unsigned char> bytes = read_file_bytes(file, kMaxMeshFileBytes, scene_name + ": " + display + ": ");
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(keep_encoded_image, nullptr);
    tinygltf::Model model;
    std::string err, warn;
    const std::string base = file.parent_path().string();
    const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
    bool ok = false;
    try {
        ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), static_cast<unsigned int>(bytes.size()), base)
                    : loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                                 static_cast<unsigned int>(bytes.size()), base);
    } catch (const std::exception& error) {
        throw SceneFileError(scene_name + ": " + display + ": not a valid glTF file: " + first_line(error.what()));
    }
    if (!ok) {
        throw SceneFileError(scene_name + ": " + display + ": not a valid glTF file: " +
                             first_line(err.empty() ? warn : err));
    }
    return GltfReader(model, scene_name, display, triangle_budget).read();
}

}  // namespace hab::scene_detail
