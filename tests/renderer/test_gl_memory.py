"""GL objects go with their Python objects: llvmpipe's textures are host memory, and moderngl by
default frees none, so every renderer a report or `ssgi compare --watch` dropped had kept its
G-buffer and shadow atlas (renderer/context.py: ``gc_mode`` and :func:`release_dead`)."""
import os

import scenes
from renderer import context, pipeline

MIB = 2**20


def _resident_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_a_dropped_renderer_gives_its_gl_memory_back():
    ld = scenes.load("env-sky")  # 128x128; its shadow atlas is 4608^2 R32F and depth: 170 MB

    def one():
        r = pipeline.Renderer(ld.data)
        r.render("direct", repeats=1, warmup=0)

    def resident():
        context.release_dead()
        context.get_context().finish()  # llvmpipe frees a texture once no draw holds it
        return _resident_bytes()

    one()
    one()  # the allocator's pools and the programs are warm from here
    before = resident()
    for _ in range(5):
        one()
    # Kept, five renderers were 850 MB more (393 -> 914 MB over the first four). Freed, the
    # growth measured 0 to 199 MB over six runs (the allocator keeps some): it does not add up.
    assert resident() - before < 400 * MIB


def test_an_object_released_by_hand_then_dropped_is_skipped():
    ctx = context.get_context()
    context.release_dead()
    tex = ctx.texture((4, 4), 1)
    tex.release()  # what the passes do with pyramids and targets they rebuild
    del tex  # moderngl queues its InvalidObject, which has no release()
    buf = ctx.buffer(b"\0" * 16)
    del buf
    assert context.release_dead() == 1  # the buffer; the released texture is skipped
    assert len(ctx.objects) == 0
