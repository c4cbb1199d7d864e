"""The command line's refusals of runs too large to start, named after the setting that makes them so."""
from __future__ import annotations

from scene import InputError, load_scene, make_config


def driving_key(err: InputError, module: object, scene_name: str, scene_ov: dict, config_ov: dict) -> InputError:
    """The refusal of a run too large to start, renamed after the --set key whose value makes it
    so: the one whose removal shrinks the refused quantity (memory or steps) most, by at least 10x,
    estimated from the sizes alone (module.work_estimate); the refusal as it was when none does."""
    steps = "time steps" in err.problem
    measure = lambda sov, cov: module.work_estimate(load_scene(scene_name, sov), make_config(scene_name, module.Config, cov))[steps]
    now = measure(scene_ov, config_ov)
    best, gain = None, 10.0
    for key in list(scene_ov) + list(config_ov):
        try:
            without = measure({k: v for k, v in scene_ov.items() if k != key}, {k: v for k, v in config_ov.items() if k != key})
        except InputError:  # the key is needed for a valid scene (it cannot be the culprit alone)
            continue
        if without > 0 and now / without > gain:
            best, gain = key, now / without
    if best is None:
        return err
    value = {**scene_ov, **config_ov}[best]
    label = best if best in scene_ov else f"config.{best}"
    return InputError(label, f"{label} = {value!r} makes the run too large: {err.problem}",
                      f"give {label} a value that keeps the estimate within the limit, or force = true (--force)")
