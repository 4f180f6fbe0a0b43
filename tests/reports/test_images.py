"""The report's PNGs: lossless at the compression level chosen for speed."""
import numpy as np

from reports import images


def _read(path):
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    try:
        spec = inp.spec()
        return inp.read_image(0, 0, 0, spec.nchannels, "uint8")
    finally:
        inp.close()


def test_png_is_lossless_and_compressed_at_the_chosen_level(tmp_path, monkeypatch):
    y, x = np.mgrid[0:96, 0:128]
    rgb8 = np.stack([x * 2, y * 2, (x + y) % 256], -1).astype(np.uint8)
    rgb8[40:50, 60:70] = np.random.default_rng(3).integers(0, 256, (10, 10, 3), dtype=np.uint8)
    chosen = images.write_png(tmp_path / "chosen.png", rgb8)
    np.testing.assert_array_equal(_read(chosen), rgb8)
    monkeypatch.setattr(images, "PNG_COMPRESSION", 0)
    stored = images.write_png(tmp_path / "stored.png", rgb8)
    np.testing.assert_array_equal(_read(stored), rgb8)
    # the level reaches the writer: level 0 stores the pixels uncompressed
    assert chosen.stat().st_size < 0.5 * stored.stat().st_size
