"""mvp: multimodal virtual points for Python (docs/PYTHON.md).

Cameras (Camera, motion_compensated), frames (load_frame, demo_scene), virtual point generation
(Generator, Detection) and voxel pooling (voxelize), over the header-only C++ library. Arrays in
are read in place where numpy can view them; arrays out own the C++ buffers; Generator.generate
and voxelize release the GIL.
"""
from ._core import (  # noqa: F401
    Camera,
    DemoScene,
    Detection,
    Error,
    Frame,
    Generator,
    __version__,
    camera_models,
    demo_scene,
    depth_strategies,
    load_frame,
    motion_compensated,
    point_layout,
    samplers,
    voxel_modes,
    voxelize,
)

__all__ = [
    "Camera",
    "DemoScene",
    "Detection",
    "Error",
    "Frame",
    "Generator",
    "camera_models",
    "demo_scene",
    "depth_strategies",
    "load_frame",
    "motion_compensated",
    "point_layout",
    "samplers",
    "voxel_modes",
    "voxelize",
]
