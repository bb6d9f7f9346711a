// The JSON scene file (docs/formats.md, "Scene files") to a TriangleScene.
#include "raster/scene_file.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <new>
#include <numbers>
#include <optional>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string_view>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "raster/host_math.hpp"
#include "raster/scene_mesh.hpp"
#include "shaders/shared_layout.h"

namespace hab {

namespace fs = std::filesystem;

namespace {

using json = nlohmann::json;
using namespace scene_detail;

constexpr size_t kMaxSceneFileBytes = size_t{64} << 20;
constexpr size_t kMaxNesting = 64;
constexpr size_t kMaxObjects = 4096;
constexpr size_t kMaxMaterials = 4096;
constexpr size_t kMaxStringBytes = 4096;


// One JSON pointer reference token (RFC 6901), printable.
std::string token(std::string_view key) {
    std::string escaped;
    for (char c : key) {
        if (c == '~') escaped += "~0";
        else if (c == '/') escaped += "~1";
        else escaped += c;
    }
    return excerpt(escaped);
}

std::string format_double(double v) { return fmt::format("{}", v); }

bool finite_unit(const Vec3f& a) { return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]); }

constexpr Affine kIdentity = kIdentityAffine;

// x ↦ translate + R(axis, degrees) · (scale ⊙ x) as a matrix (Rodrigues' formula).
Affine pose_matrix(const RigidPose& pose) {
    const double theta = pose.degrees * std::numbers::pi / 180.0;
    const double c = std::cos(theta), s = std::sin(theta), t = 1.0 - c;
    const double x = pose.axis[0], y = pose.axis[1], z = pose.axis[2];
    const double r[3][3] = {{t * x * x + c, t * x * y - s * z, t * x * z + s * y},
                            {t * x * y + s * z, t * y * y + c, t * y * z - s * x},
                            {t * x * z - s * y, t * y * z + s * x, t * z * z + c}};
    Affine m{};
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) m[i][j] = r[i][j] * pose.scale[static_cast<size_t>(j)];
        m[i][3] = pose.translate[static_cast<size_t>(i)];
    }
    return m;
}

struct Material {
    Vec3f albedo{0.5, 0.5, 0.5};
    int texture = -1;
};

struct Transform {
    bool has_matrix = false;
    Affine matrix = kIdentity;
    RigidPose pose;
    bool has_rotate = false;
    bool has_translate = false;
    bool has_scale = false;
    Affine to_world() const { return has_matrix ? matrix : pose_matrix(pose); }
};

// A quad of a built-in shape, in the shape's local space: corner = origin + x·ex + y·ey.
struct LocalSquare {
    Vec3f origin, ex, ey;
};

const std::vector<LocalSquare>& shape_squares(const std::string& shape) {
    static const std::vector<LocalSquare> rectangle = {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}};
    // Mitsuba's cube [-1, 1]^3, faces in the order of raster/cornell_box.cpp (ex × ey outward).
    static const std::vector<LocalSquare> cube = {
        {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},  {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}}, {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
        {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}}, {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}},  {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}};
    return shape == "cube" ? cube : rectangle;
}

class Parser {
public:
    Parser(fs::path base, std::string source, SceneFileStats* stats)
        : base_(std::move(base)), source_(std::move(source)), stats_(stats) {}

    TriangleScene parse(std::string_view text) {
        if (text.size() > kMaxSceneFileBytes) {
            throw SceneFileError(source_ + ": top level: the file is " + std::to_string(text.size()) +
                                 " bytes, more than the " + std::to_string(kMaxSceneFileBytes) + " allowed");
        }
        const json root = parse_json(text);
        keys(root, "", {"name", "description", "film", "radiance_bound", "camera", "materials", "objects", "lights"});

        TriangleScene scene;
        scene.info.name = root.contains("name") ? string(root["name"], "/name") : fs::path(source_).stem().string();
        if (scene.info.name.empty()) throw fail("/name", "must not be empty");
        scene.info.description =
            root.contains("description") ? string(root["description"], "/description") : "scene file " + source_;
        scene.info.default_width = 256;
        scene.info.default_height = 256;
        if (root.contains("film")) {
            const json& film = root["film"];
            keys(film, "/film", {"width", "height"});
            if (film.contains("width")) scene.info.default_width = integer(film["width"], "/film/width", 1, 16384);
            if (film.contains("height")) scene.info.default_height = integer(film["height"], "/film/height", 1, 16384);
        }

        if (!root.contains("camera")) throw fail("", "no camera");
        scene.camera = camera(root["camera"], "/camera");

        if (root.contains("materials")) materials(root["materials"], "/materials", scene);

        if (root.contains("objects")) {
            const json& objects = root["objects"];
            if (!objects.is_array()) throw fail("/objects", "must be an array, got " + type_of(objects));
            if (objects.size() > kMaxObjects) throw fail("/objects", "more than " + std::to_string(kMaxObjects) + " objects");
            for (size_t i = 0; i < objects.size(); ++i) {
                object_id_ = static_cast<int>(i);  // ALGORITHM.md §9: each entry is one object
                object(objects[i], "/objects/" + std::to_string(i), scene);
            }
        }

        if (!root.contains("lights")) throw fail("", "no lights (a scene needs at least one)");
        const json& lights = root["lights"];
        if (!lights.is_array()) throw fail("/lights", "must be an array, got " + type_of(lights));
        if (lights.empty() || lights.size() > HAB_MAX_LIGHTS) {
            throw fail("/lights", "must hold 1 to " + std::to_string(HAB_MAX_LIGHTS) + " lights, got " +
                                      std::to_string(lights.size()));
        }
        int light_samples = 0;
        for (size_t i = 0; i < lights.size(); ++i) {
            light(lights[i], "/lights/" + std::to_string(i), scene);
            light_samples += scene.lights.back().splitting();
        }
        if (light_samples > HAB_MAX_LIGHT_SAMPLES) {
            throw fail("/lights", "the lights' splitting adds up to " + std::to_string(light_samples) +
                                      " light samples; at most " + std::to_string(HAB_MAX_LIGHT_SAMPLES));
        }

        if (root.contains("radiance_bound")) {
            scene.info.radiance_bound =
                static_cast<float>(number(root["radiance_bound"], "/radiance_bound", 1e-6, 1e30));
        } else {
            // Nothing the camera sees directly is brighter than the brightest light (direct
            // lighting only): the largest channel of any light's radiance.
            double bound = 0.0;
            for (const QuadLight& q : scene.lights) bound = std::max({bound, q.radiance[0], q.radiance[1], q.radiance[2]});
            scene.info.radiance_bound = static_cast<float>(bound);
        }
        scene.info.sample_dimensions = sample_layout(scene).dimensions;
        declare_split_shading(scene.info, scene.lights);
        if (stats_ != nullptr) stats_->degenerate_triangles_dropped = dropped_;
        return scene;
    }

private:
    SceneFileError fail(const std::string& pointer, const std::string& problem) const {
        return SceneFileError(source_ + ": " + (pointer.empty() ? std::string("top level") : pointer) + ": " + problem);
    }

    // --- JSON ----------------------------------------------------------------------------

    struct Frame {
        bool array = false;
        size_t index = 0;
        std::string key;
        std::set<std::string> keys;
    };
    struct Refused {
        std::string pointer;
        std::string problem;
    };

    static std::string pointer_of(const std::vector<Frame>& frames) {
        std::string p;
        for (const Frame& f : frames) p += "/" + (f.array ? std::to_string(f.index) : token(f.key));
        return p;
    }

    json parse_json(std::string_view text) const {
        std::vector<Frame> frames;
        const auto element_done = [&] {
            if (!frames.empty() && frames.back().array) ++frames.back().index;
        };
        const json::parser_callback_t callback = [&](int, json::parse_event_t event, json& parsed) {
            switch (event) {
                case json::parse_event_t::object_start:
                case json::parse_event_t::array_start:
                    if (frames.size() >= kMaxNesting) {
                        throw Refused{pointer_of(frames), "nested deeper than " + std::to_string(kMaxNesting) + " levels"};
                    }
                    frames.push_back(Frame{event == json::parse_event_t::array_start, 0, {}, {}});
                    break;
                case json::parse_event_t::key:
                    if (!frames.empty() && parsed.is_string()) {
                        frames.back().key = parsed.get<std::string>();
                        if (!frames.back().keys.insert(frames.back().key).second) {
                            throw Refused{pointer_of(frames), "key given twice"};
                        }
                    }
                    break;
                case json::parse_event_t::object_end:
                case json::parse_event_t::array_end:
                    if (!frames.empty()) frames.pop_back();
                    element_done();
                    break;
                case json::parse_event_t::value:
                    element_done();
                    break;
            }
            return true;
        };
        try {
            return json::parse(text.begin(), text.end(), callback, /*allow_exceptions=*/true, /*ignore_comments=*/false);
        } catch (const Refused& refused) {
            throw fail(refused.pointer, refused.problem);
        } catch (const json::parse_error& error) {
            size_t line = 1, column = 1;
            const size_t end = std::min(error.byte > 0 ? error.byte - 1 : 0, text.size());
            for (size_t i = 0; i < end; ++i) {
                if (text[i] == '\n') {
                    ++line;
                    column = 1;
                } else {
                    ++column;
                }
            }
            std::string message = error.what();
            if (const size_t at = message.find(": "); message.find("column") != std::string::npos && at != std::string::npos) {
                message = message.substr(at + 2);
            }
            const std::string where = pointer_of(frames);
            throw SceneFileError(source_ + ": line " + std::to_string(line) + ", column " + std::to_string(column) +
                                 (where.empty() ? "" : " (" + where + ")") + ": JSON " + excerpt(message));
        } catch (const json::exception& error) {
            std::string message = error.what();
            if (const size_t at = message.find("] "); at != std::string::npos) message = message.substr(at + 2);
            throw fail(pointer_of(frames), "JSON " + excerpt(message));
        }
    }

    static std::string type_of(const json& j) {
        if (j.is_number()) return "a number";
        if (j.is_array()) return "an array";
        if (j.is_object()) return "an object";
        if (j.is_null()) return "null";
        return std::string("a ") + j.type_name();
    }

    void keys(const json& object, const std::string& pointer, std::initializer_list<const char*> known) const {
        if (!object.is_object()) throw fail(pointer, "must be an object, got " + type_of(object));
        for (const auto& item : object.items()) {
            const std::string& key = item.key();
            if (key == "comment") continue;  // free text anywhere
            if (std::none_of(known.begin(), known.end(), [&](const char* k) { return key == k; })) {
                std::string list;
                for (const char* k : known) list += (list.empty() ? "" : ", ") + std::string(k);
                throw fail(pointer + "/" + token(key), "unknown key (known here: " + list + ", comment)");
            }
        }
    }

    double number(const json& j, const std::string& pointer, double lo, double hi) const {
        if (!j.is_number()) throw fail(pointer, "must be a number, got " + type_of(j));
        const double v = j.get<double>();
        if (!std::isfinite(v)) throw fail(pointer, "must be a finite number");
        if (v < lo || v > hi) {
            throw fail(pointer, "must be in [" + format_double(lo) + ", " + format_double(hi) + "], got " + format_double(v));
        }
        return v;
    }

    int integer(const json& j, const std::string& pointer, int lo, int hi) const {
        if (!j.is_number_integer()) throw fail(pointer, "must be a whole number, got " + type_of(j));
        const bool negative = !j.is_number_unsigned() && j.get<int64_t>() < 0;
        const int64_t v = negative ? j.get<int64_t>()
                                   : static_cast<int64_t>(std::min<uint64_t>(j.get<uint64_t>(), uint64_t{1} << 62));
        if (v < lo || v > hi) {
            throw fail(pointer, "must be in " + std::to_string(lo) + " .. " + std::to_string(hi) + ", got " +
                                    (v == int64_t{1} << 62 ? std::string("more") : std::to_string(v)));
        }
        return static_cast<int>(v);
    }

    Vec3f vec3(const json& j, const std::string& pointer, double lo, double hi) const {
        if (!j.is_array() || j.size() != 3) throw fail(pointer, "must be an array of 3 numbers, got " + type_of(j));
        Vec3f v{};
        for (size_t k = 0; k < 3; ++k) v[k] = number(j[k], pointer + "/" + std::to_string(k), lo, hi);
        return v;
    }

    // [r, g, b] or one number for all three.
    Vec3f rgb(const json& j, const std::string& pointer, double lo, double hi) const {
        if (j.is_number()) {
            const double v = number(j, pointer, lo, hi);
            return {v, v, v};
        }
        if (!j.is_array()) throw fail(pointer, "must be [r, g, b] or one number, got " + type_of(j));
        return vec3(j, pointer, lo, hi);
    }

    std::string string(const json& j, const std::string& pointer) const {
        if (!j.is_string()) throw fail(pointer, "must be a string, got " + type_of(j));
        const std::string& s = j.get_ref<const std::string&>();
        if (s.size() > kMaxStringBytes) throw fail(pointer, "longer than " + std::to_string(kMaxStringBytes) + " bytes");
        return s;
    }

    fs::path file_path(const std::string& name, const std::string& pointer) const {
        if (name.empty()) throw fail(pointer, "must name a file");
        if (name.find('\0') != std::string::npos) throw fail(pointer, "a file name must not hold a NUL byte");
        const fs::path p(name);
        return p.is_absolute() ? p : base_ / p;
    }

    // --- camera --------------------------------------------------------------------------

    Camera camera(const json& j, const std::string& pointer) const {
        keys(j, pointer, {"eye", "look_at", "forward", "up", "fov_degrees", "near", "far", "aperture_radius",
                          "focus_distance"});
        Camera c;
        if (!j.contains("eye")) throw fail(pointer, "no eye");
        c.eye = vec3(j["eye"], pointer + "/eye", -kMaxCoordinate, kMaxCoordinate);
        const bool look_at = j.contains("look_at"), forward = j.contains("forward");
        if (look_at == forward) throw fail(pointer, "give exactly one of look_at and forward");
        Vec3f direction;
        double target_distance = 1.0;
        if (look_at) {
            const Vec3f target = vec3(j["look_at"], pointer + "/look_at", -kMaxCoordinate, kMaxCoordinate);
            direction = sub(target, c.eye);
            target_distance = length(direction);
            if (!(target_distance > 1e-9)) throw fail(pointer + "/look_at", "must differ from eye");
        } else {
            direction = vec3(j["forward"], pointer + "/forward", -kMaxCoordinate, kMaxCoordinate);
            if (!(length(direction) > 1e-9)) throw fail(pointer + "/forward", "must not be zero");
        }
        c.forward = normalized(direction);
        const Vec3f up_hint = j.contains("up") ? vec3(j["up"], pointer + "/up", -kMaxCoordinate, kMaxCoordinate) : Vec3f{0, 1, 0};
        const Vec3f right = cross(c.forward, up_hint);
        if (!(length(right) > 1e-9 * std::max(1.0, length(up_hint)))) {
            throw fail(pointer + (j.contains("up") ? "/up" : ""), "up is parallel to the viewing direction (or zero)");
        }
        c.right = normalized(right);
        c.up = normalized(cross(c.right, c.forward));
        for (Vec3f* v : {&c.forward, &c.right, &c.up}) {
            for (double& x : *v) x += 0.0;  // -0 becomes +0
        }
        if (j.contains("fov_degrees")) c.fov_degrees = number(j["fov_degrees"], pointer + "/fov_degrees", 1e-3, 179.0);
        if (j.contains("near")) c.near_clip = number(j["near"], pointer + "/near", 1e-6, kMaxCoordinate);
        if (j.contains("far")) c.far_clip = number(j["far"], pointer + "/far", 1e-6, 1e7);
        if (!(c.far_clip > c.near_clip)) throw fail(pointer + "/far", "must be beyond near");
        if (j.contains("aperture_radius")) {
            c.aperture_radius = number(j["aperture_radius"], pointer + "/aperture_radius", 0.0, kMaxCoordinate);
        }
        // A thin lens focuses on look_at unless told otherwise; a pinhole keeps Camera's 1.
        c.focus_distance = look_at && c.aperture_radius > 0.0 ? target_distance : 1.0;
        if (j.contains("focus_distance")) {
            c.focus_distance = number(j["focus_distance"], pointer + "/focus_distance", 1e-6, 1e7);
        }
        return c;
    }

    // --- materials and textures ----------------------------------------------------------

    int texture(const fs::path& file, const std::string& source, bool srgb, const std::string& pointer, TriangleScene& scene) {
        const std::string key = (srgb ? "srgb:" : "linear:") + file.lexically_normal().string();
        if (auto it = textures_.find(key); it != textures_.end()) return it->second;
        const std::vector<unsigned char> bytes = read_file_bytes(file, kMaxMeshFileBytes, source_ + ": " + pointer + ": ");
        return add_texture(key, bytes, source, srgb, source_ + ": " + pointer + ": " + excerpt(source) + ": ", pointer, scene);
    }

    int add_texture(const std::string& key, const std::vector<unsigned char>& bytes, const std::string& source, bool srgb,
                    const std::string& prefix, const std::string& pointer, TriangleScene& scene) {
        if (auto it = textures_.find(key); it != textures_.end()) return it->second;
        if (scene.textures.size() >= HAB_MAX_TEXTURES) {
            throw fail(pointer, "more than " + std::to_string(HAB_MAX_TEXTURES) + " textures in the scene");
        }
        scene.textures.push_back(decode_texture(bytes.data(), bytes.size(), source, srgb, prefix));
        const int index = static_cast<int>(scene.textures.size() - 1);
        textures_[key] = index;
        return index;
    }

    Material material(const json& j, const std::string& pointer, TriangleScene& scene) {
        keys(j, pointer, {"reflectance", "texture", "srgb"});
        Material m;
        bool srgb = true;
        if (j.contains("srgb")) {
            if (!j["srgb"].is_boolean()) throw fail(pointer + "/srgb", "must be true or false, got " + type_of(j["srgb"]));
            srgb = j["srgb"].get<bool>();
        }
        if (j.contains("texture")) {
            const std::string name = string(j["texture"], pointer + "/texture");
            m.texture = texture(file_path(name, pointer + "/texture"), name, srgb, pointer + "/texture", scene);
            m.albedo = {1.0, 1.0, 1.0};
        } else if (j.contains("srgb")) {
            throw fail(pointer + "/srgb", "only meaningful with a texture");
        }
        if (j.contains("reflectance")) m.albedo = rgb(j["reflectance"], pointer + "/reflectance", 0.0, 1.0);
        return m;
    }

    void materials(const json& j, const std::string& pointer, TriangleScene& scene) {
        if (!j.is_object()) throw fail(pointer, "must be an object of named materials, got " + type_of(j));
        if (j.size() > kMaxMaterials) throw fail(pointer, "more than " + std::to_string(kMaxMaterials) + " materials");
        for (const auto& item : j.items()) {
            if (item.key() == "comment") continue;
            materials_[item.key()] = material(item.value(), pointer + "/" + token(item.key()), scene);
        }
    }

    // A material reference: a name from "materials" or a material written in place.
    Material material_ref(const json& j, const std::string& pointer, TriangleScene& scene) {
        if (j.is_object()) return material(j, pointer, scene);
        const std::string name = string(j, pointer);
        const auto it = materials_.find(name);
        if (it == materials_.end()) {
            std::string known;
            for (const auto& [k, v] : materials_) known += (known.empty() ? "" : ", ") + excerpt(k);
            throw fail(pointer, "no material named '" + excerpt(name) + "' (known: " + (known.empty() ? "none" : known) + ")");
        }
        return it->second;
    }

    // --- transforms ----------------------------------------------------------------------

    Transform transform(const json& j, const std::string& pointer, const Transform* base = nullptr) const {
        keys(j, pointer, {"translate", "rotate", "scale", "matrix"});
        Transform t;
        if (base != nullptr) t = *base;
        if (j.contains("matrix")) {
            if (j.contains("translate") || j.contains("rotate") || j.contains("scale")) {
                throw fail(pointer + "/matrix", "give either matrix or translate/rotate/scale");
            }
            const json& m = j["matrix"];
            const std::string where = pointer + "/matrix";
            if (!m.is_array() || (m.size() != 3 && m.size() != 4)) {
                throw fail(where, "must be 3 or 4 rows of 4 numbers (row-major to_world), got " + type_of(m));
            }
            for (size_t r = 0; r < m.size(); ++r) {
                const std::string row = where + "/" + std::to_string(r);
                if (!m[r].is_array() || m[r].size() != 4) throw fail(row, "must be a row of 4 numbers");
                for (size_t c = 0; c < 4; ++c) {
                    const double v = number(m[r][c], row + "/" + std::to_string(c), -kMaxCoordinate, kMaxCoordinate);
                    if (r < 3) t.matrix[r][c] = v;
                    else if (v != (c == 3 ? 1.0 : 0.0)) throw fail(row, "the last row must be [0, 0, 0, 1] (affine)");
                }
            }
            t.has_matrix = true;
        }
        if (j.contains("translate")) {
            t.pose.translate = vec3(j["translate"], pointer + "/translate", -kMaxCoordinate, kMaxCoordinate);
            t.has_translate = true;
        }
        if (j.contains("scale")) {
            t.pose.scale = rgb(j["scale"], pointer + "/scale", 1e-6, kMaxCoordinate);
            t.has_scale = true;
        }
        if (j.contains("rotate")) {
            const json& r = j["rotate"];
            const std::string where = pointer + "/rotate";
            keys(r, where, {"axis", "degrees"});
            if (!r.contains("axis") || !r.contains("degrees")) throw fail(where, "needs axis and degrees");
            const Vec3f axis = vec3(r["axis"], where + "/axis", -kMaxCoordinate, kMaxCoordinate);
            if (!(length(axis) > 1e-9)) throw fail(where + "/axis", "must not be zero");
            t.pose.axis = normalized(axis);
            t.pose.degrees = number(r["degrees"], where + "/degrees", -36000.0, 36000.0);
            t.has_rotate = true;
        }
        const double det = determinant(t.to_world());
        if (!(det > 1e-18)) {
            throw fail(pointer, "a singular or mirroring transform (determinant " + format_double(det) + ") is not supported");
        }
        return t;
    }

    // --- objects -------------------------------------------------------------------------

    // Appends the triangles of `squares` under `m` as raster/cornell_box.cpp does (the quad's
    // normal from its transformed corners, for both halves).
    void add_squares(TriangleScene& scene, const std::vector<LocalSquare>& squares, const Affine& m, const Material& mat,
                     bool emitter, int light, int object, const std::string& pointer) {
        for (const LocalSquare& s : squares) {
            const auto local = [&](double x, double y) {
                return transform_point(m, s.origin[0] + x * s.ex[0] + y * s.ey[0], s.origin[1] + x * s.ex[1] + y * s.ey[1],
                                       s.origin[2] + x * s.ex[2] + y * s.ey[2]);
            };
            const Vec3f a = local(-1, -1), b = local(1, -1), c = local(1, 1), d = local(-1, 1);
            for (const Vec3f& p : {a, b, c, d}) {
                for (double v : p) {
                    if (!std::isfinite(v) || std::abs(v) > kMaxCoordinate) throw fail(pointer, "a vertex beyond 1e6");
                }
            }
            const Vec3f n = normalized(cross(sub(b, a), sub(d, a)));
            if (!finite_unit(n) || !(length(cross(sub(b, a), sub(d, a))) > 0.0)) {
                dropped_ += 2;
                continue;
            }
            budget(pointer, 2, scene);
            SceneTriangle t1{{a, b, c}, n, mat.albedo, emitter, light};
            t1.uv = {Vec2d{0, 0}, Vec2d{1, 0}, Vec2d{1, 1}};
            SceneTriangle t2{{a, c, d}, n, mat.albedo, emitter, light};
            t2.uv = {Vec2d{0, 0}, Vec2d{1, 1}, Vec2d{0, 1}};
            for (SceneTriangle* t : {&t1, &t2}) {
                t->texture = mat.texture;
                t->object = object;
                t->id = object_id_;
                scene.triangles.push_back(*t);
            }
        }
    }

    void budget(const std::string& pointer, size_t more, const TriangleScene& scene) const {
        if (scene.triangles.size() + more > kMaxTriangles) {
            throw fail(pointer, "more than " + std::to_string(kMaxTriangles) + " triangles in the scene");
        }
    }

    void object(const json& j, const std::string& pointer, TriangleScene& scene) {
        keys(j, pointer, {"name", "shape", "mesh", "material", "transform", "animation"});
        const std::string name = j.contains("name") ? string(j["name"], pointer + "/name") : pointer;
        const bool has_shape = j.contains("shape"), has_mesh = j.contains("mesh");
        if (has_shape == has_mesh) throw fail(pointer, "give exactly one of shape and mesh");

        Transform t;
        if (j.contains("transform")) t = transform(j["transform"], pointer + "/transform");
        int object_index = -1;
        if (j.contains("animation")) {
            const json& a = j["animation"];
            const std::string where = pointer + "/animation";
            keys(a, where, {"to"});
            if (!a.contains("to")) throw fail(where, "needs to (the pose at the shutter close)");
            if (t.has_matrix) throw fail(pointer + "/transform/matrix", "an animated object takes translate/rotate/scale");
            const Transform close = transform(a["to"], where + "/to", &t);
            if (close.has_matrix) throw fail(where + "/to/matrix", "an animated object takes translate/rotate/scale");
            AnimatedTransform animated;
            animated.name = name;
            animated.open = t.pose;
            animated.close = close.pose;
            if (a["to"].contains("rotate") && t.has_rotate) {
                const Vec3f& u = t.pose.axis;
                const Vec3f& v = close.pose.axis;
                if (std::abs(u[0] - v[0]) > 1e-9 || std::abs(u[1] - v[1]) > 1e-9 || std::abs(u[2] - v[2]) > 1e-9) {
                    throw fail(where + "/to/rotate/axis", "must be the open pose's axis (one axis over the shutter)");
                }
                animated.close.axis = animated.open.axis;
            } else if (a["to"].contains("rotate")) {
                animated.open.axis = animated.close.axis;  // no rotation at the open: 0 degrees about the close's axis
            }
            if (scene.animated.size() >= HAB_MAX_OBJECTS) {
                throw fail(where, "more than " + std::to_string(HAB_MAX_OBJECTS) + " animated objects");
            }
            object_index = static_cast<int>(scene.animated.size());
            scene.animated.push_back(animated);
        }
        // Animated objects keep their object-space triangles; static ones are placed now.
        const Affine m = object_index >= 0 ? kIdentity : t.to_world();

        std::optional<Material> own;
        if (j.contains("material")) own = material_ref(j["material"], pointer + "/material", scene);

        if (has_shape) {
            const std::string shape = string(j["shape"], pointer + "/shape");
            if (shape != "rectangle" && shape != "cube") {
                throw fail(pointer + "/shape", "unknown shape '" + excerpt(shape) + "' (known: rectangle, cube)");
            }
            add_squares(scene, shape_squares(shape), m, own.value_or(Material{}), false, 0, object_index, pointer);
            return;
        }

        const std::string mesh_name = string(j["mesh"], pointer + "/mesh");
        const fs::path file = file_path(mesh_name, pointer + "/mesh");
        std::string extension = file.extension().string();
        std::transform(extension.begin(), extension.end(), extension.begin(), [](unsigned char c) { return std::tolower(c); });
        const size_t room = kMaxTriangles - scene.triangles.size();
        const size_t before = scene.triangles.size();
        LoadedMesh mesh;
        if (extension == ".obj") {
            if (!fs::exists(file)) throw fail(pointer + "/mesh", "cannot read '" + excerpt(file.string()) + "': no such file");
            mesh = load_obj(file, source_, excerpt(mesh_name), room);
        } else if (extension == ".gltf" || extension == ".glb") {
            if (!fs::exists(file)) throw fail(pointer + "/mesh", "cannot read '" + excerpt(file.string()) + "': no such file");
            mesh = load_gltf(file, source_, excerpt(mesh_name), room);
        } else {
            throw fail(pointer + "/mesh", "unknown mesh format '" + excerpt(extension) + "' (known: .obj, .gltf, .glb)");
        }
        dropped_ += mesh.degenerate_dropped;

        // The mesh file's own materials (glTF), when the scene file names none.
        std::vector<Material> mesh_materials;
        for (const MeshMaterial& mm : own ? std::vector<MeshMaterial>{} : mesh.materials) {
            Material mat;
            mat.albedo = mm.reflectance;
            if (mm.image >= 0) {
                const MeshImage& image = mesh.images[static_cast<size_t>(mm.image)];
                mat.texture = add_texture("gltf:" + file.lexically_normal().string() + image.source, image.bytes, image.source,
                                          true, source_ + ": " + image.source + ": ", pointer + "/mesh", scene);
            }
            mesh_materials.push_back(mat);
        }
        const Material fallback = extension == ".obj" ? Material{} : Material{{1.0, 1.0, 1.0}, -1};  // glTF's default
        for (const MeshTriangle& mt : mesh.triangles) {
            const Material& mat = own                  ? *own
                                  : mt.material >= 0 ? mesh_materials[static_cast<size_t>(mt.material)]
                                                     : fallback;
            SceneTriangle tri;
            for (size_t k = 0; k < 3; ++k) tri.p[k] = transform_point(m, mt.p[k][0], mt.p[k][1], mt.p[k][2]);
            if (!scene_detail::triangle_normal(tri.p, tri.normal)) {
                ++dropped_;
                continue;
            }
            for (const Vec3f& p : tri.p) {
                for (double v : p) {
                    if (std::abs(v) > kMaxCoordinate) throw fail(pointer + "/transform", "places a vertex beyond 1e6");
                }
            }
            budget(pointer, 1, scene);
            tri.uv = mt.uv;
            tri.albedo = mat.albedo;
            tri.texture = mat.texture;
            tri.object = object_index;
            tri.id = object_id_;
            scene.triangles.push_back(tri);
        }
        if (scene.triangles.size() == before) throw fail(pointer + "/mesh", "no triangles of non-zero area");
    }

    // --- lights --------------------------------------------------------------------------

    void light(const json& j, const std::string& pointer, TriangleScene& scene) {
        keys(j, pointer, {"name", "corner", "edge_u", "edge_v", "transform", "radiance", "splitting", "material"});
        if (j.contains("name")) string(j["name"], pointer + "/name");
        const int index = static_cast<int>(scene.lights.size());
        QuadLight q;
        const bool edges = j.contains("corner") || j.contains("edge_u") || j.contains("edge_v");
        if (edges == j.contains("transform")) {
            throw fail(pointer, "give either corner, edge_u and edge_v, or a transform of the rectangle [-1, 1]^2");
        }
        Affine m = kIdentity;
        if (edges) {
            for (const char* k : {"corner", "edge_u", "edge_v"}) {
                if (!j.contains(k)) throw fail(pointer, std::string("no ") + k);
            }
            q.corner = vec3(j["corner"], pointer + "/corner", -kMaxCoordinate, kMaxCoordinate);
            q.edge_u = vec3(j["edge_u"], pointer + "/edge_u", -kMaxCoordinate, kMaxCoordinate);
            q.edge_v = vec3(j["edge_v"], pointer + "/edge_v", -kMaxCoordinate, kMaxCoordinate);
        } else {
            m = transform(j["transform"], pointer + "/transform").to_world();
            q.corner = transform_point(m, -1, -1, 0);
            q.edge_u = sub(transform_point(m, 1, -1, 0), q.corner);
            q.edge_v = sub(transform_point(m, -1, 1, 0), q.corner);
        }
        if (!(q.area() > 1e-12) || !std::isfinite(q.area())) throw fail(pointer, "the light has zero area");
        q.normal = normalized(cross(q.edge_u, q.edge_v));
        if (!j.contains("radiance")) throw fail(pointer, "no radiance");
        q.radiance = rgb(j["radiance"], pointer + "/radiance", 0.0, 1e6);
        if (!(std::max({q.radiance[0], q.radiance[1], q.radiance[2]}) > 0.0)) {
            throw fail(pointer + "/radiance", "a light must emit (all channels are 0)");
        }
        if (j.contains("splitting")) {
            const json& s = j["splitting"];
            const std::string where = pointer + "/splitting";
            if (s.is_array()) {
                if (s.size() != 2) throw fail(where, "must be [k_u, k_v] or one whole number");
                q.splitting_u = integer(s[0], where + "/0", 1, HAB_MAX_SPLITTING);
                q.splitting_v = integer(s[1], where + "/1", 1, HAB_MAX_SPLITTING);
                if (q.splitting() > HAB_MAX_SPLITTING) {
                    throw fail(where, "k_u · k_v = " + std::to_string(q.splitting()) + " light samples; at most " +
                                          std::to_string(HAB_MAX_SPLITTING));
                }
            } else {
                const int k = integer(s, where, 1, HAB_MAX_SPLITTING);
                int rows = 1;  // as --splitting: a x b = k, b the largest divisor <= sqrt(k)
                for (int a = 1; a * a <= k; ++a) {
                    if (k % a == 0) rows = a;
                }
                q.splitting_u = k / rows;
                q.splitting_v = rows;
            }
        }
        Material surface{{0.0, 0.0, 0.0}, -1};  // a pure emitter unless given
        if (j.contains("material")) surface = material_ref(j["material"], pointer + "/material", scene);
        scene.lights.push_back(q);
        if (edges) {
            // The quad corner, corner + u, corner + u + v, corner + v with the light's normal.
            const Vec3f a = q.corner, b = add(q.corner, q.edge_u), c = add(b, q.edge_v), d = add(q.corner, q.edge_v);
            budget(pointer, 2, scene);
            SceneTriangle t1{{a, b, c}, q.normal, surface.albedo, true, index};
            t1.uv = {Vec2d{0, 0}, Vec2d{1, 0}, Vec2d{1, 1}};
            SceneTriangle t2{{a, c, d}, q.normal, surface.albedo, true, index};
            t2.uv = {Vec2d{0, 0}, Vec2d{1, 1}, Vec2d{0, 1}};
            t1.texture = t2.texture = surface.texture;
            scene.triangles.push_back(t1);
            scene.triangles.push_back(t2);
        } else {
            const size_t before = scene.triangles.size();
            add_squares(scene, shape_squares("rectangle"), m, surface, true, index, -1, pointer);
            if (scene.triangles.size() == before) throw fail(pointer, "the light has zero area");
        }
    }

    fs::path base_;
    std::string source_;
    SceneFileStats* stats_;
    size_t dropped_ = 0;
    int object_id_ = 0;  // the entry of "objects" being read: its triangles' object id
    std::map<std::string, Material> materials_;
    std::map<std::string, int> textures_;
};

}  // namespace

TriangleScene parse_scene_file(std::string_view json_text, const fs::path& base_directory, const std::string& source_name,
                               SceneFileStats* stats) {
    try {
        return Parser(base_directory, source_name, stats).parse(json_text);
    } catch (const SceneFileError&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw SceneFileError(source_name + ": top level: out of memory");
    } catch (const std::exception& error) {
        throw SceneFileError(source_name + ": top level: " + excerpt(error.what()));
    }
}

TriangleScene load_scene_file(const fs::path& file, SceneFileStats* stats) {
    const std::vector<unsigned char> bytes = read_file_bytes(file, kMaxSceneFileBytes, file.string() + ": top level: ");
    const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    return parse_scene_file(text, file.parent_path(), file.string(), stats);
}

}  // namespace hab
