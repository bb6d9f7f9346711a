#pragma once
// A renderer decorator that adds up the host time spent inside the renderer, so that a
// model's own cost can be shown apart from the integrand's.
#include <chrono>

#include "hw_model/renderer.hpp"

namespace hab {

class TimedRenderer : public Renderer {
public:
    explicit TimedRenderer(Renderer& inner) : inner_(inner) {}
    const SceneInfo& scene() const override { return inner_.scene(); }
    void shade(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) override {
        const auto start = std::chrono::steady_clock::now();
        inner_.shade(lattice, request, out);
        seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    void primary(const Lattice& lattice, const ShadeRequest& request, PrimaryResult& out) override {
        const auto start = std::chrono::steady_clock::now();
        inner_.primary(lattice, request, out);
        seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    double seconds = 0.0;

private:
    Renderer& inner_;
};

}  // namespace hab
