"""A report evaluates each scene's comparisons on threads once its renders are done
(reports/evaluation.py): the report is the same, to the byte, for any number of threads, and its
phases still add up to no more than the run."""
import hashlib
import json
import threading

import pytest

from reports import evaluation, phases, report, schema

RES, SPP = (24, 24), 8
SCENES = ["cornell", "furnace"]  # 11 comparisons: shared renders, knob points, FLIP, blame


def _volatile_free(rep: dict) -> dict:
    out = {k: v for k, v in rep.items() if k != "generated"}
    for c in out["comparisons"]:
        timing = c.pop("timing")
        c["points"] = [{k: v for k, v in p.items() if k != "seconds"}
                       for p in timing.get("quality_points", [])]
    return out


def _images(folder) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted((folder / "images").iterdir())}


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("cache")


def test_any_thread_count_gives_the_same_report(tmp_path, cache):
    one = report.build(SCENES, tmp_path / "one", resolution=RES, spp=SPP, cache_dir=cache,
                       repeats=1, threads=1)
    three = report.build(SCENES, tmp_path / "three", resolution=RES, spp=SPP, cache_dir=cache,
                         repeats=1, threads=3)
    assert not any(c.get("error") for c in one["comparisons"])
    a, b = _volatile_free(one), _volatile_free(three)
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    assert _images(tmp_path / "one") == _images(tmp_path / "three")
    assert sum(len(c["points"]) for c in a["comparisons"]) > 0  # the knob's RMSEs compared too
    # one thread: no parallel block; three: one per scene, every evaluation booked
    assert one["generated"]["evaluation"]["wall"] == 0
    ev = three["generated"]["evaluation"]
    assert ev["threads"] == 3 and ev["wall"] > 0
    assert set(ev["thread_seconds"]) == {"metrics", "flip", "images"}
    assert sum(ev["thread_seconds"].values()) <= ev["busy_thread_seconds"] + 1e-6
    ph = three["generated"]["phases"]
    assert sum(ph[k] for k in phases.PHASES) <= ph["total"] + 1e-3 and ph["other"] >= 0
    on_disk = schema.load(tmp_path / "three" / "report.json")
    assert on_disk["generated"]["evaluation"] == ev


def test_the_threads_wall_time_is_shared_among_their_phases_in_proportion():
    """The waiting thread's wall time goes to the phases the workers ran, in the proportion of
    their thread-seconds to the workers' busy time; what they spent outside any phase stays
    unbooked ("other"), so the tally never exceeds the wall time."""
    release = threading.Barrier(2)

    def work(name):
        with phases.busy():
            release.wait(timeout=30)  # both threads are in their block at once
            with phases.phase(name):
                sum(range(20000))

    with phases.collect() as tally:
        with phases.parallel(2):
            workers = [threading.Thread(target=work, args=(n,)) for n in ("metrics", "flip")]
            for t in workers:
                t.start()
            for t in workers:
                t.join()
    par = tally.parallel
    assert par["blocks"] == 1 and par["threads"] == 2 and par["busy"] > 0
    for name in ("metrics", "flip"):
        spent = par["phases"][name]
        assert 0 < spent <= par["busy"]
        assert tally[name] == pytest.approx(par["wall"] * spent / par["busy"], rel=1e-12)
    assert tally["metrics"] + tally["flip"] <= par["wall"]
    assert tally["gl"] == tally["images"] == 0


def test_a_failure_on_a_thread_is_raised_in_order_and_nothing_else_starts():
    started = []

    def ok(i):
        started.append(i)
        return i

    def bad(i):
        started.append(i)
        raise OSError(f"disk full at {i}")

    batch = evaluation.Batch(threads=1)  # in order: what follows the failure never starts
    slots = [batch.add(ok, 0), batch.add(bad, 1), batch.add(ok, 2)]
    with pytest.raises(OSError, match="at 1"):
        batch.run()
    assert started == [0, 1] and slots[0].value == 0 and not slots[2].done

    batch = evaluation.Batch(threads=2)
    slots = [batch.add(bad, 0), batch.add(ok, 1)]
    with pytest.raises(OSError, match="at 0"):
        batch.run()
    assert not slots[0].done


def test_no_evaluation_thread_touches_mitsuba(tmp_path, cache, monkeypatch):
    """Mitsuba's logger calls back into Python under its own lock: two threads in it deadlock
    on that lock and the GIL (a report hung so, the sample count being asked on an evaluation
    thread). Everything Mitsuba answers is asked while staging, on the main thread."""
    from scenes.loader import LoadedScene

    off_main = []
    mitsuba, sample_count = LoadedScene.mitsuba, LoadedScene.sample_count

    def note(what):
        if threading.current_thread() is not threading.main_thread():
            off_main.append((what, threading.current_thread().name))

    def watched_mitsuba(self):
        note("mitsuba")
        return mitsuba.fget(self)

    def watched_sample_count(self, n):
        note("sample_count")
        return sample_count(self, n)

    monkeypatch.setattr(LoadedScene, "mitsuba", property(watched_mitsuba))
    monkeypatch.setattr(LoadedScene, "sample_count", watched_sample_count)
    rep = report.build(SCENES, tmp_path / "out", resolution=RES, spp=SPP, cache_dir=cache,
                       repeats=1, threads=2)
    assert rep["generated"]["evaluation"]["wall"] > 0  # the threads did run
    assert off_main == []


def test_a_scene_staged_out_of_order_is_evaluated_once_all_of_it_is_staged(tmp_path,
                                                                          monkeypatch):
    """A distributed run stages each comparison when its references arrive: here cornell's
    indirect1 ones first, so its last-listed comparison (ssgi) is staged before direct's.
    Its evaluations still run together, once every one of them is staged."""
    from tests.tasks.test_pipeline import InlineExecutor

    class IndirectFirst(InlineExecutor):
        def wait(self, futures, timeout):
            done = sorted(futures, key=lambda f: "indirect1" not in futures[f].label)
            return done[:1]

    batches, run = [], evaluation.Batch.run

    def counted(self, *args, **kwargs):
        batches.append(len(self._queued))
        return run(self, *args, **kwargs)

    monkeypatch.setattr(evaluation.Batch, "run", counted)
    started = []
    rep = report.build(["cornell"], tmp_path / "out", resolution=RES, spp=SPP,
                       cache_dir=tmp_path / "cache", repeats=1, threads=2,
                       executor=IndirectFirst(),
                       progress=lambda i, n, what: started.append(what))
    order = [c for c in started if c != "writing"]
    assert order.index("cornell ssgi") < order.index("cornell direct")  # out of order
    assert [n for n in batches if n] == [5]
    assert not any(c.get("error") for c in rep["comparisons"])


def test_after_ctrl_c_an_evaluation_thread_stops_at_its_next_phase(monkeypatch):
    """SIGINT reaches the main thread only; a worker in the middle of an evaluation (HDR-FLIP
    at 1024x1024 takes seconds) stops when it next enters a phase, and none starts after."""
    from scenes import errors

    reached = []

    def evaluation_step(i):
        with phases.phase("metrics"):
            reached.append(("metrics", i))
        errors.note_sigint()  # Ctrl-C arrives between its two phases
        with phases.phase("flip"):
            reached.append(("flip", i))

    monkeypatch.setattr(errors, "_sigint_seen", False)
    batch = evaluation.Batch(threads=2)
    slots = [batch.add(evaluation_step, 0), batch.add(evaluation_step, 1)]
    with phases.collect(), pytest.raises(KeyboardInterrupt):
        batch.run()
    assert ("flip", 0) not in reached and ("flip", 1) not in reached
    assert not any(s.done for s in slots)
    with phases.phase("io"):  # the main thread's own phases still run (its cleanup)
        pass
