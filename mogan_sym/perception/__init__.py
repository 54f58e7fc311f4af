"""Depth images to per-object crops: the paper's single-object input, for simulated or real cameras."""

from mogan_sym.perception.camera import CameraModel, DepthFrame, load_depth
from mogan_sym.perception.crops import ObjectCrop, crop_objects, segment_by_depth, segment_by_mask

__all__ = ["CameraModel", "DepthFrame", "ObjectCrop", "crop_objects", "load_depth",
           "segment_by_depth", "segment_by_mask"]
