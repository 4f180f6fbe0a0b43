"""The broken outputs every gate must fail, and how they are measured."""
from __future__ import annotations

import numpy as np

import metrics
from reports import nulls


def _image(h=6, w=10):
    return np.arange(h * w * 3, dtype=np.float32).reshape(h, w, 3) / (h * w * 3)


def test_shift_moves_the_image_diagonally_without_wrapping_around():
    img = _image()
    out = nulls.shifted(img, 4)
    assert np.array_equal(out[4:, 4:], img[:-4, :-4])
    assert np.array_equal(out[4:, :4], np.repeat(img[:-4, :1], 4, axis=1))  # the edges repeat
    assert np.array_equal(out[:4, 4:], np.repeat(img[:1, :-4], 4, axis=0))
    thin = _image(h=12, w=3)  # narrower than the shift: by what the film allows
    assert np.array_equal(nulls.shifted(thin, 4)[4:, 2:], thin[:-4, :1])
    assert np.array_equal(nulls.shifted(_image(1, 1), 4), _image(1, 1))


def test_null_outputs():
    img = _image()
    out = nulls.null_outputs(img)
    assert set(out) == {"black", "half", "double", "shifted"}
    assert not out["black"].any()
    assert np.array_equal(out["half"] * 2, img) and np.array_equal(out["double"], img * 2)
    off = nulls.null_outputs(img, off_value=1.0)["off"]
    assert (off == 1.0).all() and off.shape == img.shape


def test_measure_records_each_null_and_skips_those_equal_to_the_output():
    ref = _image() + 0.1
    out = ref * 0.9
    m = nulls.measure(out, ref, names=("rmse", "relmse", "flip_hdr", "mean_bias"), visible=ref,
                      visible_names=("rmse",))
    assert m["black"]["reference"] == {
        "rmse": metrics.rmse(ref, 0 * ref), "relmse": metrics.relmse(ref, 0 * ref),
        "mean_bias": -1.0}  # FLIP is not measured on broken outputs (its cost)
    assert abs(m["double"]["reference"]["mean_bias"] - 0.8) < 1e-6  # 2 x 0.9 of the reference
    assert m["half"]["visible"] == {"rmse": metrics.rmse(ref, out * np.float32(0.5))}
    black = nulls.measure(np.zeros_like(ref), ref, names=("rmse",), visible=None)
    assert black["black"] == black["half"] == black["double"] == black["shifted"] == \
        {"equals_output": True}


def test_required_nulls_by_metric():
    assert nulls.required("rmse") == {"black", "half", "double", "shifted", "off"}
    assert nulls.required("mean_bias") == {"black", "half", "double", "off"}
    assert nulls.required("flip_hdr") is None
