"""benchmarks.bench_transport.converged with a checkpoint folder: a second run reads every
render from the folder (it renders nothing) and reports the same agreement; another scene, or
other simulator code, reads none of the first run's files."""

import pytest


def _converged(tmp_path, width=8):
    from benchmarks import bench_transport

    return bench_transport.converged(waters=("pure",), width=width, height=6, spp=(4, 4), seeds=2,
                                     checkpoint=tmp_path, log=lambda *a: None)[0]


def test_a_checkpointed_agreement_run_resumes_without_rendering_and_a_new_scene_renders(tmp_path, monkeypatch):
    from benchmarks import bench_transport

    first = _converged(tmp_path)
    assert len(list(tmp_path.glob("*.npz"))) == 4                       # 2 integrators x 2 seeds
    assert not list(tmp_path.glob(".*"))                                # no temporary left behind

    def no_render(*args, **kwargs):
        raise AssertionError("rendered although the checkpoint holds the render")

    monkeypatch.setattr(bench_transport, "_run", no_render)
    assert _converged(tmp_path) == first
    with pytest.raises(AssertionError, match="rendered although"):       # control: another scene
        _converged(tmp_path, width=10)
    monkeypatch.setattr(bench_transport, "_simulator_code_label", lambda: "other code")
    with pytest.raises(AssertionError, match="rendered although"):       # control: other code
        _converged(tmp_path)


def test_a_checkpoint_that_is_a_file_and_seeds_that_do_not_divide_the_samples_are_refused(tmp_path):
    from benchmarks import bench_transport
    from colorshift.errors import InputError

    (tmp_path / "a-file").write_text("")
    with pytest.raises(InputError, match="is a file"):
        bench_transport.converged(waters=("pure",), spp=(4, 4), seeds=2, checkpoint=tmp_path / "a-file")
    with pytest.raises(InputError, match="divide each spp"):
        bench_transport.converged(waters=("pure",), spp=(4, 6), seeds=4)
