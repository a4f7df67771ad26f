#pragma once
// Umbrella header: the whole header-only library except io/ (which needs nlohmann_json), sim/
// (the synthetic scene) and adaptors/pcl.hpp (which needs PCL).
#include "mvp/version.hpp"

#include "mvp/core/cloud_adaptor.hpp"
#include "mvp/core/detection.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/mask.hpp"
#include "mvp/core/mask_builders.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/core/random.hpp"
#include "mvp/core/tolerance.hpp"
#include "mvp/core/type_list.hpp"
#include "mvp/core/types.hpp"

#include "mvp/camera/any_model.hpp"
#include "mvp/camera/camera.hpp"
#include "mvp/camera/camera_model.hpp"
#include "mvp/camera/fisheye.hpp"
#include "mvp/camera/models.hpp"
#include "mvp/camera/opencv.hpp"
#include "mvp/camera/pinhole.hpp"
#include "mvp/camera/pixel_convention.hpp"
#include "mvp/camera/projection.hpp"
#include "mvp/camera/rigid.hpp"

#include "mvp/index/image_grid.hpp"
#include "mvp/index/neighbor.hpp"
#include "mvp/index/pixel_index.hpp"
#include "mvp/index/voxel_grid.hpp"

#include "mvp/sampling/given.hpp"
#include "mvp/sampling/sampler.hpp"
#include "mvp/sampling/samplers.hpp"
#include "mvp/sampling/stratified.hpp"
#include "mvp/sampling/uniform.hpp"

#include "mvp/completion/bilinear.hpp"
#include "mvp/completion/completion.hpp"
#include "mvp/completion/foreground.hpp"
#include "mvp/completion/knn_idw.hpp"
#include "mvp/completion/nearest.hpp"
#include "mvp/completion/strategies.hpp"

#include "mvp/generator/frustum.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/generator/layout.hpp"
#include "mvp/generator/output.hpp"
#include "mvp/generator/parity.hpp"

#include "mvp/pooling/common.hpp"
#include "mvp/pooling/dynamic.hpp"
#include "mvp/pooling/hard.hpp"
#include "mvp/pooling/mean.hpp"
#include "mvp/pooling/split.hpp"

#include "mvp/adaptors/eigen.hpp"
