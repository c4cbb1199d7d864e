"""The shipped scene files: each loads to its preset, and the scene reference (docs/scenes.md) is
generated from the schema and complete."""
import dataclasses
import pickle
from pathlib import Path

import pytest

import scene as sc
from scene import PRESETS, ConfigError, InputError, SceneError, load_scene, read_toml, scene_from_dict, scene_toml
from scene.reference import field_docs, reference_markdown

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_shipped_scene_files_load_to_their_presets(name):
    """scenes/NAME.toml is what `mpsfdm scenes --show NAME` prints, and loads to the preset's scene
    exactly (every float written exactly), so the files and the presets cannot drift apart."""
    path = ROOT / "scenes" / f"{name}.toml"
    scene = load_scene(name)
    assert path.read_text() == scene_toml(scene), f"regenerate with: mpsfdm scenes --show {name} > {path}"
    assert scene_from_dict(read_toml(path)) == scene
    assert load_scene(str(path)) == scene


def test_scene_reference_is_generated_and_complete():
    """docs/scenes.md is what `python -m scene.reference` writes from the dataclasses, and every key
    of every scene table has a meaning there (a new field without a docstring line fails)."""

    assert (ROOT / "docs" / "scenes.md").read_text() == reference_markdown(), "regenerate: python -m scene.reference > docs/scenes.md"
    for cls in (sc.Scene, sc.Material, sc.Geometry, sc.Boundaries, sc.Boundary, sc.Wavelet, sc.PointForce, sc.PlaneWave,
                sc.Receivers, sc.Line, sc.Output, sc.Layer, sc.Crack):
        missing = [f.name for f in dataclasses.fields(cls) if not field_docs(cls).get(f.name)]
        assert not missing, (cls.__name__, missing)


def test_an_input_error_crosses_a_process_boundary_as_itself():
    """A refusal raised in a worker process (the bench's scaling children, the sweeps' tasks) is
    pickled back to the parent: each InputError class comes back as itself with its field, problem
    and fix, so that the parent prints the one-line refusal instead of a broken process pool."""
    for cls in (InputError, SceneError, ConfigError):
        err = pickle.loads(pickle.dumps(cls("config.spacing", "must be positive", "use spacing > 0")))
        assert type(err) is cls and (err.field, err.problem, err.fix) == ("config.spacing", "must be positive",
                                                                           "use spacing > 0")
        assert str(err) == "config.spacing: must be positive; use spacing > 0"
