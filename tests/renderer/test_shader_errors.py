"""A shader that does not compile is one located error (bad input, exit 2), whichever pass's
it is: a built-in pass's GLSL edited under ``ssgi compare --watch`` had moderngl's own error
escape as an internal one (exit 70), which ended the watch loop."""
from __future__ import annotations

import pytest

from renderer import glsl
from renderer.errors import RendererError

GOOD_FRAG = "layout(location = 0) out vec4 o;\nvoid main() { o = vec4(1.0); }\n"


def test_a_fragment_error_names_the_included_file_and_line(ctx, tmp_path):
    (tmp_path / "helper.glsl").write_text("float helper() {\n    return 1.0\n}\n")
    (tmp_path / "pass.frag").write_text('#include "helper.glsl"\n' + GOOD_FRAG)
    with pytest.raises(glsl.ShaderError) as err:
        glsl.program(ctx, tmp_path, fragment="pass.frag")
    assert isinstance(err.value, RendererError)
    assert str(err.value).startswith("shader pass.frag does not compile: helper.glsl:3")


def test_a_vertex_error_names_the_vertex_file(ctx, tmp_path):
    (tmp_path / "pass.vert").write_text("void main() {\n    gl_Position = vec4(0.0)\n}\n")
    (tmp_path / "pass.frag").write_text(GOOD_FRAG)
    with pytest.raises(glsl.ShaderError, match=r"shader pass\.vert does not compile: pass\.vert:3"):
        glsl.program(ctx, tmp_path, vertex="pass.vert", fragment="pass.frag")


def test_a_compute_error_and_a_good_shader_after_it(ctx, tmp_path):
    (tmp_path / "k.comp").write_text("layout(local_size_x = 1) in;\nvoid main() { undefined_name; }\n")
    with pytest.raises(glsl.ShaderError, match=r"shader k\.comp does not compile: k\.comp:2"):
        glsl.compute(ctx, tmp_path, "k.comp")
    # the failure is not kept: the fixed file compiles (the watch loop's next save)
    (tmp_path / "k.comp").write_text("layout(local_size_x = 1) in;\nvoid main() { }\n")
    assert glsl.compute(ctx, tmp_path, "k.comp") is not None
    assert ctx.error == "GL_NO_ERROR"
