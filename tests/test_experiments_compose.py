"""Every experiment in conf/experiment/ composes with `+experiment=NAME` and its objects build."""

from __future__ import annotations

import functools
import inspect
import typing
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.hydra_config import HydraConfig
from hydra.utils import get_object, instantiate
from omegaconf import DictConfig, OmegaConf

from trn.config import register_resolvers
from trn.config_check import check_config

CONF = Path(__file__).resolve().parent.parent / "conf"
EXPERIMENTS = sorted(p.stem for p in (CONF / "experiment").glob("*.yaml"))

register_resolvers()


def target_nodes(node, path: str = ""):
    """(dotted path, node) for every mapping with a `_target_`, outermost first."""
    if isinstance(node, DictConfig):
        if "_target_" in node:
            yield path, node
            return  # instantiate builds nested targets with their parent
        for key in node:
            yield from target_nodes(node[key], f"{path}.{key}" if path else str(key))


def compose_experiment(name: str, tmp_path: Path, *overrides: str) -> DictConfig:
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(
            "run",
            overrides=[f"+experiment={name}", f"paths.output_dir={tmp_path}", *overrides],
            return_hydra_config=True,
        )
    HydraConfig.instance().set_config(cfg)
    return cfg


def test_there_are_experiments():
    assert EXPERIMENTS, "conf/experiment/ is empty"


#: Experiments whose objects take long to build even on the tiny world (a ResNet-50 U-Net++ from scratch: ~40 s
#: here): `make test-slow`.
SLOW_TO_BUILD = {"train_challenge"}

#: The world the fast suite builds every experiment's objects on: the default world's catalog (world=moonlike,
#: 1.8 M craters) takes ~2 min to draw on a fresh clone, once per test process. The slow suite builds each on
#: its own world.
FAST_WORLD = "world=synthetic_tiny"


@pytest.fixture(scope="session")
def world_cache(tmp_path_factory) -> Path:
    """One cache folder for the slow suite's own-world builds (one per xdist worker): the first experiment on a
    world draws its catalog from scratch (~3 min for the default world's, most of it the listing rule), the
    rest on the same world find it under the same key -- 40 experiments x 3 min had made the slow suite ~1 h."""
    return tmp_path_factory.mktemp("world_cache")


@pytest.mark.parametrize(
    "name,own_world",
    [pytest.param(n, False, marks=pytest.mark.slow) if n in SLOW_TO_BUILD else (n, False) for n in EXPERIMENTS]
    + [pytest.param(n, True, marks=pytest.mark.slow) for n in EXPERIMENTS],
)
def test_experiment_composes_and_instantiates(name: str, own_world: bool, tmp_path: Path, request):
    world = f"paths.cache_dir={request.getfixturevalue('world_cache')}" if own_world else FAST_WORLD
    cfg = compose_experiment(name, tmp_path, world)
    assert cfg.hydra.runtime.choices.experiment == name
    assert str(cfg.hydra.run.dir).startswith(str(tmp_path))
    job_cfg = OmegaConf.masked_copy(cfg, [k for k in cfg if k != "hydra"])
    OmegaConf.resolve(job_cfg)  # every interpolation resolves
    check_config(job_cfg)  # every setting fits the signature of what it configures (a null where null is allowed)
    nodes = list(target_nodes(job_cfg))
    assert any(path == "task" for path, _ in nodes), "an experiment must pick a task"
    for path, node in nodes:
        obj = instantiate(node)
        target = get_object(node._target_)
        settings = {k for k in node if not str(k).startswith("_")}
        if node.get("_partial_"):  # a task or a filter: the callable with every setting bound
            assert isinstance(obj, functools.partial) and obj.func is target, f"{name}: {path}"
            assert set(obj.keywords) == settings, f"{name}: {path} binds {sorted(obj.keywords)}"
        elif inspect.isclass(target):
            assert isinstance(obj, target), f"{name}: {path} built a {type(obj).__name__}, not a {target.__name__}"
        else:  # a factory (e.g. trn.world.world_map): what it says it returns
            returns = typing.get_type_hints(target).get("return")
            assert obj is not None, f"{name}: {path} built nothing"
            if inspect.isclass(returns):
                assert isinstance(obj, returns), f"{name}: {path} built a {type(obj).__name__}, not a {returns}"
        if path == "task":
            assert callable(obj)


def test_the_catalog_listing_changes_the_trials_key_not_the_detections(tmp_path: Path):
    """A world's listing rule decides its catalog, not its pixels: the detections cached for one listing serve
    another (no 25,000-frame re-render), while the trials (which match against the catalog) are run anew."""
    import numpy as np

    from trn.sim.setup import _detections_key, render_key, setup_of, trial_folder

    cfg = compose_experiment("mc_5km", tmp_path)
    other = cfg.copy()
    other.world.listing.max_rim_erased = None
    assert cfg.map.source.world.listing.max_rim_erased == 0.5  # the default world's rule (its sensed map's source)
    assert "listing" not in render_key(cfg.map)["source"]["world"] and render_key(cfg.map) == render_key(other.map)
    job = ({"n": 2}, np.zeros(3))
    assert _detections_key(cfg, *job) == _detections_key(other, *job)
    setup = setup_of(cfg.task)
    assert trial_folder(cfg, setup, "mc_5km") != trial_folder(other, setup, "mc_5km")


def test_a_detectors_batch_size_changes_no_cache_key_its_threshold_does(tmp_path: Path):
    """How many images a forward pass takes changes the speed, not the detections: Monte Carlo and characterize
    caches made at one batch size serve another; a centre threshold is a different detector."""
    import numpy as np

    from trn.sim.setup import _detections_key, detector_key

    cfg = compose_experiment("mc_5km", tmp_path)
    job = ({"n": 2}, np.zeros(3))
    other = cfg.copy()
    other.detector.batch_size = 64
    assert _detections_key(cfg, *job) == _detections_key(other, *job)
    threshold = cfg.copy()
    threshold.detector.center_threshold = 0.9
    assert _detections_key(cfg, *job) != _detections_key(threshold, *job)
    wrapped = {"_target_": "MultiScaleDetector", "zoom": 2.0, "detector": {"checkpoint": "x", "batch_size": 16}}
    assert detector_key(wrapped) == {"_target_": "MultiScaleDetector", "zoom": 2.0, "detector": {"checkpoint": "x"}}
    # a float32 precision is the default a config without the key detected with; bf16 (detector=cnn_moon's since
    # session 35) is another detector
    assert cfg.detector.precision == "bf16" and detector_key(cfg.detector)["precision"] == "bf16"
    fp32 = cfg.copy()
    fp32.detector.precision = "fp32"
    assert "precision" not in detector_key(fp32.detector)
    assert _detections_key(cfg, *job) != _detections_key(fp32, *job)
