"""Scene library and the neutral scene model shared by the rasterizer and Mitsuba."""
from .errors import InputError, SceneError
from .loader import LoadedScene, load, load_data, parse_resolution
from .model import Camera, Material, Mesh, SceneData, Texture
from .registry import METHODS, SCENES, SceneInfo
from .source import SceneSource, resolve

__all__ = ["InputError", "SceneError", "LoadedScene", "load", "load_data", "parse_resolution",
           "Camera", "Material", "Mesh", "SceneData", "Texture", "METHODS",
           "SCENES", "SceneInfo", "SceneSource", "resolve"]
