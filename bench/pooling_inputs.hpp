#pragma once
// The synthetic 10-sweep nuScenes-like cloud of the pooling benchmarks (bench_pooling.cpp, and
// bench/ab/pooling_variant.cpp, which compares two library versions): 340k real + 30k
// virtual/painted points in +-54 m, ray-cast from a moving 32-beam sensor into a scene of cars,
// pedestrians, poles and buildings. Deterministic (fixed seed); built once per process, on
// first use. Standard C++ only, so that translation units that rename the library's namespace
// (the A/B comparison) share one copy of it.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <random>
#include <vector>

namespace pooling_bench {

constexpr std::size_t num_real = 340000, num_virtual = 30000, num_painted = 5000;
constexpr float ground_z = -1.84f;  // lidar height above the road, metres

struct Box {
  std::array<float, 3> lo, hi;
  int label;  // -1 background, else class id (0 car, 7 pedestrian)
};

// Ray-box intersection (slab method): smallest t > 0 or +inf.
inline float hit_box(const std::array<float, 3>& o, const std::array<float, 3>& d, const Box& b) {
  float t0 = 0.f, t1 = 1e9f;
  for (int a = 0; a < 3; ++a) {
    const float inv = 1.f / d[a];
    float ta = (b.lo[a] - o[a]) * inv, tb = (b.hi[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1 && t0 > 0.f ? t0 : INFINITY;
}

inline bool in_range(float x, float y, float z) {
  return x >= -54.f && x < 54.f && y >= -54.f && y < 54.f && z >= -5.f && z < 3.f;
}

struct Inputs {
  std::vector<float> real;      // num_real x 5: x, y, z, intensity, time
  std::vector<float> virt;      // num_virtual x 16: x, y, z, one-hot(10), score, time, painted
  std::vector<float> combined;  // (num_real + num_virtual) x 16, CenterPointLayout
  std::vector<float> single;    // (num_real + num_virtual) x 5: x, y, z, intensity|score, time
};

inline const Inputs& inputs() {
  static const Inputs in = [] {
    Inputs r;
    std::mt19937 rng(20240601);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    std::normal_distribution<float> noise(0.f, 0.02f);
    // The scene, in the frame of the latest sweep.
    std::vector<Box> boxes;
    auto place = [&](float rmin, float rmax, float w, float l, float h, int label) {
      const float rad = rmin + (rmax - rmin) * u(rng), phi = 6.2831853f * u(rng);
      const float cx = rad * std::cos(phi), cy = rad * std::sin(phi);
      const bool turn = u(rng) < 0.5f;
      const float hx = 0.5f * (turn ? w : l), hy = 0.5f * (turn ? l : w);
      boxes.push_back({{cx - hx, cy - hy, ground_z}, {cx + hx, cy + hy, ground_z + h}, label});
    };
    for (int i = 0; i < 40; ++i) place(5, 45, 1.9f, 4.5f, 1.6f, 0);   // cars
    for (int i = 0; i < 25; ++i) place(4, 30, 0.6f, 0.6f, 1.75f, 7);  // pedestrians
    for (int i = 0; i < 30; ++i) place(6, 50, 0.3f, 0.3f, 4.f, -1);   // poles, trunks
    for (int i = 0; i < 12; ++i) place(30, 48, 8.f, 25.f, 10.f, -1);  // buildings
    std::vector<std::array<float, 5>> real_points;
    std::vector<std::array<float, 5>> object_hits;  // x, y, z, label, box index
    real_points.reserve(num_real + 20000);
    for (int sweep = 0; sweep < 10 && real_points.size() < num_real; ++sweep) {
      // Sweeps are compensated into the latest frame: the sensor was 0.5 m behind per sweep.
      const std::array<float, 3> o{-0.5f * float(sweep), 0.f, 0.f};
      const float t = 0.05f * float(sweep), az0 = u(rng) * 0.006f;
      for (int beam = 0; beam < 32; ++beam) {
        const float e = (-30.67f + 1.333f * float(beam)) * 0.01745329f;
        for (int k = 0; k < 1090; ++k) {
          const float phi = az0 + 6.2831853f * float(k) / 1090.f;
          const std::array<float, 3> d{std::cos(e) * std::cos(phi), std::cos(e) * std::sin(phi),
                                       std::sin(e)};
          float best = d[2] < 0 ? (ground_z - o[2]) / d[2] : INFINITY;
          int hit = -1;
          for (std::size_t b = 0; b < boxes.size(); ++b) {
            const float tb = hit_box(o, d, boxes[b]);
            if (tb < best) best = tb, hit = int(b);
          }
          if (!(best < 70.f)) continue;  // no return
          const float x = o[0] + best * d[0] + noise(rng), y = o[1] + best * d[1] + noise(rng),
                      z = o[2] + best * d[2] + noise(rng);
          if (!in_range(x, y, z)) continue;
          real_points.push_back({x, y, z, 100.f * u(rng), t});
          if (hit >= 0 && boxes[std::size_t(hit)].label >= 0 && sweep == 0)
            object_hits.push_back({x, y, z, float(boxes[std::size_t(hit)].label), float(hit)});
        }
      }
    }
    real_points.resize(num_real);
    // Virtual points: dense samples on the visible side of each object (depth completion
    // copies the depth of a nearby lidar hit), plus painted copies of real object hits.
    std::vector<std::array<float, 16>> virt_rows;
    for (std::size_t i = 0; virt_rows.size() < num_virtual - num_painted; ++i) {
      const auto& h = object_hits[i % object_hits.size()];
      const Box& b = boxes[std::size_t(h[4])];
      std::array<float, 16> row{};
      for (int a = 0; a < 3; ++a) {
        const float span = b.hi[std::size_t(a)] - b.lo[std::size_t(a)];
        row[std::size_t(a)] = std::clamp(h[std::size_t(a)] + span * (u(rng) - 0.5f) * 0.5f,
                                         b.lo[std::size_t(a)], b.hi[std::size_t(a)]);
      }
      row[3 + std::size_t(h[3])] = 1.f;
      row[13] = 0.3f + 0.65f * u(rng);  // score
      virt_rows.push_back(row);         // time 0, painted 0
    }
    for (std::size_t i = 0; i < num_painted; ++i) {
      const auto& h = object_hits[(i * 7) % object_hits.size()];
      std::array<float, 16> row{h[0], h[1], h[2]};
      row[3 + std::size_t(h[3])] = 1.f;
      row[13] = 0.3f + 0.65f * u(rng);
      row[15] = 1.f;  // painted
      virt_rows.push_back(row);
    }
    // Exact sizes: no growth doubling, so that the inputs' own peak stays near their size and
    // `/usr/bin/time -v` shows what a policy adds on top.
    r.real.reserve(num_real * 5);
    r.virt.reserve(num_virtual * 16);
    r.combined.reserve((num_real + num_virtual) * 16);
    r.single.reserve((num_real + num_virtual) * 5);
    for (const auto& p : real_points) r.real.insert(r.real.end(), p.begin(), p.end());
    for (const auto& v : virt_rows) r.virt.insert(r.virt.end(), v.begin(), v.end());
    // Reference layout: real rows [x, y, z, i, 1 x 10, 1, t], then painted and virtual rows
    // [x, y, z, one-hot, score, 0 | -1, t].
    for (const auto& p : real_points) {
      std::array<float, 16> row{p[0], p[1], p[2], p[3]};
      for (std::size_t k = 4; k < 15; ++k) row[k] = 1.f;
      row[15] = p[4];
      r.combined.insert(r.combined.end(), row.begin(), row.end());
      r.single.insert(r.single.end(), p.begin(), p.end());
    }
    for (const auto& v : virt_rows) {
      std::array<float, 16> row = v;
      row[14] = v[15] == 1.f ? 0.f : -1.f;
      row[15] = v[14];
      r.combined.insert(r.combined.end(), row.begin(), row.end());
      r.single.insert(r.single.end(), {v[0], v[1], v[2], v[13], v[14]});
    }
    return r;
  }();
  return in;
}

}  // namespace pooling_bench
