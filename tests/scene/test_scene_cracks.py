"""Cracks in the scene definition: refused where they leave the body or break its rules, and kept
through TOML and JSON."""
from dataclasses import replace

import pytest

from scene import Crack, SceneError, load_scene, read_toml, scene_from_dict, scene_from_json, to_json

PLATE = load_scene("uenishi2009_smooth")


@pytest.mark.parametrize("start, end, field", [
    ((0.1, 0.1), (0.2, 0.12), "cracks.end"),
    ((0.1, 0.19), (0.5, 0.19), "cracks[0]"),
    ((0.5, 0.1), (1.2, 0.1), "cracks[0]"),
])
def test_bad_cracks_are_refused_with_the_field_named(start, end, field):
    """A crack neither along x nor z, on an outer edge, or reaching outside the body is refused."""
    with pytest.raises(SceneError) as err:
        replace(PLATE, cracks=(Crack(start, end),))
    assert err.value.field == field


def test_cracks_round_trip_through_toml_and_json(tmp_path):
    """A crack written in a scene file loads to the same scene, and survives the run file's JSON."""
    s = replace(PLATE, cracks=(Crack((0.2, 0.1), (0.5, 0.1), name="notch"),))
    assert scene_from_json(to_json(s)) == s
    path = tmp_path / "cracked.toml"
    path.write_text('name = "c"\nduration = 1.0\n[material]\nrho = 1000.0\nE = 1000.0\nnu = 0.3\n'
                    '[geometry]\nLx = 1.0\nLz = 0.19\n[[cracks]]\nstart = [0.2, 0.1]\nend = [0.5, 0.1]\n')
    assert scene_from_dict(read_toml(path)).cracks == (Crack((0.2, 0.1), (0.5, 0.1)),)
