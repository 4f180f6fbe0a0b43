"""GI fractions add up, hit 0 and 1 where built to, and blame masks select what they claim (synthetic layers)."""

import numpy as np
import pytest

import metrics
from metrics import MetricInputError

Y = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709, restated here rather than imported


@pytest.fixture
def layers(rng):
    visible = rng.uniform(0, 1, size=(16, 12, 3))
    offscreen = rng.uniform(0, 0.5, size=visible.shape)
    hidden = rng.uniform(0, 0.2, size=visible.shape)
    visible[0, :] = offscreen[0, :] = hidden[0, :] = 0.0  # a row without one-bounce light
    # float32 like an EXR layer: the parts then add up only to rounding.
    parts = {k: v.astype(np.float32) for k, v in
             {"visible": visible, "offscreen": offscreen, "hidden": hidden}.items()}
    total = (visible + offscreen + hidden).astype(np.float32)
    return total, parts


def test_fractions_add_up_to_one(layers):
    total, p = layers
    f = metrics.blame_fractions(total, p["visible"], p["offscreen"], p["hidden"])
    assert f.visible + f.offscreen + f.hidden == pytest.approx(1.0, abs=1e-6)  # float32 rounding of the layers
    expected_off = (p["offscreen"].astype(float) @ Y).sum() / (total.astype(float) @ Y).sum()
    assert f.offscreen == pytest.approx(expected_off, rel=1e-12)
    assert metrics.offscreen_loss(total, p["offscreen"]) == pytest.approx(f.offscreen, rel=1e-12)
    assert metrics.hidden_loss(total, p["hidden"]) == pytest.approx(f.hidden, rel=1e-12)


def test_fraction_maps_add_up_per_pixel_and_are_zero_without_energy(layers):
    total, p = layers
    maps = metrics.blame_fraction_maps(total, p)
    s = maps["visible"] + maps["offscreen"] + maps["hidden"]
    lit = (total.astype(float) @ Y) > 0
    np.testing.assert_allclose(s[lit], 1.0, atol=1e-6)  # float32 rounding of the layers
    assert np.all(s[0] == 0.0) and np.isfinite(s).all()
    single = metrics.fraction_map(total, p["visible"])
    np.testing.assert_array_equal(single, maps["visible"])
    assert np.all(metrics.fraction_map(np.zeros((3, 3, 3)), np.zeros((3, 3, 3))) == 0.0)


def test_all_offscreen_gives_loss_one_and_none_hidden():
    total = np.full((4, 4, 3), 0.3)
    zero = np.zeros_like(total)
    assert metrics.offscreen_loss(total, total) == 1.0
    assert metrics.hidden_loss(total, zero) == 0.0
    f = metrics.blame_fractions(total, zero, total, zero)
    assert (f.visible, f.offscreen, f.hidden) == (0.0, 1.0, 0.0)
    assert f.to_dict() == {"visible": 0.0, "offscreen": 1.0, "hidden": 0.0}
    assert metrics.far_field_share(total, zero) == 0.0
    assert metrics.far_field_share(total, total) == 1.0


def test_luminance_and_sum_weighting_by_hand():
    total = np.ones((2, 2, 3))
    red = np.zeros_like(total)
    red[..., 0] = 1.0
    assert metrics.offscreen_loss(total, red) == pytest.approx(0.2126, rel=1e-12)
    assert metrics.offscreen_loss(total, red, weights="sum") == pytest.approx(1 / 3, rel=1e-12)
    mask = np.array([[True, False], [False, False]])
    assert metrics.offscreen_loss(total, red, mask=mask) == pytest.approx(0.2126, rel=1e-12)
    np.testing.assert_allclose(metrics.energy(red), 0.2126, rtol=1e-12)
    with pytest.raises(MetricInputError, match="weights 'max'"):
        metrics.offscreen_loss(total, red, weights="max")


def test_layers_that_do_not_add_up_are_refused(layers):
    total, p = layers
    with pytest.raises(MetricInputError, match=r"visible \+ offscreen \+ hidden = 1\.\d+ x total"):
        metrics.blame_fractions(total, p["visible"] * 1.5, p["offscreen"], p["hidden"])
    with pytest.raises(MetricInputError, match="a part cannot exceed its total"):
        metrics.offscreen_loss(p["hidden"], p["visible"])


def test_bad_gi_layers_are_refused(layers):
    total, p = layers
    neg = p["hidden"].copy()
    neg[3, 3, 1] = -0.1
    with pytest.raises(MetricInputError, match=r"hidden has 1 pixel with negative values.*radiance"):
        metrics.hidden_loss(total, neg)
    with pytest.raises(MetricInputError, match=r"offscreen shape \(16, 11, 3\) != total shape \(16, 12, 3\)"):
        metrics.offscreen_loss(total, p["offscreen"][:, :11])
    black = np.zeros((4, 4, 3))
    with pytest.raises(MetricInputError, match="total one-bounce energy inside the mask is 0"):
        metrics.offscreen_loss(black, black)
    mask = np.zeros(total.shape[:2], bool)
    mask[0, 0] = True  # the unlit row
    with pytest.raises(MetricInputError, match="total one-bounce energy inside the mask is 0"):
        metrics.blame_fractions(total, p["visible"], p["offscreen"], p["hidden"], mask=mask)


def _pixel(v, o, h):
    return [np.full(3, v), np.full(3, o), np.full(3, h)]


def test_blame_masks_select_the_dominant_part():
    # One row of four pixels: visible-heavy, offscreen-heavy, mixed, black.
    rows = [_pixel(0.7, 0.2, 0.1), _pixel(0.1, 0.6, 0.3), _pixel(0.4, 0.3, 0.3), _pixel(0, 0, 0)]
    vis, off, hid = (np.array([[r[i] for r in rows]]) for i in range(3))
    total = vis + off + hid
    parts = {"visible": vis, "offscreen": off, "hidden": hid}
    m = metrics.blame_masks(total, parts)
    assert m["visible"].tolist() == [[True, False, False, False]]
    assert m["offscreen"].tolist() == [[False, True, False, False]]
    assert m["hidden"].tolist() == [[False, False, False, False]]
    loose = metrics.blame_masks(total, parts, min_fraction=0.35)
    assert loose["visible"].tolist() == [[True, False, True, False]]
    with pytest.raises(MetricInputError, match="min_fraction = 1.0"):
        metrics.blame_masks(total, parts, min_fraction=1.0)


def test_error_by_mask_and_error_against_visible(layers, rng):
    total, p = layers
    test = p["visible"] + rng.normal(0, 0.05, size=total.shape)
    masks = metrics.blame_masks(total, p)
    masks["nothing"] = np.zeros(total.shape[:2], bool)
    out = metrics.error_by_mask(total, test, masks)
    vm = masks["visible"]
    d = (test - total.astype(float))[vm]
    assert out["visible"] == pytest.approx(np.sqrt(np.mean(d ** 2)), rel=1e-12)
    assert out["nothing"] is None
    rel = metrics.error_by_mask(total, test, {"visible": vm}, metric="relmse", eps=1.0)
    td = total.astype(float)[vm]
    assert rel["visible"] == pytest.approx(np.mean(d ** 2 / (td ** 2 + 1.0)), rel=1e-12)
    vis = p["visible"].astype(float)
    assert metrics.method_error_vs_visible(p["visible"], test) == pytest.approx(
        np.sqrt(np.mean((test - vis) ** 2)), rel=1e-12)
    assert metrics.method_error_vs_visible(p["visible"], test, metric=metrics.mse) == pytest.approx(
        np.mean((test - vis) ** 2), rel=1e-12)
    with pytest.raises(MetricInputError, match=r"mask 'bad' dtype float64 is not bool"):
        metrics.error_by_mask(total, test, {"bad": np.ones(total.shape[:2])})
