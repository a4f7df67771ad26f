// Virtual points for one camera and one detection (the README's example, compiled in CI).
#include <mvp/mvp.hpp>

#include <cstdio>
#include <vector>

int main() {
  // A lidar sweep: x y z intensity per point (lidar frame: x forward, y left, z up), here a
  // wall 10 m ahead.
  std::vector<float> points;
  for (float y = -2; y <= 2; y += 0.1f)
    for (float z = -1; z <= 1; z += 0.2f) points.insert(points.end(), {10, y, z, 0.5f});
  const auto cloud = mvp::PointCloudView::interleaved(points.data(), points.size() / 4, 4);

  // One pinhole camera looking along lidar +x: cam_from_lidar maps (x, y, z) to (-y, -z, x).
  mvp::Mat4f cam_from_lidar;
  cam_from_lidar << 0, -1, 0, 0, 0, 0, -1, 0, 1, 0, 0, 0, 0, 0, 0, 1;
  const std::vector<mvp::Camera<mvp::Pinholef>> cameras{
      {mvp::Pinholef(500, 500, 320, 240), mvp::Rigid3f::from_matrix(cam_from_lidar), {640, 480}}};

  // One detection: class 0 (car), score 0.9, a 100 x 80 pixel box mask in camera 0.
  std::vector<std::uint8_t> dense(640 * 480, 0);
  for (int v = 200; v < 280; ++v)
    for (int u = 270; u < 370; ++u) dense[v * 640 + u] = 1;
  std::vector<mvp::Detection> detections(1);
  detections[0] = {0, 0, 0.9f, mvp::InstanceMask::from_binary(dense.data(), {640, 480}, 640)};

  // 50 uniform samples per mask, depth by bilinear interpolation, seed 7.
  const mvp::VirtualPointGenerator<mvp::Pinholef, mvp::UniformSampler, mvp::BilinearDepth>
      generator(mvp::UniformSampler(50), mvp::BilinearDepth(), mvp::GeneratorConfig{.seed = 7});
  mvp::GeneratorWorkspace<float> workspace;  // reuse both across sweeps: no allocation
  mvp::GeneratorOutput<float> out;
  generator.generate(cloud, cameras, detections, workspace, out);

  std::printf("%zu virtual points, %zu painted points\n", out.virtual_points.size(),
              out.painted_index.size());
  const auto& p = out.virtual_points.front().p_lidar;  // metres, lidar frame
  std::printf("first: (%.2f, %.2f, %.2f) from point %d\n", p.x(), p.y(), p.z(),
              out.virtual_points.front().source);
  return out.virtual_points.size() == 50 ? 0 : 1;
}
