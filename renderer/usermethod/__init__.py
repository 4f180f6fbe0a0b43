"""A user's own method: a folder outside the repository with a spec and a fragment shader.

``method.toml``::

    name = "my-ao"               # 1-32 of a-z 0-9 -, not a built-in method's name
    like = "ssao"                # the built-in method whose comparison it shares: ground-truth
                                 # component and layer, visible / screen-bound layers, blame,
                                 # radius, composite role, the materials it needs
    shader = "my_ao.frag"        # beside the spec; it includes "common/ssgi_method.glsl"
    inputs = ["position", "normal"]   # frame textures it reads (renderer/frame.py)
    description = "..."          # optional

    [settings.samples]           # optional; each one is the uniform u_<name>
    type = "int"                 # int | float | bool (bool: an int uniform, 0 or 1)
    default = 16
    min = 1                      # optional bounds
    max = 256
    doc = "directions per pixel"

    [knob]                       # optional: the cost setting a report times
    name = "samples"
    values = [4, 16, 64]

A method ``like`` a radius method also gets the setting ``radius`` (the scene's r unless given),
uniform ``u_radius``. The shader writes ``o_output``: the output in rgb (a scalar one in r) and
coverage in a. Every error names the spec file, the key and the value: bad input, one line.
"""
from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import re
import struct
import tomllib
from pathlib import Path

import numpy as np

from scenes.errors import TOO_DEEP, TOO_MANY_DIGITS
from scenes.model import FLOAT32_MAX
from scenes.registry import DEFAULT_RADIUS

from .. import glsl
from ..errors import RendererError
from ..frame import GBUFFER_TEXTURES, LIGHTING_TEXTURES
from ..declarations import Composite, Knob, Method, PassDecl
from ..frame import defines as frame_defines
from ..settings import INT_MAX, INT_MIN, Setting, declare

SPEC_FILE = "method.toml"
INPUTS = GBUFFER_TEXTURES + LIGHTING_TEXTURES
KINDS = {"int": int, "float": float, "bool": bool}
_TOP_KEYS = {"name", "like", "shader", "inputs", "description", "settings", "knob"}
_SETTING_KEYS = {"type", "default", "min", "max", "doc"}
#: The GLSL uniform types that read each kind of setting as it is (a bool one: 0 or 1), by
#: GL type enum. An int read by a bool uniform is true for every value but 0, and a float
#: uniform takes an int without complaint: a knob over either plotted one error at its costs.
UNIFORM_TYPES = {int: {0x1404: "int"}, float: {0x1406: "float"},
                 bool: {0x1404: "int", 0x8B56: "bool"}}
GL_TYPE_NAMES = {0x1404: "int", 0x1405: "uint", 0x1406: "float", 0x140A: "double",
                 0x8B56: "bool", 0x8B50: "vec2", 0x8B51: "vec3", 0x8B52: "vec4",
                 0x8B53: "ivec2", 0x8B54: "ivec3", 0x8B55: "ivec4"}
#: The camera's uniforms the interface gives (common/ssgi_method.glsl), as u_<name>; with the
#: inputs' samplers, names a setting (also u_<name>) may not take: it would overwrite them.
CAMERA_UNIFORMS = ("size", "near", "far", "proj", "inv_proj")


def _fail(where: Path, text: str):
    raise RendererError(f"{where}: {text}")


def _setting(spec: Path, name: str, table) -> Setting:
    if not isinstance(table, dict):
        _fail(spec, f"[settings.{name}] must be a table; got {table!r}")
    extra = set(table) - _SETTING_KEYS
    if extra:
        _fail(spec, f"[settings.{name}]: unknown key {sorted(extra)[0]!r} (known: "
                    f"{', '.join(sorted(_SETTING_KEYS))})")
    kind = table.get("type")
    if kind not in KINDS:
        _fail(spec, f"[settings.{name}] type must be one of {', '.join(KINDS)}; got {kind!r}")
    if not glsl_name(name):
        _fail(spec, f"setting name must be a GLSL identifier (a-z, 0-9, _); got {name!r}")
    if name in INPUTS or name in CAMERA_UNIFORMS:
        what = "an input's sampler" if name in INPUTS else "a camera uniform"
        _fail(spec, f"[settings.{name}]: u_{name} is {what} of the interface (reserved: "
                    f"{', '.join(INPUTS + CAMERA_UNIFORMS)}); name the setting otherwise")
    bounds = {}
    for key in ("min", "max"):
        v = table.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))
                              or not _finite(v)):
            _fail(spec, f"[settings.{name}] {key} must be a finite number; got {v!r}")
        if v is not None and KINDS[kind] is int and not INT_MIN <= v <= INT_MAX:
            _fail(spec, f"[settings.{name}] {key} of an int setting must fit a 32-bit int (the "
                        f"shader's), [{INT_MIN}, {INT_MAX}]; got {v!r}")
        if v is not None and KINDS[kind] is float and abs(v) > FLOAT32_MAX:
            _fail(spec, f"[settings.{name}] {key} of a float setting must fit a 32-bit float "
                        f"(the shader's), at most {FLOAT32_MAX!r} in size; got {v!r}")
        bounds[key] = v
    if bounds["min"] is not None and bounds["max"] is not None and bounds["min"] > bounds["max"]:
        _fail(spec, f"[settings.{name}] min must be <= max; got {bounds['min']} > {bounds['max']}")
    s = Setting(name, None, KINDS[kind], lo=bounds["min"], hi=bounds["max"],
                doc=str(table.get("doc", "")))
    if "default" not in table:
        _fail(spec, f"[settings.{name}] needs a default")
    _check_toml_kind(spec, f"[settings.{name}] default", s.kind, table["default"])
    try:
        default = s.parse(table["default"])
    except RendererError as exc:
        _fail(spec, f"[settings.{name}] default: {exc}")
    return Setting(name, default, s.kind, lo=s.lo, hi=s.hi, doc=s.doc)


def _check_toml_kind(spec: Path, where: str, kind: type, value) -> None:
    """A spec's value is of its setting's TOML type: ``true`` had read as an int's 1 and
    ``"16"`` as 16."""
    ok = (isinstance(value, bool) if kind is bool else
          isinstance(value, int) and not isinstance(value, bool) if kind is int else
          isinstance(value, (int, float)) and not isinstance(value, bool))
    if not ok:
        want = {bool: "true or false", int: "an integer", float: "a number"}[kind]
        _fail(spec, f"{where} of {_a(kind)} setting must be {want}; got {value!r}")


def _a(kind: type) -> str:
    return f"an {kind.__name__}" if kind is int else f"a {kind.__name__}"


def _finite(v) -> bool:
    try:
        return math.isfinite(v)
    except OverflowError:  # an integer beyond any float
        return False


def glsl_name(name: str) -> bool:
    return name.isidentifier() and name.isascii() and not name.startswith("gl_") and \
        name == name.lower()


def load_spec(path: Path, builtin: dict, origin: str | None = None) -> Method:
    """The :class:`Method` a user folder (or its ``method.toml``) declares; ``builtin``: the
    built-in methods by name (what ``like`` may name)."""
    path = Path(path)
    spec = path / SPEC_FILE if path.is_dir() else path
    if not spec.is_file():
        raise RendererError(f"{path}: a user method is a folder holding {SPEC_FILE} (or that "
                            f"file's path); no such file")
    try:
        data = tomllib.loads(spec.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        _fail(spec, f"cannot read the spec: {' '.join(str(exc).split())}")
    except ValueError:  # an integer of more digits than Python converts
        _fail(spec, f"cannot read the spec: {TOO_MANY_DIGITS}")
    except RecursionError:
        _fail(spec, f"cannot read the spec: {TOO_DEEP}")
    extra = set(data) - _TOP_KEYS
    if extra:
        _fail(spec, f"unknown key {sorted(extra)[0]!r} (known: {', '.join(sorted(_TOP_KEYS))})")
    for key in ("name", "like", "shader"):
        if not isinstance(data.get(key), str) or not data[key].strip():
            _fail(spec, f"{key!r} must be a non-empty string; got {data.get(key)!r}")
    like = builtin.get(data["like"])
    if like is None:
        _fail(spec, f"'like' must name a built-in method ({', '.join(builtin)}); got "
                    f"{data['like']!r}")
    # In the spec's folder by its path as written (a link there may point anywhere: the user's
    # layout); an absolute path or one that climbs out with '..' is not beside the spec.
    inside = Path(os.path.normpath(data["shader"]))
    shader = (spec.parent / data["shader"]).resolve()
    if inside.is_absolute() or inside.parts[:1] == ("..",) or not shader.is_file():
        _fail(spec, f"shader {data['shader']!r} is not a file beside the spec (in its folder)")
    inputs = data.get("inputs", [])
    if not isinstance(inputs, list) or not all(isinstance(i, str) for i in inputs):
        _fail(spec, f"'inputs' must be a list of names; got {inputs!r}")
    for i in inputs:
        if i not in INPUTS:
            _fail(spec, f"unknown input {i!r} (known: {', '.join(INPUTS)})")
    table = data.get("settings", {})
    if not isinstance(table, dict):
        _fail(spec, f"[settings] must be a table; got {table!r}")
    settings = [_setting(spec, k, v) for k, v in table.items()]
    if like.uses_radius:
        if "radius" in table:
            _fail(spec, "'radius' is given by the scene (a radius method's r): do not declare it")
        settings.append(Setting("radius", DEFAULT_RADIUS, float, lo=1e-6,
                                doc="world-space radius r (default: the scene's)"))
    declared = declare(*settings)
    knob = None
    if "knob" in data:
        k = data["knob"]
        if not isinstance(k, dict) or set(k) != {"name", "values"}:
            _fail(spec, f"[knob] takes name and values; got {k!r}")
        if not isinstance(k["name"], str):
            _fail(spec, f"[knob] name must be a setting's name; got {k['name']!r}")
        if k["name"] not in declared:
            _fail(spec, f"[knob] name {k['name']!r} is not a setting")
        if k["name"] == "radius" and like.uses_radius:
            # each value would be scored against the reference at the comparison's own r
            _fail(spec, "[knob] name 'radius' is the scene's r, and a report scores every knob "
                        "value against the reference at one r; knob another setting, and "
                        "sweep r with `ssgi sweep --param radius=...`, which renders a "
                        "reference per value")
        if not isinstance(k["values"], list) or not k["values"]:
            _fail(spec, f"[knob] values must be a non-empty list; got {k['values']!r}")
        for v in k["values"]:
            _check_toml_kind(spec, "[knob] value", declared[k["name"]].kind, v)
        try:
            values = tuple(declared[k["name"]].parse(v) for v in k["values"])
        except RendererError as exc:
            _fail(spec, f"[knob] values: {exc}")
        if len(set(values)) != len(values):  # as ssgi sweep refuses them: one point several times
            _fail(spec, f"[knob] values must differ; got {k['values']!r}")
        knob = Knob(k["name"], values)
    output = like.output
    decl = PassDecl(data["name"], settings=declared, inputs=tuple(inputs),
                    outputs={output: like.output_channels()},
                    build=lambda env, s: UserPass(env, shader, output, tuple(inputs), s,
                                                  spec, own=tuple(table)),
                    run=lambda p, env: p.run(env))
    # the shader as compiled, its includes expanded: an edited include is another method
    compiled = glsl.source(shader).encode()
    digest = hashlib.sha256(spec.read_bytes() + b"\0" + compiled).hexdigest()[:16]
    # Everything that says how it is compared is the built-in's (its reference, layers, budget
    # chain, broken outputs): copied whole, so a field added to Method later cannot be left
    # behind (the budget chain was: an env method's user twin lost its budget's terms). What is
    # the user's own: its name, pass, knob, where it comes from, and the composite's terms it
    # writes (its pass has the one output: the built-in's other terms, SSAO-IBL's ao or SSDO's
    # environment, are not there to composite).
    return dataclasses.replace(
        like, name=data["name"],
        description=str(data.get("description", f"user method like {like.name}")),
        output=output, passes=(decl,), knob=knob, bench_settings={}, in_all=False,
        composite=_own_composite(like.composite, output),
        origin=origin or f"{spec.resolve()} (sha256 {digest})", like=like.name,
        spec_path=str(spec.resolve()))


def _own_composite(c: Composite, output: str) -> Composite:
    """The built-in's composite, less the terms a pass writing only ``output`` lacks."""
    term = c.term if c.term == output else None
    # the environment is scaled or replaced by the term: without the term, it is left as it is
    return Composite(environment=c.environment if term is not None else None, term=term,
                     add=tuple(a for a in c.add if a == output))


#: The fragment shader's entry point: the user's main() is renamed by the interface
#: (common/ssgi_method.glsl) and runs after o_output is set to NaN. A shader that declares the
#: interface itself instead of including it keeps its own main().
USER_MAIN = """
#ifdef SSGI_METHOD_GLSL
#undef main
""" + glsl.loop_limit_glsl() + """
void main() {
    o_output = vec4(uintBitsToFloat(0x7fc00000u));
    ssgi_user_main();
    ssgi_check_loop_limit();  // llvmpipe's loop limit (renderer/loop_limit.py)
}
#endif
"""


def initialized_uniforms(text: str) -> set[str]:
    """The uniforms a shader's code gives an initializer, qualifiers and lists of names allowed
    (``uniform highp float a = 1.0, b[2] = float[](0.0, 1.0);``), comments left out: a line
    `// uniform float u_gain = 1.0;` above `uniform float u_gain;` had passed an unset uniform
    that read 0 (an all-black AO, exit 0)."""
    code = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    code = re.sub(r"//[^\n]*", " ", code)
    names = set()
    for statement in re.findall(r"\buniform\b([^;{]*);", code):
        # the names followed by `=` outside any parentheses (an initializer's own calls)
        depth, flat = 0, []
        for ch in statement:
            depth += ch == "("
            depth -= ch == ")"
            flat.append(ch if depth == 0 else " ")
        names |= set(re.findall(r"(\w+)\s*(?:\[[^\]]*\])?\s*=", "".join(flat)))
    return names


class UserPass:
    """A full-screen fragment pass running the user's shader into one RGBA32F texture."""

    def __init__(self, env, shader: Path, output: str, inputs: tuple, settings: dict,
                 spec: Path, own: tuple = ()):
        """``own``: the settings the spec declares (not the scene's radius a method like a
        radius method is given): each must reach the shader."""
        ctx = env.ctx
        self.ctx, self.output, self.inputs, self.settings = ctx, output, inputs, settings
        self.spec = spec
        defines = {**frame_defines(), **{f"SSGI_INPUT_{i.upper()}": 1 for i in inputs}}
        try:
            # The interface renames main() and its footer runs the loop-limit probe; a shader
            # that declares the interface by hand keeps its main(), guarded as a built-in's
            by_hand = "#define SSGI_METHOD_GLSL" not in glsl.source(shader)
            self.program = glsl.program(ctx, shader.parent, fragment=shader.name,
                                        defines=defines, fragment_footer=USER_MAIN,
                                        guard=by_hand)
        except glsl.ShaderError as exc:
            raise RendererError(f"{spec}: {exc}") from None
        self._check_uniforms(shader, own)
        self.vao = ctx.vertex_array(self.program, [])
        self.out = ctx.texture((env.width, env.height), 4, dtype="f4")
        self.out.filter = (ctx.NEAREST, ctx.NEAREST)
        self.fbo = ctx.framebuffer([self.out])

    def _check_uniforms(self, shader: Path, own: tuple) -> None:
        """Every declared setting is read, and every uniform the shader reads is supplied: a
        setting the compiler found no use of changes nothing (a knob over it plotted one
        error at several costs), and a uniform nothing sets reads 0."""
        import moderngl

        used = {name for name in self.program if isinstance(self.program[name], moderngl.Uniform)}
        for name in own:
            if f"u_{name}" not in used:
                raise RendererError(f"{self.spec}: [settings.{name}]: {shader.name} never reads "
                                    f"u_{name} (the compiler kept no use of it), so the setting "
                                    f"would change nothing")
        for name, value in self.settings.items():
            uniform = self.program.get(f"u_{name}", None)
            if not isinstance(uniform, moderngl.Uniform):
                continue
            kind = type(value)
            readers = UNIFORM_TYPES[kind]
            if uniform.gl_type not in readers or uniform.array_length != 1:
                declared = GL_TYPE_NAMES.get(uniform.gl_type, f"GL type {uniform.gl_type:#x}")
                if uniform.array_length != 1:
                    declared += f"[{uniform.array_length}]"
                raise RendererError(
                    f"{self.spec}: [settings.{name}] is {_a(kind)} setting, read by "
                    f"uniform {' or '.join(readers.values())} u_{name}; {shader.name} declares "
                    f"it {declared}")
        supplied = {f"u_{n}" for n in (*self.settings, *self.inputs, *CAMERA_UNIFORMS)}
        # a uniform the shader gives an initializer (`uniform float u_gain = 1.0;`) has a value
        initialized = initialized_uniforms(glsl.source(shader))
        unset = sorted(used - supplied - initialized)
        if unset:
            name = unset[0]
            fix = (f"declare [settings.{name[2:]}]" if name.startswith("u_") else
                   f"a setting NAME is the uniform u_NAME: rename it u_{name} and declare "
                   f"[settings.{name}], or give it an initializer")
            raise RendererError(f"{self.spec}: {shader.name} reads uniform {name}, which no "
                                f"setting, input or camera value of the interface supplies (it "
                                f"would read 0); {fix}")

    def run(self, env) -> dict:
        prog = self.program
        self.fbo.use()
        # A pixel the shader leaves unwritten (an early return, a discard) is NaN, which the
        # render's finiteness check fails, never a stale value or a black that scores
        self.fbo.clear(math.nan, math.nan, math.nan, math.nan)
        for unit, name in enumerate(self.inputs):
            env.frame.textures[name].use(unit)
            if f"u_{name}" in prog:
                prog[f"u_{name}"] = unit
        proj = np.asarray(env.camera.projection_matrix(), np.float32)
        camera = {"size": (env.width, env.height), "near": float(env.camera.near),
                  "far": float(env.camera.far), "proj": proj, "inv_proj": np.linalg.inv(proj)}
        assert set(camera) == set(CAMERA_UNIFORMS)
        values = {f"u_{key}": int(value) if isinstance(value, (bool, int)) else float(value)
                  for key, value in self.settings.items()}
        values.update({f"u_{k}": v for k, v in camera.items() if k not in ("proj", "inv_proj")})
        for name, value in values.items():
            if name in prog:
                try:
                    prog[name] = value
                except (TypeError, ValueError, struct.error) as exc:
                    # the settings' types are checked as the pass is built: here a camera value
                    kind = "an int" if isinstance(value, int) else "a float"
                    raise RendererError(f"{self.spec}: the interface gives {name} {kind} value, "
                                        f"and the shader declares it otherwise "
                                        f"({' '.join(str(exc).split())})") from None
        for name in ("proj", "inv_proj"):
            if f"u_{name}" in prog:
                prog[f"u_{name}"].write(np.asarray(camera[name], np.float32).T.tobytes())
        self.vao.render(vertices=3)
        return {self.output: self.out}
