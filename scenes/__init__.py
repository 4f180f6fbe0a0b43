"""Scene library and the neutral scene model shared by the rasterizer and Mitsuba."""
from .errors import InputError, SceneError
from .loader import (LoadedScene, SceneShelf, load, load_data, one_scene_at_a_time,
                     parse_resolution)
from .model import Camera, Material, Mesh, SceneData, Texture
from .registry import DEFAULT_RADIUS, SCENES, SceneInfo, method_radius
from .source import SceneSource, resolve

__all__ = ["InputError", "SceneError", "LoadedScene", "SceneShelf", "load", "load_data",
           "one_scene_at_a_time", "parse_resolution", "Camera", "Material", "Mesh", "SceneData",
           "Texture", "DEFAULT_RADIUS", "method_radius", "SCENES", "SceneInfo", "SceneSource",
           "resolve"]
