#include "raster/scene_hash.hpp"

#include <bit>
#include <cstring>

#include <fmt/format.h>

namespace hab {
namespace {

class Digest {
public:
    void bytes(const void* data, size_t size) {
        const auto* p = static_cast<const unsigned char*>(data);
        for (size_t k = 0; k < size; ++k) {
            hash_ ^= p[k];
            hash_ *= 0x100000001b3ull;
        }
    }
    void integer(int64_t v) {
        unsigned char b[8];
        for (int k = 0; k < 8; ++k) b[k] = static_cast<unsigned char>(static_cast<uint64_t>(v) >> (8 * k));
        bytes(b, 8);
    }
    void real(double v) { integer(std::bit_cast<int64_t>(v)); }
    void real(float v) { integer(std::bit_cast<int32_t>(v)); }
    void text(const std::string& s) {
        integer(static_cast<int64_t>(s.size()));
        bytes(s.data(), s.size());
    }
    template <size_t N>
    void reals(const std::array<double, N>& a) {
        for (const double v : a) real(v);
    }
    void pose(const RigidPose& p) {
        reals(p.translate);
        reals(p.axis);
        real(p.degrees);
        reals(p.scale);
    }
    uint64_t value() const { return hash_; }

private:
    uint64_t hash_ = 0xcbf29ce484222325ull;
};

}  // namespace

uint64_t scene_content_hash(const TriangleScene& scene) {
    Digest d;
    d.text(scene.info.name);
    d.integer(scene.info.sample_dimensions);
    d.integer(static_cast<int64_t>(scene.triangles.size()));
    for (const SceneTriangle& t : scene.triangles) {
        for (const Vec3f& p : t.p) d.reals(p);
        d.reals(t.normal);
        d.reals(t.albedo);
        d.integer(t.emitter ? 1 : 0);
        d.integer(t.light);
        for (const Vec2d& uv : t.uv) d.reals(uv);
        d.integer(t.texture);
        d.integer(t.object);
        d.integer(t.id);
    }
    const Camera& c = scene.camera;
    for (const Vec3f* v : {&c.eye, &c.forward, &c.right, &c.up}) d.reals(*v);
    for (const double v : {c.fov_degrees, c.near_clip, c.far_clip, c.aperture_radius, c.focus_distance}) d.real(v);
    d.integer(static_cast<int64_t>(scene.lights.size()));
    for (const QuadLight& l : scene.lights) {
        for (const Vec3f* v : {&l.corner, &l.edge_u, &l.edge_v, &l.normal, &l.radiance}) d.reals(*v);
        d.integer(l.splitting_u);
        d.integer(l.splitting_v);
    }
    d.integer(static_cast<int64_t>(scene.textures.size()));
    for (const Texture& t : scene.textures) {
        d.integer(t.width);
        d.integer(t.height);
        d.integer(static_cast<int64_t>(t.rgb.size()));
        for (const float v : t.rgb) d.real(v);
    }
    d.integer(static_cast<int64_t>(scene.animated.size()));
    for (const AnimatedTransform& a : scene.animated) {
        d.pose(a.open);
        d.pose(a.close);
    }
    return d.value();
}

std::string scene_content_key(const TriangleScene& scene) { return fmt::format("{:016x}", scene_content_hash(scene)); }

}  // namespace hab
