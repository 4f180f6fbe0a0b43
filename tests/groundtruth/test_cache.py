"""The content-addressed cache: hits, keys, the EXR layout, corrupt and stale entries."""
from __future__ import annotations

import os
import warnings

import numpy as np
import pytest

from groundtruth import exr, layers
from groundtruth.cache import CACHE_FORMAT_VERSION, Cache, CacheWarning, variant_family
from groundtruth.reference import META_FIELDS, get_reference
from scenes import load
from scenes.errors import InputError

KW = dict(spp=16, passes=4)


@pytest.fixture()
def corner(corner_xml):
    return load(corner_xml, resolution=(24, 24))


def test_miss_then_hit(corner, tmp_path):
    a = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    b = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    assert not a.cache_hit and b.cache_hit and a.path == b.path
    assert a.path.parent == tmp_path / "references" and a.path.name == a.meta["key"] + ".exr"
    assert np.array_equal(a.layer("ao"), b.layer("ao"))
    assert np.array_equal(a.variance("ao"), b.variance("ao"))
    assert b.render_seconds == pytest.approx(a.render_seconds)
    forced = get_reference(corner, "ao", cache_dir=tmp_path, force=True, **KW)
    assert not forced.cache_hit and forced.path == a.path


def test_key_holds_what_changes_the_image(corner, tmp_path):
    base = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    paths = {base.path}
    for kw in (dict(seed=1), dict(spp=32), dict(passes=2), dict(method_params={"radius": 0.3}),
               dict(footprint="centre")):
        ref = get_reference(corner, "ao", cache_dir=tmp_path, **{**KW, **kw})
        assert not ref.cache_hit, kw
        paths.add(ref.path)
    other_res = get_reference(load(corner.source, resolution=(20, 24)), "ao", cache_dir=tmp_path,
                              **KW)
    paths.add(other_res.path)
    assert len(paths) == 7
    # The default is the box-filtered pixel, and says so in the header.
    assert base.footprint == "area"
    assert get_reference(corner, "ao", cache_dir=tmp_path, footprint="area", **KW).cache_hit
    # The radius does not change `full` or `direct`, so it is not in their keys.
    f1 = get_reference(corner, "direct", cache_dir=tmp_path, **KW)
    f2 = get_reference(corner, "direct", cache_dir=tmp_path, method_params={"radius": 0.3}, **KW)
    assert f2.cache_hit and f1.path == f2.path
    assert variant_family("llvm_ad_rgb") == variant_family("cuda_ad_rgb") == "jit"
    assert variant_family("scalar_rgb") == "scalar"
    assert base.meta["variant_family"] == variant_family(base.meta["variant"])


def test_spp_rounds_up_to_whole_passes(corner, tmp_path):
    ref = get_reference(corner, "ao", cache_dir=tmp_path, spp=10, passes=4)
    assert ref.meta["spp"] == 12 and ref.meta["spp_per_pass"] == 3


def test_env_var_sets_the_location(corner, tmp_path, monkeypatch):
    monkeypatch.setenv("SSGI_CACHE_DIR", str(tmp_path / "env-cache"))
    ref = get_reference(corner, "ao", **KW)
    assert ref.path.parent == tmp_path / "env-cache" / "references"


def test_exr_layout_and_header(reference, corner_xml):
    import OpenImageIO as oiio

    loaded = load(corner_xml)
    ref = reference(loaded, "indirect1", spp=256)  # the session's corner reference
    inp = oiio.ImageInput.open(str(ref.path))
    spec = inp.spec()
    inp.close()
    names = set(spec.channelnames)
    for layer in ("indirect1", "indirect1.visible", "indirect1.glossy.visible",
                  "indirect1.diffuse.visible.near"):
        for c in "RGB":
            assert f"{layer}.{c}" in names and f"variance.{layer}.{c}" in names
    assert len(names) == len(layers.indirect1_names()) * 6  # 45 layers: mean and variance, RGB
    get = spec.getattribute
    assert get("ssgi:scene_hash") == loaded.content_hash
    assert get("ssgi:component") == "indirect1"
    assert (get("ssgi:width"), get("ssgi:height")) == loaded.resolution
    assert get("ssgi:spp") == 256 and get("ssgi:passes") == 8 and get("ssgi:seed") == 0
    assert get("ssgi:footprint") == "area"
    assert get("ssgi:cache_format") == CACHE_FORMAT_VERSION
    assert get("ssgi:variant") == ref.meta["variant"]
    import drjit
    import mitsuba

    assert get("ssgi:mitsuba_version") == mitsuba.__version__
    assert get("ssgi:drjit_version") == drjit.__version__
    assert get("ssgi:render_seconds") > 0
    # a scene outside the library: r from its size (scenes.registry.scaled_radius)
    from scenes.registry import method_radius

    assert f'"radius": {method_radius(None, loaded.data)}' in get("ssgi:method_params")
    assert get("compression") == "zip"


def _warns_and_rerenders(corner, tmp_path, match):
    with pytest.warns(CacheWarning, match=match):
        ref = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    assert not ref.cache_hit
    with warnings.catch_warnings():
        warnings.simplefilter("error", CacheWarning)
        again = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    assert again.cache_hit
    return ref


def test_truncated_entry_is_rerendered(corner, tmp_path):
    good = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    data = good.path.read_bytes()
    good.path.write_bytes(data[: len(data) // 2])
    ref = _warns_and_rerenders(corner, tmp_path, "unusable")
    assert np.array_equal(ref.layer("ao"), good.layer("ao"))  # same seed, same image


def test_garbage_entry_is_rerendered(corner, tmp_path):
    good = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    good.path.write_bytes(b"not an exr at all")
    _warns_and_rerenders(corner, tmp_path, "cannot open")


@pytest.mark.parametrize("field, value", [("spp", 999), ("scene_hash", "0" * 64),
                                          ("key", "f" * 64), ("cache_format", 0),
                                          ("variant_family", "other"),
                                          ("footprint", "centre")])
def test_metadata_mismatch_is_rerendered(corner, tmp_path, field, value):
    good = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    means, variances, meta = exr.read(good.path, META_FIELDS)
    exr.write(good.path, means, variances, {**meta, field: value})
    _warns_and_rerenders(corner, tmp_path, f"header {field}=")


def test_entry_without_a_footprint_is_never_read_as_one(corner, tmp_path):
    """A header from before footprints existed (all such entries were box-filtered) does not
    pass for either footprint: its old key is addressed by no request, and a file at a current
    key whose header lacks the field is re-rendered."""
    good = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    means, variances, meta = exr.read(good.path, META_FIELDS)
    legacy = {k: v for k, v in meta.items() if k != "footprint"}
    exr.write(good.path, means, variances, legacy)
    _warns_and_rerenders(corner, tmp_path, "header footprint=None, expected 'area'")
    from groundtruth.cache import cache_key, key_fields
    from groundtruth.reference import prepare

    p = prepare(corner, "ao", cache_dir=tmp_path, **KW)
    old_fields = {k: v for k, v in p.fields.items() if k != "footprint"}
    assert cache_key(old_fields) != p.key
    assert key_fields(corner.content_hash, p.settings, meta["variant"])["footprint"] == "area"


def test_missing_layer_is_rerendered(corner, tmp_path):
    good = get_reference(corner, "indirect1", cache_dir=tmp_path, **KW)
    means, variances, meta = exr.read(good.path, META_FIELDS)
    del means["indirect1.glossy.hidden"], variances["indirect1.glossy.hidden"]
    exr.write(good.path, means, variances, meta)
    with pytest.warns(CacheWarning, match="missing"):
        ref = get_reference(corner, "indirect1", cache_dir=tmp_path, **KW)
    assert not ref.cache_hit and "indirect1.glossy.hidden" in ref.names


def test_stale_temporaries_are_removed(corner, tmp_path):
    good = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    stale = good.path.with_name(f".tmp-{good.path.stem}-4242-deadbeef.exr")
    stale.write_bytes(b"half a file")
    again = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    assert again.cache_hit and not stale.exists()
    assert sorted(p.name for p in good.path.parent.iterdir()) == sorted(
        [good.path.name, good.path.stem + ".lock"])


def test_unwritable_cache_dir_is_bad_input(corner, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    with pytest.raises(InputError, match="not writable"):
        get_reference(corner, "ao", cache_dir=blocker / "cache", **KW)
    with pytest.raises(InputError, match="not writable"):
        Cache(blocker)


@pytest.mark.parametrize("kw, match", [(dict(spp=0), "spp"), (dict(spp=-4), "spp"),
                                       (dict(spp=1 << 30), "spp"), (dict(passes=1), "passes"),
                                       (dict(seed=-1), "seed"),
                                       (dict(method_params={"radius": 0}), "radius"),
                                       (dict(method_params={"radius": 1e39}),
                                        "radius must fit a 32-bit float"),
                                       (dict(method_params={"r": 1}), "unknown method"),
                                       (dict(footprint="middle"), "footprint must be one of "
                                                                  "centre, area"),
                                       (dict(resolution=(0, 10)), "resolution")])
def test_bad_arguments(corner, tmp_path, kw, match):
    with pytest.raises(InputError, match=match):
        get_reference(corner.source, "ao", cache_dir=tmp_path, **{**KW, **kw})
    with pytest.raises(InputError, match="unknown component"):
        get_reference(corner, "glossy", cache_dir=tmp_path)


def test_unknown_layer_is_bad_input(corner, tmp_path):
    ref = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    with pytest.raises(InputError, match="no layer"):
        ref.layer("indirect1")


def test_an_entry_is_decoded_once_until_its_file_changes(corner, tmp_path, monkeypatch):
    import groundtruth.reference as reference

    first = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    reads = []
    real = exr.read
    monkeypatch.setattr(exr, "read", lambda *a, **k: reads.append(a[0]) or real(*a, **k))
    again = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    twice = get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    # the render checked its temporary; the entry itself is decoded once, by the first hit
    assert again.cache_hit and twice.cache_hit and len(reads) == 1
    assert np.array_equal(twice.layer("ao"), first.layer("ao"))
    with pytest.raises(ValueError):
        twice.layer("ao")[0, 0, 0] = 1.0  # shared with every later reader: read-only
    n = len(reads)
    data = first.path.read_bytes()
    first.path.write_bytes(data)  # the same bytes, written again: another modification time
    st = first.path.stat()
    os.utime(first.path, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))
    get_reference(corner, "ao", cache_dir=tmp_path, **KW)
    assert len(reads) == n + 1
    first.path.write_bytes(data[: len(data) // 2])  # a changed entry is read, and refused
    _warns_and_rerenders(corner, tmp_path, "unusable")
    assert len(reference._DECODED) <= reference.DECODED_ENTRIES
