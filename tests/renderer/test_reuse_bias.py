"""``python -m reports.reuse_bias``: what a report records for each kept frame pass against
the pass's warm cost. The ratios are timings (reported, never asserted); what is asserted is
that each frame pass of the rendered scenes is measured, on both sides, with positive times."""
import math

from reports import reuse_bias


def test_every_frame_pass_of_each_scene_is_measured_both_ways(ctx):
    result = reuse_bias.measure(["cornell", "furnace"], warm=2, resolution=(32, 32))
    assert list(result["scenes"]) == ["cornell", "furnace"]
    for row in result["scenes"].values():
        assert set(row) == set(reuse_bias.FRAME_PASSES)
        for v in row.values():
            assert v["recorded"] > 0 and v["warm"] > 0
            assert math.isclose(v["ratio"], v["recorded"] / v["warm"])
    for p, s in result["passes"].items():
        ratios = [row[p]["ratio"] for row in result["scenes"].values()]
        assert s["scenes"] == 2 and s["min"] == min(ratios) and s["max"] == max(ratios)


def test_an_unknown_scene_is_one_line_and_exit_2(capsys):
    assert reuse_bias.main(["no-such-scene"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("reuse_bias: ") and "no-such-scene" in err
